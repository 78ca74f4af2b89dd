# The paper's distribution at the size this 2-core machine trains on in minutes:
# 200 maps x 25 cases = 5,000 cases (1/6 of the paper's), split by map 70/15/15 like it.
# Generation takes a couple of minutes on 2 cores; one training epoch over the 3,500 train
# cases is ~0.9M agent-samples, about a minute, so a 30-minute run sees ~25 epochs.
defaults:
  - paper
  - _self_
name: cpu
cases_per_map: 25
splits:
  train: {num_maps: 140}
  valid: {num_maps: 30}
  test: {num_maps: 30}
