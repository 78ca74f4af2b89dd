# Generalization to more agents (paper Figs 5, 6, 9): 20x20 maps, 10...60 agents, 100 cases
# each on 100 maps (one case per map). CBS first; ECBS (w = 1.1) where CBS exceeds its budget, flagged per case.
# (Written out in full: a defaults-list merge would add paper's train/valid/test splits.)
name: gen_agents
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
  agents_010: {num_maps: 100, num_agents: 10}
  agents_020: {num_maps: 100, num_agents: 20}
  agents_030: {num_maps: 100, num_agents: 30}
  agents_040: {num_maps: 100, num_agents: 40}
  agents_050: {num_maps: 100, num_agents: 50}
  agents_060: {num_maps: 100, num_agents: 60}
