# Every run of sweeps/comm_dense.yaml on data=dense's test splits (150 robots on 32x32, 500 on
# 50x50), under the dense planner's execution (chosen on data=dense's valid splits), 2 jobs at a
# time; the same execution without learning is sweeps/dense.yaml's no_learning row:
#   tokf-evaluate --config-dir sweeps --config-name comm_dense_eval
#   tokf-evaluate --config-dir sweeps --config-name dense    # (its no_learning rows, at least)
#   tokf-report                      # -> "Communication at density"
# The runs with the intent round (comm_dense.yaml's header, model.intent_round=true):
#   tokf-evaluate --config-dir sweeps --config-name comm_dense_eval \
#     'hydra.sweeper.list_params={graph:[tokf_sage_intent],hops:[3]}'
# The runs with a 15x15 field of view (comm_dense.yaml's header, world.obs_radius=7):
#   tokf-evaluate --config-dir sweeps --config-name comm_dense_eval \
#     'hydra.sweeper.list_params={graph:[tokf_sage_fov15,none_fov15],hops:[3,1]}'
# Each job writes outputs/eval/comm_dense/<split>/<run>-<execution>/.
defaults:
  - evaluate
  - _self_
  - override hydra/sweeper: list
  - override hydra/launcher: joblib

graph: tokf_sage
hops: 3
train_seed: 0
run: comm_dense-${graph}-k${hops}-seed${train_seed}
split: test_032_0150
policy: outputs/runs/${run}/policy.pt
instances: outputs/data/dense/${split}
out_dir: outputs/eval/comm_dense/${split}/${run}-${hydra:runtime.choices.execution}
batch_size: 10
threads: 1
progress: false

hydra:
  mode: MULTIRUN
  sweep:
    dir: outputs/hydra/comm_dense_eval/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    grid_params:
      train_seed: 0,1,2
      split: test_050_0500,test_032_0150
      execution: pibt_give_way_make_way_unstuck3
    list_params:
      graph: [tokf_sage, sage, gso, gat, none]
      hops: [3, 3, 3, 3, 1]
