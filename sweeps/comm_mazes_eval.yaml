# Every run of sweeps/comm_mazes.yaml on POGEMA's mazes with the start/goal seeds 1-4 (512
# episodes per team size; seed 0 is the test episodes' and the published rows'), 48 and 64
# robots, in tokf's world (move for move as inside POGEMA), under the execution the runs were
# validated with, 2 jobs at a time; beside it the same execution without learning (the
# report's counterpart rows, in the same folder):
#   tokf-evaluate --config-dir sweeps --config-name comm_mazes_eval
#   tokf-evaluate --config-dir sweeps --config-name comm_mazes_eval hydra.mode=RUN \
#       policy=no_learning out_dir=outputs/eval/comm_mazes/pogema_mazes_1-4/no_learning-pibt_give_way_make_way_until_goal_repair
#   tokf-report                      # -> "Communication in crowded mazes"
# The runs with the intent round (comm_mazes.yaml's header, model.intent_round=true):
#   tokf-evaluate --config-dir sweeps --config-name comm_mazes_eval \
#     'hydra.sweeper.list_params={graph:[tokf_sage_intent,none_intent],hops:[3,1]}'
# The runs with a 15x15 field of view (comm_mazes.yaml's header, world.obs_radius=7):
#   tokf-evaluate --config-dir sweeps --config-name comm_mazes_eval \
#     'hydra.sweeper.list_params={graph:[tokf_sage_fov15,none_fov15],hops:[3,1]}'
# Each job writes outputs/eval/comm_mazes/pogema_mazes_1-4/<run>-<execution>/ (~4 min on one core).
defaults:
  - evaluate
  - override execution: pibt_give_way_make_way_until_goal_repair
  - override suite: pogema_mazes
  - _self_
  - override hydra/sweeper: list
  - override hydra/launcher: joblib

graph: tokf_sage
hops: 3
train_seed: 0
run: comm_mazes-${graph}-k${hops}-seed${train_seed}
policy: outputs/runs/${run}/policy.pt
suite:
  seeds: [1, 2, 3, 4]
  num_agents: [48, 64]
  simulator: tokf
out_dir: outputs/eval/comm_mazes/pogema_mazes_1-4/${run}-${hydra:runtime.choices.execution}
threads: 1
progress: false

hydra:
  mode: MULTIRUN
  sweep:
    dir: outputs/hydra/comm_mazes_eval/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    grid_params:
      train_seed: 0,1,2
    list_params:
      graph: [tokf_sage, sage, gso, gat, none]
      hops: [3, 3, 3, 3, 1]
