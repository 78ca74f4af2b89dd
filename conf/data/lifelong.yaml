# Training data for lifelong use (issue 21): POGEMA-like 20x20 random maps with 32 robots, none
# of POGEMA's episodes; CBS within 500 nodes, else LaCAM (with swap), each case records its
# solver. The crowded splits (dense, mazes, 64 robots) are data=crowds (LaCAM's labels: CBS
# gives up there). recipe=lifelong adds RHCR's windowed labels on the states its own lifelong
# rollouts visit.
#   tokf-generate data=lifelong && tokf-generate data=crowds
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
  valid_032: {num_maps: 4}
