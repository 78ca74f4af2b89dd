# Ablation: how many neighbours GraphSAGE samples per layer in training (the paper's 3, 5, 10,
# all), for TOKF K = 3. The report tables each run's best validation success rate.
#   tokf-train --config-dir sweeps --config-name ablation_num_samples
defaults:
  - train_base
  - _self_

run_name: ${experiment_name}-ablation-num_samples-${model.num_samples}

hydra:
  sweep:
    dir: outputs/hydra/ablation_num_samples/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    grid_params:
      model: tokf_sage
      model.hops: "3"
      model.num_samples: 3,5,10,null   # null: every neighbour
