# Many robots (issue 10): 100 and 500 robots on 50x50 maps, 1,000 on 100x100 and 200x200
# (10% obstacles; MAGAT's largest setting is 1,000 on 200x200). CBS does not scale there:
# the expert is LaCAM (complete, not optimal; ~10 s for 1,000 robots on 200x200, most of it
# the BFS fields). Its plans give the horizons (3 x its makespan); flowtime is reported over
# the sum of shortest-path lengths (summary.json: flowtime_over_lower_bound).
#   tokf-generate data=scale
#   tokf-evaluate --config-dir sweeps --config-name scale        # the benchmark table's runs
name: scale
height: 50
width: 50
obstacle_density: 0.1
num_agents: 100
cases_per_map: 1
maps_per_shard: 1
max_redraws: 5
solver:
  name: lacam
  time_limit: 120
  node_limit: 200000   # configurations
  fallback: null
  weight: 1.0
splits:
  map050_agents0100: {num_maps: 8}
  map050_agents0500: {num_maps: 4, num_agents: 500}
  map100_agents1000: {num_maps: 2, height: 100, width: 100, num_agents: 1000}
  map200_agents1000: {num_maps: 2, height: 200, width: 200, num_agents: 1000}
