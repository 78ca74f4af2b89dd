# data=maze_crowds with LaCAM's plans shortened by 200 rounds of large neighbourhood search each
# (solver.refine_rounds, tokf.expert.lns: MAPF-LNS's replanning of a few agents at a time, kept
# where the sum of costs falls): the same maps and draws (but where LaCAM's 10 s clock ends a
# search first), labels nearer the lower bound (the manifest's sum_of_costs_over_lower_bound:
# 1.86 -> 1.35 at 32 robots, 2.40 -> 1.75 at 48).
#   tokf-generate data=maze_crowds_lns
defaults:
  - maze_crowds
  - _self_
name: maze_crowds_lns
solver:
  refine_rounds: 200
