# Dense crowds (issue 19): the best shipped planner beside the same execution fed PIBT's BFS
# distances (no_learning), its network alone (paper: argmax + the naive shield) with PIBT under
# paper beside it, greedy PIBT, LaCAM's own plan and tokf's RHCR (the centralized anchors:
# RHCR's windows are recipe=dense's labels), on data=dense's
# test splits (500 robots on 50x50, 150 on 32x32). The valid_* splits are for choosing: run them
# with 'hydra.sweeper.grid_params.split=valid_050_0500,valid_032_0150'.
#   tokf-generate data=dense
#   tokf-evaluate --config-dir sweeps --config-name dense
#   tokf-report                                     # -> the "Dense crowds" table
# Each job writes outputs/eval/dense/<split>/<policy>-<execution>/ (the expert: expert-default).
# Choices (docs/selection.md), made on the valid_* splits 2026-12-21: the execution stays the
# best model's own (k = 3, until goal; k = 6 / 12, no until-goal and distance_weight 0.5-4 within
# 2 points of it), and recipe=dense's weights after its third epoch (docs/findings.md, "Dense
# crowds"), run here as policy=<that checkpoint>.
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
      policy: [tokf_sage_k3_ctg_mixed, tokf_sage_k3_ctg_mixed, no_learning, pibt, pibt, expert, rhcr]
      execution: [default, paper, default, paper, pibt, default, default]
