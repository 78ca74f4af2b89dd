# The League of Robot Runners 2023 main round (../shared/lorr, its README): nine lifelong floors,
# 100 to 10,000 robots, turning robots, 1 s a step, scored on errands (tasks finished) against the
# competition's best-known results. Each instance writes <instance>.output.json in the
# competition's format, a row of results.csv and a line of rollouts.jsonl; resume=auto keeps the
# instances an earlier run of the same settings finished.
#   tokf-evaluate suite=lorr2023 policy=pibt out_dir=outputs/eval/lorr2023/pibt
#   tokf-evaluate suite=lorr2023 policy=pibt 'suite.instances=[I-03,I-04]' suite.steps=100 ...
#   tokf-evaluate suite=lorr2023 policy=pibt 'suite.problems=[my_floor.json]' ...
#   tokf-evaluate suite=lorr2023 policy=pibt world.action_model=four_connected ...  (not comparable)
kind: lorr
name: lorr2023
root: ${shared_dir}/lorr/2023-main-round
instances: null         # e.g. [I-03, I-04]; null: all nine
problems: null          # problem JSON files in the competition's format (a floor of one's own)
steps: null             # null: each instance's simulation time (simulation_time.json)
step_time_limit: 1.0    # seconds a step; a decision that takes longer has every robot wait; null: none
action_model: turning  # the competition's; world.action_model=four_connected overrides it
default_steps: 1000     # suite.problems without a simulation time
best_known:             # errands, the archive's table (README); scored only at the full simulation time
  I-01: 10385
  I-02: 49186
  I-03: 3042
  I-04: 1741
  I-05: 7432
  I-06: 197275
  I-07: 5914
  I-08: 6059
  I-10: 194677
