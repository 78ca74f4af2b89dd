# Crowded mazes (issue 19): POGEMA-like 20x20 mazes (corridors one cell wide, walls on 30 % of
# the cells, tokf's maze generator: none of POGEMA's episodes) with 32 and 48 robots, the
# densities where the mazes suite separates planners. CBS gives up here, so LaCAM (with swap)
# labels every case (complete, not optimal: the manifest records each split's cost over the
# lower bound); recipe=maze_repair adds DAgger labels from the states the deployed execution
# visits. What it measured: docs/findings.md, "Local repair" (no gain over its starting model).
#   tokf-generate data=maze_crowds
name: maze_crowds
map_kind: maze
height: 20
width: 20
obstacle_density: 0.3
num_agents: 32
cases_per_map: 5
maps_per_shard: 10
max_redraws: 50
solver:
  name: lacam
  time_limit: 10
  node_limit: 200000   # configurations
  fallback: null
  swap: true
splits:
  maze_032: {num_maps: 40}
  maze_048: {num_maps: 20, num_agents: 48}
  valid_048: {num_maps: 4, num_agents: 48}
