# CNN-only: no communication; the head reads each agent's own knowledge vector.
defaults:
  - tokf_sage
  - _self_
graph: none
hops: 1
