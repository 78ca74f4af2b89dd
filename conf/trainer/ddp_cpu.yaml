# Lightning DDP on CPU: 2 processes on one machine, gloo. Exercises the multi-process path
# (gradient all-reduce, rank-0 checkpoints and callbacks) where there is no GPU; tests use it.
defaults:
  - cpu
  - _self_
devices: 2
strategy: ddp
precision: 32-true
