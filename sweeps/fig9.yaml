# Fig 9: the decrease rate DR = (SR_10 - SR_N) / SR_10 of the learned models at 20...60 agents.
# It is computed from Fig 5's evaluations (same models, same test sets), so this sweep is
# fig5_6 without the two references:
#   tokf-evaluate --config-dir sweeps --config-name fig9
defaults:
  - fig5_6
  - _self_

hydra:
  sweep:
    dir: outputs/hydra/fig9/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    grid_params:
      policy: tokf_sage_k3,sage_k3,gso_k3,tokf_sage_k2,sage_k2,tokf_sage_k1,sage_k1,cnn_only
