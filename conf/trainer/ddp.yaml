# Every GPU of the machine with Lightning DDP (num_nodes for several machines). Not run in CI.
defaults:
  - gpu
  - _self_
devices: -1
strategy: ddp
num_nodes: 1
