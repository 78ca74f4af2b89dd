# POGEMA's random maps (../shared/pogema, its README): 128 maps x 8...64 agents, seed 0, inside
# POGEMA 1.4.0 with the settings the published rows were measured with.
#   tokf-evaluate suite=pogema_random policy=pibt out_dir=outputs/eval/pogema_random/pibt
kind: pogema
name: pogema_random
maps_file: ${shared_dir}/pogema/01-random-maps.yaml
results_file: ${shared_dir}/pogema/01-random-results.csv
num_agents: [8, 16, 24, 32, 48, 64]
seeds: [0]
max_maps: null          # the first K maps only (quick looks); null: all 128
shard: null             # "i/n": every n-th episode from the i-th (parts of one run)
batch: null             # episodes stepped together; null: a team size's all
published: [LaCAM, SCRIMP, DCC]
simulator: pogema       # or tokf: POGEMA's episodes (made once, cached) stepped by tokf's rules
episodes_file: null     # simulator tokf's cache; null: ./outputs/suites/<name>.episodes.jsonl
grid_config:            # pogema.GridConfig, besides map, num_agents and seed
  max_episode_steps: 128
  on_target: nothing
  collision_system: soft
  observation_type: MAPF
