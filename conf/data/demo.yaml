# The main job's fresh test set (make demo): gen_agents' distribution, 10...60 agents on
# 20x20 maps, 20 maps each, so that evaluating every method on it fits in minutes on 2 cores.
defaults:
  - gen_agents
  - _self_
name: demo
maps_per_shard: 5
splits:
  agents_010: {num_maps: 20}
  agents_020: {num_maps: 20}
  agents_030: {num_maps: 20}
  agents_040: {num_maps: 20}
  agents_050: {num_maps: 20}
  agents_060: {num_maps: 20}
