# Generalization to other map sizes (paper Table 2): 10 agents on 10x10 ... 30x30 maps,
# 100 cases each on 100 maps; ECBS (w = 1.1) where CBS exceeds its budget, flagged per case.
# (Written out in full: a defaults-list merge would add paper's train/valid/test splits.)
name: gen_size
height: 20
width: 20
obstacle_density: 0.1
num_agents: 10
cases_per_map: 1
maps_per_shard: 10
max_redraws: 50
solver:
  name: cbs
  time_limit: 30
  node_limit: 20000
  fallback: ecbs
  weight: 1.1
splits:
  size_10: {num_maps: 100, height: 10, width: 10}
  size_15: {num_maps: 100, height: 15, width: 15}
  size_20: {num_maps: 100, height: 20, width: 20}
  size_25: {num_maps: 100, height: 25, width: 25}
  size_30: {num_maps: 100, height: 30, width: 30}
