# Table 2: generalization to other map sizes. Every learned model (trained on 20x20 maps with
# 10 agents) and ORCA on 10x10 ... 30x30 maps with 10 agents; the decrease rate is against
# the 20x20 split. Run after `tokf-generate data=gen_size`:
#   tokf-evaluate --config-dir sweeps --config-name table2
defaults:
  - fig5_6
  - _self_

eval_data: gen_size
split: size_20

hydra:
  sweep:
    dir: outputs/hydra/table2/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    grid_params:
      policy: tokf_sage_k3,sage_k3,gso_k3,tokf_sage_k2,sage_k2,tokf_sage_k1,sage_k1,cnn_only,orca
      split: size_30,size_25,size_20,size_15,size_10
