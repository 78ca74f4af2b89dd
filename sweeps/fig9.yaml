# Fig 9: the decrease rate DR = (SR_10 - SR_N) / SR_10 of the learned models (and PIBT) at more
# robots, on Li et al.'s generalization sets with Li's protocol (the paper used Li's data and
# protocol): 20 robots on 28x28 ... 60 on 50x50, 100 on 65x65; latched success, horizon
# rate x (T* + 1). Run after `tokf-generate data=li_agents`:
#   tokf-evaluate --config-dir sweeps --config-name fig9
# Each job writes outputs/eval/li_agents/<split>/<policy>/; tokf-report reads them (li_data).
defaults:
  - fig5_6
  - _self_

eval_data: li_agents
protocol: li

hydra:
  sweep:
    dir: outputs/hydra/fig9/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    grid_params:
      policy: tokf_sage_k3,sage_k3,gso_k3,tokf_sage_k2,sage_k2,tokf_sage_k1,sage_k1,cnn_only,pibt
      split: agents_100,agents_060,agents_050,agents_040,agents_030,agents_020,agents_010
