# POGEMA's random maps, lifelong track (LMAPF) of the POGEMA benchmark (../shared/pogema/lmapf,
# its README): 128 maps x 8...64 robots, seed 0, inside POGEMA 1.4.0 with the settings the
# published rows were measured with. A robot on its target gets its next one at once; judged on
# throughput (POGEMA's avg_throughput: targets reached per step) beside RHCR, Follower, MATS-LP...
#   tokf-evaluate suite=pogema_lmapf_random policy=pibt out_dir=outputs/eval/pogema_lmapf_random/pibt
kind: pogema
name: pogema_lmapf_random
maps_file: ${shared_dir}/pogema/01-random-maps.yaml
results_file: ${shared_dir}/pogema/lmapf/01-random-lmapf-results.csv
num_agents: [8, 16, 24, 32, 48, 64]
seeds: [0]
max_maps: null          # the first K maps only (quick looks); null: all
shard: null             # "i/n": every n-th episode from the i-th (parts of one run)
batch: null             # episodes stepped together; null: a team size's all
published: [RHCR, Follower, MATS-LP, ASwitcher, LSwitcher, MAMBA]
# Where the robots' starts and targets come from. seeded: POGEMA's generator from the seed, as
# the published rows were run. scenario: scenarios_file's starts and target sequences (the
# benchmark's published replay files), passed to POGEMA as agents_xy / targets_xy. The two
# give the same episodes: the starts, first targets and every later target of every robot of
# every episode agree (checked with POGEMA 1.4.0 on the whole suite).
tasks: seeded
scenarios_file: ${shared_dir}/pogema/lmapf/01-random-lmapf-scenarios.json
simulator: pogema       # or tokf: POGEMA's episodes (made once, cached) in tokf's lifelong world
episodes_file: null     # simulator tokf's cache; null: ./outputs/suites/<name>.episodes.jsonl
grid_config:            # pogema.GridConfig, besides map, num_agents and seed
  max_episode_steps: 256
  on_target: restart
  collision_system: soft
  observation_type: POMAPF
