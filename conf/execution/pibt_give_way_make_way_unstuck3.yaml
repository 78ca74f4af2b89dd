# a robot looping 3 steps ranks greedily (BFS distance) for that step, then its own ranking
# again: the dense crowds' choice (issue 19; docs/findings.md, "Dense crowds")
defaults: [pibt_give_way_make_way_unstuck]
stuck_steps: 3
