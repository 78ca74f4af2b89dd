# Fig 8: training wall time per epoch of every learned method (the paper: 100 epochs, TOKF 7 h
# vs GraphSAGE 20 h on an RTX 3090). The zoo's runs are exactly this grid; the report reads
# time/epoch_s from each run's CSV log.
#   tokf-train --config-dir sweeps --config-name fig8
#   tokf-train --config-dir sweeps --config-name fig8 experiment=paper trainer=gpu hydra.launcher.n_jobs=1
defaults:
  - zoo
  - _self_

hydra:
  sweep:
    dir: outputs/hydra/fig8/${now:%Y-%m-%d_%H-%M-%S}
