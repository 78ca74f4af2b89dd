# Seconds, for tests: the paper's distribution, a handful of cases, one map per shard.
defaults:
  - paper
  - _self_
name: smoke
cases_per_map: 3
maps_per_shard: 1
splits:
  train: {num_maps: 2}
  valid: {num_maps: 1}
  test: {num_maps: 1}
