# Plain PIBT over the policy's log-probabilities biased by distance (w = 2: each step of BFS
# distance to the goal costs 2 of log-probability): the lifelong execution of the learned
# planners, chosen on our own sets (docs/findings.md, "The learned ranking biased by distance").
# PIBT's own ranking is unchanged by it: policy=pibt under it moves as under pibt.
defaults: [pibt]
distance_weight: 2.0
