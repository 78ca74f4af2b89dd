# GraphSAGE (Hamilton et al. 2017), mean over self and up to num_samples neighbours per layer:
# the TOKF layer with the weighting off.
defaults:
  - tokf_sage
  - _self_
graph: sage
