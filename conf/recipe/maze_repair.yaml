# @package _global_
# Training for crowded mazes under the one-shot repair execution (issue 19): the cost-to-go
# channel as recipe=ctg, deployed as the mazes suite runs the best model (argmax, PIBT with give
# way, make way, until goal, the distance bias w = 1 and local repair after 32 steps), so the
# online expert's rollouts and the validation see the states that execution visits. DAgger:
# states drawn from every rollout are labelled by CBS within 50 nodes, else RHCR's windowed PBS
# (w = 10, conflict-free); validation on data=maze_crowds's own 48-robot mazes (never POGEMA's):
#   tokf-generate data=maze_crowds
#   tokf-train experiment=cpu data_name=maze_crowds recipe=maze_repair model=tokf_sage \
#       model.hops=3 init_from=tokf_sage_k3_ctg_mixed trainer.max_epochs=3
# Measured: level with its starting model and with no learning (docs/findings.md, "Local
# repair"); not shipped.
defaults:
  - override /execution: pibt_give_way_make_way_until_goal_repair
recipe_suffix: -maze-repair
execution:
  distance_weight: 1.0
world:
  cost_to_go: true
datamodule:
  batch_size: 8          # joint states of 32-48 robots each
  max_train_cases: 60    # of each split: LaCAM's labels seed the rollouts, DAgger's teach
  train_splits: [maze_032, maze_048]
  valid_splits: [valid_048]
module:
  lr: 3e-4
callbacks:
  online_expert:            # experiment=... sets its case count (cpu: 100 rollouts a round)
    states: visited
    states_per_rollout: 4
    node_limit: 50       # CBS gives up at once at these densities: the window labels
    time_limit: 2.0
    fallback: windowed
    window: 10
