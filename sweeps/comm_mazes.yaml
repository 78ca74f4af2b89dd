# Communication in crowded mazes (issue 19 §3, beside sweeps/comm_dense.yaml's open crowds): does
# fusing neighbours' knowledge pay in one-cell corridors? TOKF-GraphSAGE, GraphSAGE, GNN-GSO and
# GATv2 (K = 3) against CNN-only, 3 seeds each, alike in all but the graph: the cost-to-go
# channel, the data (data=maze_crowds_lns: LaCAM's plans refined by LNS, 60 cases each of 32 and
# 48 robots in 20x20 mazes, none of POGEMA's), the training (from scratch, supervised, no online
# expert, 3 epochs) and the execution (the mazes' repair preset, validated on maze_crowds's own
# 48-robot mazes, the checkpoint chosen there). Without the distance bias (recipe=maze_repair's
# w = 1): the learned ranking alone decides the moves it ranks.
#   tokf-generate data=maze_crowds_lns
#   tokf-train --config-dir sweeps --config-name comm_mazes        # resumable: rerun it
#   tokf-evaluate --config-dir sweeps --config-name comm_mazes_eval
#   tokf-report                      # -> "Communication in crowded mazes"
# The same families with a second communication round, the neighbours' tentative moves and where
# they stand (model.intent_round=true: tokf.models.intent), their runs named <graph>_intent:
#   tokf-train --config-dir sweeps --config-name comm_mazes model.intent_round=true \
#     'run_name=comm_mazes-${model.graph}_intent-k${model.hops}-seed${seed}' \
#     'hydra.sweeper.list_params={model:[tokf_sage,cnn_only,tokf_sage,cnn_only,tokf_sage,cnn_only],model.hops:[3,1,3,1,3,1],seed:[0,0,1,1,2,2]}'
# TOKF and CNN-only with a 15x15 field of view (world.obs_radius=7, 11x11 otherwise), their runs
# named <graph>_fov15:
#   tokf-train --config-dir sweeps --config-name comm_mazes world.obs_radius=7 model.fov=15 \
#     'run_name=comm_mazes-${model.graph}_fov15-k${model.hops}-seed${seed}' \
#     'hydra.sweeper.list_params={model:[tokf_sage,cnn_only,tokf_sage,cnn_only,tokf_sage,cnn_only],model.hops:[3,1,3,1,3,1],seed:[0,0,1,1,2,2]}'
# Runs: outputs/runs/comm_mazes-<graph>-k<K>-seed<S>/ (~5 min each on one core, two at a time).
defaults:
  - train_base
  - _self_
  - override /recipe: maze_repair

data_name: maze_crowds_lns
online_expert: false
run_name: comm_mazes-${model.graph}-k${model.hops}-seed${seed}
execution:
  distance_weight: 0.0
trainer:
  max_epochs: 3
module:
  lr: 1.0e-3       # from scratch (recipe=maze_repair's 3e-4 is for fine-tuning)
callbacks:
  rollout_validation:
    num_cases: 20

hydra:
  sweep:
    dir: outputs/hydra/comm_mazes/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    # Zipped, seed by seed: a sweep cut short holds whole comparisons.
    list_params:
      model: [tokf_sage, cnn_only, sage, gso, gat, tokf_sage, cnn_only, sage, gso, gat, tokf_sage, cnn_only, sage, gso, gat]
      model.hops: [3, 1, 3, 3, 3, 3, 1, 3, 3, 3, 3, 1, 3, 3, 3]
      seed: [0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2]
