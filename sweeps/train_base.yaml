# What every training sweep shares: tokf-train's config, the list sweeper (zipped lists beside
# grids), and 1-thread runs side by side with joblib (its default n_jobs=-1: one per core, two
# here; hydra.launcher.n_jobs=1 for one GPU). Swap the launcher for a cluster:
#   ... hydra/launcher=submitit_slurm hydra.launcher.partition=gpu trainer=gpu
defaults:
  - train
  - _self_
  - override hydra/sweeper: list
  - override hydra/launcher: joblib

resume: auto # a rerun continues each unfinished run from its last.ckpt (a finished one ends at once)
threads: 1   # two 1-thread runs side by side beat one 2-thread run on 2 cores (README)

hydra:
  mode: MULTIRUN
