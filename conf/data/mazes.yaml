# Mazes like POGEMA's (../shared/pogema, 02-mazes): 20x20, corridors one cell wide, walls on
# 30% of the cells (POGEMA's mean), 8 to 32 robots. Beside data=mixed, a model trains on both:
#   tokf-generate data=mazes
#   tokf-train ... data_name=mixed 'datamodule.train_splits=[train_010,train_040,mazes/train_016]'
# Measured here (6 instances each): CBS solves most 8-robot mazes and some 16-robot ones and no
# 32-robot one within its budget, ECBS (w = 1.1) hardly more; LaCAM solves most, with sums of
# costs 1.1-2.5x the lower bound (1.5-1.9x at 32 robots), so the expert for crowded mazes is the
# open problem: labels that far from optimal teach detours. Cases record their solver.
# LaCAM with swap (solver.swap, LaCAM2's generator): 32 robots 6/6 solved in 10 s instead of
# 4/6, 64 robots 3/6 either way but 0.07 s instead of 1.3 s (median), 2026-12-17.
name: mazes
map_kind: maze
height: 20
width: 20
obstacle_density: 0.3
num_agents: 16
cases_per_map: 10
maps_per_shard: 10
max_redraws: 50
solver:
  name: cbs
  time_limit: 60
  node_limit: 500      # the budget that decides (deterministic); time is the safety net
  fallback: lacam
  swap: true           # LaCAM with PIBT with swap
splits:
  train_008: {num_maps: 300, num_agents: 8}
  train_016: {num_maps: 200, num_agents: 16}
  train_032: {num_maps: 150, num_agents: 32}
  valid_016: {num_maps: 10, num_agents: 16}
  valid_032: {num_maps: 10, num_agents: 32}
