# Dense crowds (issue 19): 500 robots on 50x50 (22 % of the free cells occupied) and 150 on
# 32x32 (16 %), random maps with 10 % obstacles, ten cases each; LaCAM plans every case (the
# centralized anchor, and the horizons: 3 x its makespan). The valid_* splits choose (an
# execution's setting, a checkpoint), the test_* splits are only read once a choice is made
# (the selection protocol of docs/selection.md); none of them is trained on.
#   tokf-generate data=dense
#   tokf-evaluate --config-dir sweeps --config-name dense     # the dense-crowds table's runs
name: dense
height: 50
width: 50
obstacle_density: 0.1
num_agents: 500
cases_per_map: 1
maps_per_shard: 1
max_redraws: 5
solver:
  name: lacam
  time_limit: 120
  node_limit: 200000   # configurations
  fallback: null
  swap: true
splits:
  valid_050_0500: {num_maps: 10}
  test_050_0500: {num_maps: 10}
  valid_032_0150: {num_maps: 10, height: 32, width: 32, num_agents: 150}
  test_032_0150: {num_maps: 10, height: 32, width: 32, num_agents: 150}
