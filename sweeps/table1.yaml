# Table 1: theta_towards and theta_backwards at init, mid-training and the end, for TOKF K = 1..3.
#   tokf-train --config-dir sweeps --config-name table1
#   tokf-train --config-dir sweeps --config-name table1 experiment=paper trainer=gpu
defaults:
  - train_base
  - _self_

hydra:
  sweep:
    dir: outputs/hydra/table1/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    list_params:
      model: [tokf_sage, tokf_sage, tokf_sage]
      model.hops: [3, 2, 1]
