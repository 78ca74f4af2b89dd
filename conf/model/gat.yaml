# Attention over neighbours (issue 19, MAGAT's idea with PyG's GATv2Conv): K GATv2 layers, each
# robot weighting its neighbours' messages (and its own) by attention over both ends' knowledge
# and whether the neighbour lies towards its goal (the TOKF half-plane as an edge feature).
# Every neighbour attends (no sampling). One head: a training step of 150-robot states then
# costs 1.1x TOKF-GraphSAGE's on one CPU thread, four heads 5x (model.attention_heads=4).
defaults:
  - tokf_sage
  - _self_
graph: gat
attention_heads: 1
