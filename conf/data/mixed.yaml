# Training data for crowds (issue 9): the paper's 10 robots on 20x20 plus 20 and 40 robots,
# denser maps (20% obstacles) and 64 robots on 32x32, so that a model sees the crowds and
# corridors of POGEMA's suites. Train on the team sizes together:
#   tokf-generate data=mixed
#   tokf-train experiment=cpu_long data_name=mixed recipe=ctg model=cnn_only model.hops=1 \
#       'datamodule.train_splits=[train_010,train_020,train_040,dense_020,wide_064]' \
#       'datamodule.valid_splits=[valid_010,valid_040]' callbacks.online_expert.fallback=ecbs
# CBS first; ECBS (w = 1.1) where CBS exceeds its budget, flagged per case.
name: mixed
height: 20
width: 20
obstacle_density: 0.1
num_agents: 10
cases_per_map: 10
maps_per_shard: 10
max_redraws: 50
solver:
  name: cbs
  time_limit: 30
  node_limit: 2000
  fallback: ecbs
  weight: 1.1
splits:
  train_010: {num_maps: 300, num_agents: 10}
  train_020: {num_maps: 300, num_agents: 20}
  train_040: {num_maps: 200, num_agents: 40}
  dense_020: {num_maps: 150, num_agents: 20, obstacle_density: 0.2}
  wide_064: {num_maps: 100, num_agents: 64, height: 32, width: 32}
  valid_010: {num_maps: 10, num_agents: 10}
  valid_040: {num_maps: 10, num_agents: 40}
