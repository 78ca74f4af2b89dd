# @package _global_
# The paper's setting (data=paper, 100 epochs); meant for a GPU: add trainer=gpu.
experiment_name: paper
data_name: paper
trainer:
  max_epochs: 100
callbacks:
  rollout_validation:
    num_cases: 200
  online_expert:             # Li et al.'s schedule: 500 training cases every 4 epochs
    num_cases: 500
    every_n_epochs: 4
