# tokf-solve: one MovingAI instance with the expert.
#   tokf-solve map_file=M scen_file=S num_agents=N out=plan.json [solver=cbs|ecbs|lacam|rhcr] [time_limit=30]
map_file: null      # default: the map the scenario names, beside it
scen_file: ???
num_agents: ???
solver: cbs
time_limit: 30
weight: 1.1         # ECBS suboptimality bound
out: ???

hydra:
  job:
    chdir: false
  output_subdir: null
  run:
    dir: outputs/hydra/solve/${now:%Y-%m-%d_%H-%M-%S}
  job_logging:
    handlers:
      console:
        stream: ext://sys.stderr   # logs on stderr, so stdout stays for data
