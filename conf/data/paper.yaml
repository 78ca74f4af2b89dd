# The paper's data (Li et al. 2020 / TOKF): 600 random 20x20 maps, density 0.1, 10 agents,
# 50 cases per map (30,000 cases), split by map 70/15/15.
name: paper
height: 20
width: 20
obstacle_density: 0.1
num_agents: 10
cases_per_map: 50
maps_per_shard: 10
max_redraws: 50
solver:
  name: cbs
  time_limit: 30
  node_limit: 20000   # deterministic budget; a case over it is redrawn (and counted)
  fallback: null
  weight: 1.1
splits:
  train: {num_maps: 420}
  valid: {num_maps: 90}
  test: {num_maps: 90}
