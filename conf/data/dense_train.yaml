# Training where crowds are dense (issue 19): 150 robots on 32x32 and 64 on 20x20 random maps
# (10 % obstacles), 48 robots in 20x20 mazes; maps of their own (no test set's, none of POGEMA's
# episodes). LaCAM's labels here are far from optimal (the manifest's cost over the lower bound),
# so these cases mostly seed the online expert's rollouts: recipe=dense labels the states the
# policy visits with RHCR's windowed PBS (callbacks.online_expert.fallback=windowed).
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
  name: lacam
  time_limit: 30
  node_limit: 200000   # configurations
  fallback: null
  swap: true
splits:
  train_032_0150: {num_maps: 100}
  train_020_0064: {num_maps: 100, height: 20, width: 20, num_agents: 64}
  maze_020_0048: {num_maps: 100, height: 20, width: 20, num_agents: 48, map_kind: maze, obstacle_density: 0.3}
  valid_032_0150: {num_maps: 10}
  valid_020_0064: {num_maps: 10, height: 20, width: 20, num_agents: 64}
