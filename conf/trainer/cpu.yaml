_target_: lightning.pytorch.Trainer
accelerator: cpu
devices: 1
max_epochs: 20
check_val_every_n_epoch: 1
reload_dataloaders_every_n_epochs: 1   # the online expert grows the training set
num_sanity_val_steps: 0
log_every_n_steps: 50
enable_progress_bar: true
default_root_dir: ${out_dir}
# auto: bf16 autocast where the CPU has AVX-512 BF16 / AMX (~1.3x faster), else 32-true (bf16
# is emulated there, several times slower): tokf.training.fit.cpu_precision.
precision: auto
