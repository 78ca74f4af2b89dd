# tokf-evaluate: roll a policy out and write results.csv, rollouts.jsonl, summary.json.
#   tokf-evaluate policy=outputs/runs/cpu-tokf_sage-k3/checkpoints/best.ckpt \
#       instances=outputs/data/cpu/test out_dir=outputs/eval/tokf_sage_k3
#   tokf-evaluate policy=orca instances=outputs/data/cpu/test out_dir=outputs/eval/orca
#   tokf-evaluate policy=expert 'instances=../shared/maps/*.scen' num_agents=20 out_dir=...
#   tokf-evaluate policy=tokf_sage_k3 execution=sample_pibt instances=... out_dir=...
#   tokf-evaluate suite=pogema_random policy=pibt out_dir=outputs/eval/pogema_random/pibt
#   tokf-evaluate suite=movingai policy=tokf_sage_k3 out_dir=outputs/eval/movingai/tokf_sage_k3
#   tokf-evaluate mode=lifelong policy=pibt instances=outputs/data/cpu/test out_dir=outputs/eval/ll
defaults:
  - execution: default  # the policy's own; a preset of conf/execution, or execution.<key>=...
  - suite: null         # pogema_random | pogema_mazes | pogema_warehouse | movingai, and the
                        # lifelong pogema_lmapf_random | pogema_lmapf_mazes | pogema_lmapf_warehouse
                        # | lorr2023 (the League of Robot Runners 2023, turning robots)
  - tracking: null      # wandb: log the evaluation to Weights & Biases (offline; conf/tracking/)
  - _self_

world:
  action_model: null  # four_connected | turning (LoRR's MAPF_T: suite=lorr2023); null: the suite's own
policy: ???           # a shipped model's name, a policy.pt / .ckpt path, pibt, no_learning, orca or expert
instances: null       # a dataset split folder, or a glob of .scen files (.map beside them); not with suite=
num_agents: null      # required with .scen files
out_dir: ???
protocol: tokf        # tokf (SPEC §5: strict success, 3 T*) | li (latched success, rate x (T* + 1))
mode: oneshot         # oneshot (reach the goals once) | lifelong (a robot on its goal gets the next)
max_steps: 256        # mode=lifelong: the episode's steps (throughput = goals reached / max_steps)
tasks:                # mode=lifelong: after a case's goals, seeded ones (POGEMA's generator);
  seed: 0             # .scen files: robot i's goals are lines i, i+N, i+2N, ... (cycled)
batch_size: 64        # cases rolled out together (one forward pass per step for all)
seed: 0               # shielding's and sampling's tie-breaks
device: cpu
sampling: null        # SAGE kinds: full | sample neighbours at evaluation (null: as trained)
progress: true
resume: false         # lifelong suites: true reads back the episodes out_dir has, auto if it has
                      # any, [dir, ...] those of other runs of the same (shards, suite.shard=i/n)
threads: null         # torch intra-op threads; null: torch's default (every core)
zoo: null             # a folder of <name>.pt looked up before the shipped tokf/zoo
rhcr:                 # policy=rhcr's settings; null: the POGEMA benchmark's RHCR (results name the changed ones)
  window: null        # planning window w (10)
  horizon: null       # replanning period h (5)
  time_limit: null    # seconds of wall clock per replan (10)
  plan_new_goals: null  # tasks not known: plan a robot given a new goal at once (true)
  known_goals: null   # tasks known (lifelong rollouts, LMAPF suites): next goals a windowed path goes on to (4)
  seed: null          # tie-breaks of robots left unplanned (0)
expert:               # for .scen files: the reference T* and FT*
  solver: auto        # auto (CBS's optimum where it can finish, ECBS or LaCAM + LNS beyond) | cbs | ecbs | lacam
  time_limit: 30
  fallback: null      # with a named solver: tried where it gives up (ecbs, or lacam)
shared_dir: ../shared # the public data beside the checkout (POGEMA suites, MovingAI maps)
scen: null            # suite=movingai: a glob of .scen files (default: the suite's)
map: null             # suite=movingai: a .map replacing the one each scenario names
pogema_venv: outputs/venv-pogema  # POGEMA 1.4.0's own environment, created on first use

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
