# The shipped models (tokf/zoo): the eight learned methods of Figs 5-6, `experiment=cpu`.
# Their training logs also give Fig 7 (validation SR per epoch), Fig 8 (wall time per epoch)
# and Table 1 (theta per epoch).
#   tokf-train --config-dir sweeps --config-name zoo                 # 2 runs at a time, 1 thread each
#   tokf-train --config-dir sweeps --config-name zoo experiment=paper hydra/launcher=submitit_slurm
#   tokf-train --config-dir sweeps --config-name zoo resume=false    # retrain from scratch
# The list sweeper zips model and model.hops (eight runs, not a 4x3 grid); longest runs first.
defaults:
  - train_base
  - _self_

hydra:
  sweep:
    dir: outputs/hydra/zoo/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    list_params:
      model: [tokf_sage, sage, gso, tokf_sage, sage, tokf_sage, sage, cnn_only]
      model.hops: [3, 3, 3, 2, 2, 1, 1, 1]
