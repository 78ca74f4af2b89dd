# Checkpoints are named without '=' so their paths paste into policy=... unquoted.
checkpoint:
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: ${out_dir}/checkpoints
  filename: best
  monitor: val/score     # success rate, ties broken by flowtime increase (RolloutValidation)
  mode: max
  save_top_k: 1
  save_last: false       # Lightning writes last.ckpt only when the best changes: see below
  auto_insert_metric_name: false
# The newest epoch, always (what resume=true / auto continues from). A second checkpoint
# callback without a monitor, because save_last copies only when the monitored best improves.
last_checkpoint:
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: ${out_dir}/checkpoints
  filename: last
  save_top_k: 1
  enable_version_counter: false
rollout_validation:
  _target_: tokf.training.callbacks.RolloutValidation
  num_cases: 100
  seed: ${seed}
  # recipe=lifelong adds lifelong_steps (validate lifelong: val/score = throughput)
online_expert:
  _target_: tokf.training.callbacks.OnlineExpert
  every_n_epochs: 1
  num_cases: 100
  time_limit: 2.0
  node_limit: 2000
  fallback: null     # ecbs: label the states CBS gives up on (crowded ones); windowed: RHCR's windowed PBS
  window: 10         # fallback=windowed: the steps of a windowed label
  seed: ${seed}
# recipe=lifelong adds lifelong_expert: DAgger on lifelong rollouts, RHCR's windowed labels
epoch_timer:
  _target_: tokf.training.callbacks.EpochTimer
learning_rate:
  _target_: lightning.pytorch.callbacks.LearningRateMonitor
  logging_interval: epoch
