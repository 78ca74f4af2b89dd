# @package _global_
# Seconds on CPU, for tests: two epochs on data=smoke.
experiment_name: smoke
data_name: smoke
trainer:
  max_epochs: 2
  log_every_n_steps: 1
  enable_progress_bar: false
datamodule:
  batch_size: 16
callbacks:
  rollout_validation:
    num_cases: 3
  online_expert:
    num_cases: 4
threads: 1   # robust on a busy 2-core machine (two threads contend badly there)
