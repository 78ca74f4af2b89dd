# Weights & Biases, offline: runs land in <out_dir>/wandb; `wandb sync <dir>` uploads later.
# A CSV log of the same metrics sits beside it (<out_dir>/csv/metrics.csv) for pandas.
wandb:
  _target_: lightning.pytorch.loggers.WandbLogger
  project: tokf
  name: ${run_name}
  save_dir: ${out_dir}
  offline: true
  log_model: false
csv:
  _target_: lightning.pytorch.loggers.CSVLogger
  save_dir: ${out_dir}
  name: csv
  version: ""
