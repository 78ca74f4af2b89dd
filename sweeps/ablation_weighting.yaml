# Ablation: which GraphSAGE layers apply the TOKF weighting (the paper: the first hop only),
# for TOKF K = 3.
#   tokf-train --config-dir sweeps --config-name ablation_weighting
defaults:
  - train_base
  - _self_

run_name: ${experiment_name}-ablation-weighted-${model.weighted_layers}

hydra:
  sweep:
    dir: outputs/hydra/ablation_weighting/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    grid_params:
      model: tokf_sage
      model.hops: "3"
      model.weighted_layers: first,all,last
