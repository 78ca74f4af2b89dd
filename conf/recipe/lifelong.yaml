# @package _global_
# Lifelong training (issue 21): a robot on its goal gets the next one, and what counts is
# throughput. The cost-to-go channel as recipe=ctg; deployed under plain PIBT (lifelong's best
# execution: make way and until-goal cost throughput); DAgger on lifelong rollouts, each visited
# state labelled by RHCR's windowed expert (windowed PBS, w=10: labels at any density); the
# checkpoint chosen by lifelong throughput on the validation cases. Fine-tune a one-shot model:
#   tokf-generate data=lifelong && tokf-generate data=crowds
#   tokf-train experiment=cpu_long data_name=lifelong recipe=lifelong model=tokf_sage \
#       model.hops=3 init_from=tokf_sage_k3_ctg_mixed module.lr=3e-4 trainer.max_epochs=4 \
#       'datamodule.train_splits=[random_032,crowds/dense_032,crowds/maze_032,crowds/random_064]' \
#       'datamodule.valid_splits=[valid_032,crowds/valid_064]'
defaults:
  - override /execution: pibt
recipe_suffix: -lifelong
online_expert: false     # the one-shot expert (CBS from visited states) gives up at density
world:
  cost_to_go: true
callbacks:
  rollout_validation:
    lifelong_steps: 128
  lifelong_expert:
    _target_: tokf.training.callbacks.LifelongExpert
    every_n_epochs: 1
    num_cases: 200
    steps: 96
    states_per_rollout: 4
    window: 10
    time_limit: 2.0
    seed: ${seed}
