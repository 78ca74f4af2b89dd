# MovingAI: the first N agents of each scenario for N on a grid, until success falls to 0,
# with the expert, discrete-ORCA and PIBT beside the policy asked for.
#   tokf-evaluate suite=movingai policy=tokf_sage_k3 out_dir=outputs/eval/movingai/tokf_sage_k3 \
#       [scen='outputs/data/X/movingai/test/*.scen'] [map=...]
kind: movingai
name: movingai
scen: ${shared_dir}/maps/random-32-32-10-random-1.scen   # top-level scen= / map= override
map: null
source: official        # generated: scenarios from tokf-generate export=movingai
num_agents: [10, 20, 30, 40, 60, 80, 100, 150, 200]
baselines: [expert, orca, pibt]
protocol: ${protocol}
expert:
  solver: cbs
  time_limit: 30
  fallback: ecbs
