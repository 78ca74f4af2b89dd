# Fig 7: validation success rate per epoch, GraphSAGE vs TOKF-GraphSAGE (K = 3). Table 1
# (theta at init / middle / end) reads the TOKF run of this sweep. Both runs are also in zoo.yaml.
#   tokf-train --config-dir sweeps --config-name fig7                     # experiment=cpu
#   tokf-train --config-dir sweeps --config-name fig7 experiment=paper trainer=gpu
defaults:
  - train_base
  - _self_

hydra:
  sweep:
    dir: outputs/hydra/fig7/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    list_params:
      model: [tokf_sage, sage]
      model.hops: [3, 3]
