# GNN-GSO (Li et al. 2020): one graph filter sum_k S^k X A_k with K = hops taps.
defaults:
  - tokf_sage
  - _self_
graph: gso
