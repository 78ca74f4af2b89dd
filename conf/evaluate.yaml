# tokf-evaluate: roll a policy out and write results.csv, rollouts.jsonl, summary.json.
#   tokf-evaluate policy=outputs/runs/cpu-tokf_sage-k3/checkpoints/best.ckpt \
#       instances=outputs/data/cpu/test out_dir=outputs/eval/tokf_sage_k3
#   tokf-evaluate policy=orca instances=outputs/data/cpu/test out_dir=outputs/eval/orca
#   tokf-evaluate policy=expert 'instances=../shared/maps/*.scen' num_agents=20 out_dir=...
policy: ???           # a checkpoint or policy.pt path, a shipped model's name, orca or expert
instances: ???        # a dataset split folder, or a glob of .scen files (.map beside them)
num_agents: null      # required with .scen files
out_dir: ???
batch_size: 64        # cases rolled out together (one forward pass per step for all)
seed: 0               # shielding's tie-breaks
device: cpu
sampling: null        # SAGE kinds: full | sample neighbours at evaluation (null: as trained)
progress: true
threads: null         # torch intra-op threads; null: torch's default (every core)
zoo: null             # a folder of <name>.pt looked up before the shipped tokf/zoo
expert:               # for .scen files: the reference T* and FT*
  solver: cbs
  time_limit: 30

hydra:
  job:
    chdir: false
  output_subdir: null
  run:
    dir: outputs/hydra/evaluate/${now:%Y-%m-%d_%H-%M-%S}
  job_logging:
    handlers:
      console:
        stream: ext://sys.stderr
