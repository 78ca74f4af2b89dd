# data=maze_crowds with LaCAM's plans shortened by 200 rounds of large neighbourhood search each
# (solver.refine_rounds, tokf.expert.lns: MAPF-LNS's replanning of a few agents at a time, kept
# where the sum of costs falls): the same maps and cases, labels nearer the lower bound (the
# manifest's sum_of_costs_over_lower_bound per split).
#   tokf-generate data=maze_crowds_lns
defaults:
  - maze_crowds
  - _self_
name: maze_crowds_lns
solver:
  refine_rounds: 200
