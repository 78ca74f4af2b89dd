# Dense crowds (issue 19): the dense planner (tokf_sage_k3_ctg_dense_all: recipe=dense on
# RHCR-labelled crowds, then two epochs on every RHCR-labelled case) and the best shipped planner
# (tokf_sage_k3_ctg_mixed), each beside the same execution fed PIBT's BFS distances (no_learning
# under that execution) and its network alone (paper: argmax + the naive shield), with greedy
# PIBT under paper and under pibt, LaCAM's plan and tokf's RHCR (the centralized anchors: RHCR's
# plans are recipe=dense's labels), on data=dense's test splits (500 robots on 50x50, 150 on
# 32x32). The valid_* splits are for choosing: run them with
# 'hydra.sweeper.grid_params.split=valid_050_0500,valid_032_0150'.
#   tokf-generate data=dense
#   tokf-evaluate --config-dir sweeps --config-name dense
#   tokf-report                                     # -> the "Dense crowds" table
# Each job writes outputs/eval/dense/<split>/<policy>-<execution>/ (the expert: expert-default).
# Choices (docs/selection.md), made on the valid_* splits 2026-12-21: the dense planner's
# execution is pibt_give_way_make_way_unstuck3 (a looping robot ranks greedily for a step, not
# until its goal: 1-3 points shorter paths for the learned ranking, none for no_learning); its
# weights the second stage's last epoch (-9.5 / -12.9 % against no_learning at 150 / 500 robots,
# the first stage's shipped tokf_sage_k3_ctg_dense -8.8 / -11.4 %: docs/findings.md, "Dense crowds").
defaults:
  - evaluate
  - _self_
  - override hydra/sweeper: list
  - override hydra/launcher: joblib

eval_data: dense
split: test_032_0150
policy: pibt
instances: outputs/data/${eval_data}/${split}
out_dir: outputs/eval/${eval_data}/${split}/${policy}-${hydra:runtime.choices.execution}
batch_size: 10
threads: 1      # one process per core (the launcher runs n_jobs of them)

hydra:
  mode: MULTIRUN
  sweep:
    dir: outputs/hydra/dense/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    grid_params:
      split: test_050_0500,test_032_0150
    list_params:  # zipped: one job per (policy, execution), on every split; slowest first
      policy: [tokf_sage_k3_ctg_dense_all, tokf_sage_k3_ctg_dense_all, no_learning,
               tokf_sage_k3_ctg_mixed, tokf_sage_k3_ctg_mixed, no_learning, pibt, pibt, expert, rhcr]
      execution: [default, paper, pibt_give_way_make_way_unstuck3,
                  default, paper, default, paper, pibt, default, default]
