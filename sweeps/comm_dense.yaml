# Communication at density (issue 19 §3): does fusing neighbours' knowledge pay where robots are
# crowded? TOKF-GraphSAGE, GraphSAGE, GNN-GSO and GATv2 (attention, model=gat; K = 3) against
# CNN-only, 3 seeds each, with the same observation (recipe=dense: the cost-to-go channel), the
# same data (data=dense_train, RHCR's plans of 150 robots on 32x32, 64 on 20x20 and 48 in mazes,
# 40 cases of each split), the same training (from scratch, supervised, no online expert:
# DAgger's labels depend on each model's own rollouts) and the same budget (3 epochs; the
# checkpoint chosen on dense_train's valid splits).
#   tokf-generate data=dense_train
#   tokf-train --config-dir sweeps --config-name comm_dense        # resumable: rerun it
#   tokf-evaluate --config-dir sweeps --config-name comm_dense_eval
#   tokf-report                      # -> "Communication at density", verdicts against CNN-only
# TOKF with a second communication round, the neighbours' tentative moves and where they stand
# (model.intent_round=true: tokf.models.intent), its runs named <graph>_intent:
#   tokf-train --config-dir sweeps --config-name comm_dense model.intent_round=true \
#     'run_name=comm_dense-${model.graph}_intent-k${model.hops}-seed${seed}' \
#     'hydra.sweeper.list_params={model:[tokf_sage,tokf_sage,tokf_sage],model.hops:[3,3,3],seed:[0,1,2]}'
# TOKF and CNN-only with a 15x15 field of view (world.obs_radius=7, 11x11 otherwise), their runs
# named <graph>_fov15:
#   tokf-train --config-dir sweeps --config-name comm_dense world.obs_radius=7 model.fov=15 \
#     'run_name=comm_dense-${model.graph}_fov15-k${model.hops}-seed${seed}' \
#     'hydra.sweeper.list_params={model:[tokf_sage,cnn_only,tokf_sage,cnn_only,tokf_sage,cnn_only],model.hops:[3,1,3,1,3,1],seed:[0,0,1,1,2,2]}'
# Runs: outputs/runs/comm_dense-<graph>-k<K>-seed<S>/ (~9 min each on one core, two at a time).
# Some of it, by replacing the list (as sweeps/seeds.yaml), e.g. attention alone:
#   tokf-train ... 'hydra.sweeper.list_params={model:[gat,gat,gat],model.hops:[3,3,3],seed:[0,1,2]}'
defaults:
  - train_base
  - _self_
  - override /recipe: dense

data_name: dense_train
online_expert: false
run_name: comm_dense-${model.graph}-k${model.hops}-seed${seed}
trainer:
  max_epochs: 3
module:
  lr: 1.0e-3       # from scratch (recipe=dense's 3e-4 is for fine-tuning)
callbacks:
  rollout_validation:
    num_cases: 20

hydra:
  sweep:
    dir: outputs/hydra/comm_dense/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    # Zipped, seed by seed: a sweep cut short holds whole comparisons.
    list_params:
      model: [tokf_sage, cnn_only, sage, gso, gat, tokf_sage, cnn_only, sage, gso, gat, tokf_sage, cnn_only, sage, gso, gat]
      model.hops: [3, 1, 3, 3, 3, 3, 1, 3, 3, 3, 3, 1, 3, 3, 3]
      seed: [0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2]
