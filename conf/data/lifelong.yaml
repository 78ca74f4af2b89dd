# Training data for lifelong use (issue 21) and crowds (issue 19): POGEMA-like 20x20 maps
# (random at 10 and 25 % obstacles, mazes) with 32 and 64 robots, none of POGEMA's episodes.
# The labels of a one-shot case at these densities: CBS within 500 nodes, else LaCAM (with swap;
# complete, not optimal: each case records its solver and cost). recipe=lifelong adds RHCR's
# windowed labels on the states its own lifelong rollouts visit.
#   tokf-generate data=lifelong
name: lifelong
height: 20
width: 20
obstacle_density: 0.1
num_agents: 32
cases_per_map: 5
maps_per_shard: 10
max_redraws: 50
solver:
  name: cbs
  time_limit: 60
  node_limit: 500
  fallback: lacam
  swap: true
splits:
  random_032: {num_maps: 60}
  dense_032: {num_maps: 60, obstacle_density: 0.25}
  maze_032: {num_maps: 60, map_kind: maze, obstacle_density: 0.3}
  random_064: {num_maps: 40, num_agents: 64}
  valid_032: {num_maps: 4}
  valid_064: {num_maps: 4, num_agents: 64}
