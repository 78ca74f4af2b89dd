_target_: lightning.pytorch.loggers.CSVLogger
save_dir: ${out_dir}
name: csv
version: ""
