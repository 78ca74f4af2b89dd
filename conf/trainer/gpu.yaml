# One GPU, bf16 mixed precision. Not run in CI.
defaults:
  - cpu
  - _self_
accelerator: gpu
devices: 1
precision: bf16-mixed
