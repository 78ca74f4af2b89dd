# Crowds on POGEMA-like 20x20 maps (issues 19 and 21): 25 % obstacles and mazes with 32 robots,
# random maps with 64, none of POGEMA's episodes. CBS gives up here within any budget we can
# afford (500 nodes: 2-4 s and unsolved on most 32-robot cases at 25 % obstacles), so LaCAM (with
# swap) labels every case: complete, not optimal (each case records its cost over the lower
# bound: label quality per split in the manifest's solver statistics).
#   tokf-generate data=crowds
name: crowds
height: 20
width: 20
obstacle_density: 0.25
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
  dense_032: {num_maps: 60}
  maze_032: {num_maps: 60, map_kind: maze, obstacle_density: 0.3}
  random_064: {num_maps: 40, num_agents: 64, obstacle_density: 0.1}
  valid_064: {num_maps: 4, num_agents: 64, obstacle_density: 0.1}
