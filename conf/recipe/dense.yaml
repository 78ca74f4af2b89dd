# @package _global_
# Training for dense crowds (issue 19): the cost-to-go channel as recipe=ctg, deployed one-shot
# under the best planner's execution (argmax, PIBT with give way, swap, make way, until goal),
# on data=dense_train (RHCR's plans executed to the end: 1.14x the lower bound at 150 robots
# where LaCAM's are 1.46x), and DAgger where CBS gives up: every visited state drawn from the
# policy's own rollouts is labelled by RHCR's windowed PBS (w = 10 steps, conflict-free;
# one-shot goals). The shipped tokf_sage_k3_ctg_dense is this fine-tune of the best model:
#   tokf-generate data=dense_train
#   tokf-train experiment=cpu data_name=dense_train recipe=dense model=tokf_sage model.hops=3 \
#       init_from=tokf_sage_k3_ctg_mixed callbacks.online_expert.num_cases=120 \
#       callbacks.rollout_validation.num_cases=20 trainer.max_epochs=5 \
#       run_name=dense-tokf_sage-k3-rhcr
# (82 minutes on 2 cores; experiment=... sets the online expert's and validation's case counts),
# then tokf-zoo 'jobs=outputs/runs/dense-tokf_sage-k3-rhcr/hydra' name_suffix=_dense
#   execution=pibt_give_way_make_way_unstuck3 test_instances=outputs/data/dense/test_032_0150
# (the execution chosen on data=dense's valid splits: docs/findings.md, "Dense crowds").
# Its second stage, tokf_sage_k3_ctg_dense_all: two epochs on every case, no online expert:
#   tokf-train experiment=cpu data_name=dense_train recipe=dense model=tokf_sage model.hops=3 \
#       init_from=tokf_sage_k3_ctg_dense online_expert=false datamodule.max_train_cases=null \
#       trainer.max_epochs=2 module.lr=1e-4 callbacks.rollout_validation.num_cases=20 \
#       run_name=dense-tokf_sage-k3-rhcr-sup
# then tokf-zoo ... name_suffix=_dense_all checkpoint=last (its last epoch, chosen on data=dense's
# valid splits).
defaults:
  - override /execution: pibt_give_way_make_way_until_goal
recipe_suffix: -dense
world:
  cost_to_go: true
datamodule:
  batch_size: 8          # joint states of 48-150 robots each
  max_train_cases: 40    # of each split: LaCAM's labels seed the rollouts, the windows teach
  train_splits: [train_032_0150, train_020_0064, maze_020_0048]
  valid_splits: [valid_032_0150, valid_020_0064]
module:
  lr: 3e-4
callbacks:
  online_expert:
    states: visited
    states_per_rollout: 6
    node_limit: 50       # CBS gives up at once at these densities: the window labels
    time_limit: 2.0
    fallback: windowed
    window: 10
