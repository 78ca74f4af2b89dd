# Training where crowds are dense (issue 19): 150 robots on 32x32 and 64 on 20x20 random maps
# (10 % obstacles), 48 robots in 20x20 mazes; maps of their own (no test set's, none of POGEMA's
# episodes). Labelled by RHCR executed to the end (windowed PBS, w = 10, h = 5): 1.14 x the
# lower bound at 150 robots where LaCAM's plans are 1.46 x; where RHCR livelocks (75 of the 320
# cases, half the mazes) LaCAM plans the case (the manifest's solver counts, and its cost over
# the lower bound per split). recipe=dense adds DAgger: the states the policy visits, labelled by
# RHCR's windows (callbacks.online_expert.fallback=windowed).
#   tokf-generate data=dense_train
name: dense_train
height: 32
width: 32
obstacle_density: 0.1
num_agents: 150
cases_per_map: 1
maps_per_shard: 10
max_redraws: 5
solver:
  name: rhcr
  time_limit: 30
  node_limit: 200000   # LaCAM's configurations
  fallback: lacam
  swap: true           # LaCAM's
  window: 10
  horizon: 5
splits:
  train_032_0150: {num_maps: 100}
  train_020_0064: {num_maps: 100, height: 20, width: 20, num_agents: 64}
  maze_020_0048: {num_maps: 100, height: 20, width: 20, num_agents: 48, map_kind: maze, obstacle_density: 0.3}
  valid_032_0150: {num_maps: 10}
  valid_020_0064: {num_maps: 10, height: 20, width: 20, num_agents: 64}
