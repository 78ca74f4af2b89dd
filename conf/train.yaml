# tokf-train: one imitation-learning run.
#   tokf-train experiment=cpu model=tokf_sage model.hops=3
#   tokf-train experiment=cpu model=sage resume=true        # continue from last.ckpt
#   tokf-train experiment=paper model=tokf_sage trainer=gpu
defaults:
  - _self_
  - execution: paper     # how the policy will be deployed (conf/execution; recipe=ctg: sample_pibt)
  - model: tokf_sage
  - trainer: cpu
  - logger: wandb
  - callbacks: default
  - recipe: paper        # paper | ctg | lifelong | dense; after callbacks: a recipe's callback settings win
  - experiment: cpu

experiment_name: cpu
data_name: cpu
data_dir: outputs/data/${data_name}
run_name: ${experiment_name}-${model.graph}-k${model.hops}${recipe_suffix}
out_dir: outputs/runs/${run_name}
seed: 0
resume: false          # true: continue from <out_dir>/checkpoints/last.ckpt; auto: if it exists
init_from: null        # a policy (shipped name, policy.pt or .ckpt) whose weights start the run
threads: null          # torch intra-op threads; null: torch's default (every core)
online_expert: true    # Li et al.'s DAgger-style data aggregation (callbacks.online_expert)

world:
  obs_radius: 5
  comm_radius: 7.0
  cost_to_go: false    # true: a 4th channel, the BFS cost-to-go over the window (robots know the map)

datamodule:
  _target_: tokf.training.datamodule.ImitationDataModule
  data_dir: ${data_dir}
  batch_size: 64
  num_workers: 0
  obs_radius: ${world.obs_radius}
  comm_radius: ${world.comm_radius}
  cost_to_go: ${world.cost_to_go}
  max_train_cases: null
  max_valid_cases: null
  seed: ${seed}
  train_splits: null     # null: [train]; several (e.g. team sizes 10, 20, 40): a mixed set
  valid_splits: null     # null: [valid]

module:
  _target_: tokf.training.module.ImitationModule
  _convert_: all
  model: ${model}
  lr: 1.0e-3
  weight_decay: 1.0e-5
  max_epochs: ${trainer.max_epochs}
  obs_radius: ${world.obs_radius}
  comm_radius: ${world.comm_radius}
  channels_last: true   # CPU convolution layout (same results, ~1.4x faster here)
  execution: ${execution}

hydra:
  job:
    chdir: false
  run:
    dir: ${out_dir}/hydra
  sweep:
    dir: outputs/hydra/train-multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job_logging:
    handlers:
      console:
        stream: ext://sys.stderr
