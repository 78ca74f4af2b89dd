# Li et al.'s generalization sets (gnn_pathplanning; the paper used Li's data and protocol):
# the map grows with the team, 10% obstacles, 100 cases each on 100 maps (one case a map).
# agents_010 is the training setting (10 robots, 20x20), the reference of the decrease rate.
# CBS first; ECBS (w = 1.1) where CBS exceeds its budget, flagged per case.
# Evaluate with protocol=li (latched success, horizon rate x (T* + 1)).
# (Written out in full: a defaults-list merge would add paper's train/valid/test splits.)
name: li_agents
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
  node_limit: 2000
  fallback: ecbs
  weight: 1.1
splits:
  agents_010: {num_maps: 100, num_agents: 10, height: 20, width: 20}
  agents_020: {num_maps: 100, num_agents: 20, height: 28, width: 28}
  agents_030: {num_maps: 100, num_agents: 30, height: 35, width: 35}
  agents_040: {num_maps: 100, num_agents: 40, height: 40, width: 40}
  agents_050: {num_maps: 100, num_agents: 50, height: 45, width: 45}
  agents_060: {num_maps: 100, num_agents: 60, height: 50, width: 50}
  agents_100: {num_maps: 100, num_agents: 100, height: 65, width: 65}
