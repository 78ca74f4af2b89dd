# tokf-generate: random maps, instances and expert solutions into a dataset folder.
#   tokf-generate data=cpu                      # all shards, all cores, resumable
#   tokf-generate data=paper shard=7            # one shard (e.g. one cluster job)
#   tokf-generate -m data=paper 'shard=range(0,60)' hydra/launcher=submitit_slurm
defaults:
  - data: cpu
  - _self_

out_dir: outputs/data/${data.name}
num_workers: null   # null: every core
seed: 0
shard: null         # null: every shard; an index: only that one
export: null        # movingai: also write <out_dir>/movingai/<split>/*.map + *.scen
progress: true

hydra:
  job:
    chdir: false
  run:
    dir: outputs/hydra/generate/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: outputs/hydra/generate-multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job_logging:
    handlers:
      console:
        stream: ext://sys.stderr   # logs on stderr, so stdout stays for data
