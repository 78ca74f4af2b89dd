# POGEMA's warehouse, lifelong track (LMAPF) of the POGEMA benchmark (../shared/pogema/lmapf,
# its README): one 33x46 map, 32...192 robots x seeds 0...127, inside POGEMA 1.4.0 with the
# track's settings and POGEMA 1.4.0's reading of the map ('@' and '.' cells hold starts, '$' and
# '.' cells targets). A robot on its target gets its next one at once; judged on throughput
# (POGEMA's avg_throughput: targets reached per step) beside RHCR, Follower, MATS-LP... The
# published rows were measured on other episodes (starts on '$', targets on '@' only: the suite
# pogema_lmapf_warehouse_marks); on these they are above what robots alone reach at 32 and 64.
#   tokf-evaluate suite=pogema_lmapf_warehouse policy=pibt out_dir=outputs/eval/pogema_lmapf_warehouse/pibt
kind: pogema
name: pogema_lmapf_warehouse
maps_file: ${shared_dir}/pogema/03-warehouse-maps.yaml
results_file: ${shared_dir}/pogema/lmapf/03-warehouse-lmapf-results.csv
num_agents: [32, 64, 96, 128, 160, 192]
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39, 40, 41, 42, 43, 44, 45, 46, 47, 48, 49, 50, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60, 61, 62, 63, 64, 65, 66, 67, 68, 69, 70, 71, 72, 73, 74, 75, 76, 77, 78, 79, 80, 81, 82, 83, 84, 85, 86, 87, 88, 89, 90, 91, 92, 93, 94, 95, 96, 97, 98, 99, 100, 101, 102, 103, 104, 105, 106, 107, 108, 109, 110, 111, 112, 113, 114, 115, 116, 117, 118, 119, 120, 121, 122, 123, 124, 125, 126, 127]
max_maps: null          # the first K maps only (quick looks); null: all
shard: null             # "i/n": every n-th episode from the i-th (parts of one run)
batch: null             # episodes stepped together; null: a team size's all
published: [RHCR, Follower, MATS-LP, ASwitcher, LSwitcher, MAMBA]
# Where the robots' starts and targets come from. seeded: POGEMA's generator from the seed, as
# the published rows were run. scenario: scenarios_file's starts and target sequences (the
# benchmark's published replay files), passed to POGEMA as agents_xy / targets_xy. The two
# give the same episodes: the starts, first targets and every later target of every robot of
# every episode agree (checked with POGEMA 1.4.0 on seeds 0...11 at every team size).
tasks: seeded
scenarios_file: ${shared_dir}/pogema/lmapf/03-warehouse-lmapf-scenarios.json
simulator: pogema       # or tokf: POGEMA's episodes (made once, cached) in tokf's lifelong world
episodes_file: null     # simulator tokf's cache; null: ./outputs/suites/<name>.episodes.jsonl
grid_config:            # pogema.GridConfig, besides map, num_agents and seed
  max_episode_steps: 256
  on_target: restart
  collision_system: soft
  observation_type: POMAPF
