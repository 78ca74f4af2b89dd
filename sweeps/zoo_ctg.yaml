# The new planners (recipe=ctg: cost-to-go channel, sampled PIBT execution, DAgger), with the
# GraphSAGE and CNN-only counterparts that show what the graph and the TOKF weighting add.
#   tokf-train --config-dir sweeps --config-name zoo_ctg             # 2 runs at a time
#   tokf-zoo jobs='outputs/runs/cpu-*-ctg' ...                       # -> tokf_sage_k3_ctg, ...
defaults:
  - train_base
  - override recipe: ctg
  - _self_

hydra:
  sweep:
    dir: outputs/hydra/zoo_ctg/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    list_params:
      model: [tokf_sage, sage, cnn_only]
      model.hops: [3, 3, 1]
