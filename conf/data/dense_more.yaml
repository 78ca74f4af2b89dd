# More of data=dense_train's open crowds (issue 19): 150 robots on 32x32 and 64 on 20x20 random
# maps (10 % obstacles), labelled the same way (RHCR executed to the end, LaCAM where it
# livelocks). Maps of their own: a split's maps are drawn from (seed, split name, map index), so
# these names give other maps than dense_train's and than data=dense's held-out sets. Trained on
# beside dense_train's splits as dense_more/<split> (datasets combine by folder).
#   tokf-generate data=dense_more
name: dense_more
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
  more_032_0150: {num_maps: 200}
  more_020_0064: {num_maps: 100, height: 20, width: 20, num_agents: 64}
