# Only the CSV log (<out_dir>/csv/metrics.csv): no W&B process at all.
csv:
  _target_: lightning.pytorch.loggers.CSVLogger
  save_dir: ${out_dir}
  name: csv
  version: ""
