# tokf-evaluate tracking=wandb: the evaluation in Weights & Biases, offline as training (runs land
# in <dir>/wandb; `wandb sync <dir>/wandb/offline-run-*` uploads them later): its summary, the
# per-team-size table and results.csv as tables, the tokf-view page as an artifact.
# tokf-report wandb_dir=<dir> reads the runs back.
project: tokf
dir: outputs/wandb
offline: true
group: ${hydra:job.config_name}  # the sweep's name (fig5_6, no_learning, ...): its runs side by side
name: null            # null: <eval_data>/<split>/<method>, the out_dir's last three parts
view: true            # also write <out_dir>/view.html (tokf-view) and log it
