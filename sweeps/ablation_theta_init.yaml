# Ablation: the initial theta_towards / theta_backwards of TOKF K = 3 (equal, towards-biased,
# backwards-biased). Only the ratio matters to the layer's output (2 theta / (theta_t + theta_b)).
#   tokf-train --config-dir sweeps --config-name ablation_theta_init
defaults:
  - train_base
  - _self_

run_name: ${experiment_name}-ablation-theta-${model.theta_towards}-${model.theta_backwards}

hydra:
  sweep:
    dir: outputs/hydra/ablation_theta_init/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    list_params:
      model: [tokf_sage, tokf_sage, tokf_sage]
      model.hops: [3, 3, 3]
      model.theta_towards: [0.5, 0.9, 0.1]
      model.theta_backwards: [0.5, 0.1, 0.9]
