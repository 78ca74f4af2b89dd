# tokf-zoo: ship finished training runs as named models with a card (command, execution,
# config, history, test metrics; tokf/training/zoo.py). (Named zoo_export, not zoo:
# sweeps/zoo.yaml is the sweep that trains them.)
#   tokf-zoo                                    # the zoo sweep's runs -> tokf/zoo (shipped)
#   tokf-zoo out_dir=outputs/zoo-cpu            # a fresh reproduction's own zoo
#   tokf-zoo 'jobs=outputs/runs/*/hydra' names=[tokf_sage_k3]
#   tokf-zoo 'jobs=outputs/runs/cpu_long-*/hydra' experiment_name=cpu_long name_suffix=_long
#   tokf-zoo 'jobs=outputs/runs/mixed-*/hydra' experiment_name=cpu_long name_suffix=_mixed \
#       execution=pibt_give_way_make_way_until_goal   # the execution chosen on held-out data
defaults:
  - execution: default  # the run's own; a preset (conf/execution) the shipped files carry instead
  - _self_

jobs: outputs/hydra/zoo/*/*          # glob of Hydra job folders (.hydra/ inside)
out_dir: tokf/zoo
names: null                          # null: every finished run; or a list of shipped names
experiment_name: cpu                 # only runs of this experiment_name (null: any)
name_suffix: ""                      # appended to every name, e.g. _long for cpu_long runs
checkpoint: best                     # best: the run's policy.pt (best.ckpt); or a checkpoint of
                                     # its checkpoints/ (last: the final epoch), chosen on held-out data
test_instances: outputs/data/cpu/test  # null: no test evaluation on the cards
eval_dir: outputs/eval/zoo-test
threads: null
progress: true

hydra:
  job:
    chdir: false
  output_subdir: null
  run:
    dir: outputs/hydra/zoo-export/${now:%Y-%m-%d_%H-%M-%S}
  job_logging:
    handlers:
      console:
        stream: ext://sys.stderr
