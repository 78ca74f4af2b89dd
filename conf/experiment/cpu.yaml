# @package _global_
# What this 2-core machine trains the shipped models with (<= 30 minutes a run).
experiment_name: cpu
data_name: cpu
trainer:
  max_epochs: 7
callbacks:
  rollout_validation:
    num_cases: 100
  online_expert:
    num_cases: 100
