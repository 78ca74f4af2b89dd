# Weights & Biases, offline: runs land in <out_dir>/wandb; `wandb sync <dir>` uploads later.
_target_: lightning.pytorch.loggers.WandbLogger
project: tokf
name: ${run_name}
save_dir: ${out_dir}
offline: true
log_model: false
