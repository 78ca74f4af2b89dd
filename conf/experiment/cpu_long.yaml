# @package _global_
# The paper's 30,000 cases (data=paper) on this 2-core machine: <= 2 hours a run, one core.
#   tokf-generate data=paper                                             # ~2 minutes
#   tokf-train experiment=cpu_long recipe=ctg model=tokf_sage model.hops=3 threads=1
# An epoch over the 21,000 training cases (plus the online expert's) takes ~15-20 minutes
# on one core; max_time (the training loop's clock: validation and data loading come on top)
# stops a slow run in time, keeping its best checkpoint.
experiment_name: cpu_long
data_name: paper
trainer:
  max_epochs: 7
  max_time: "00:01:55:00"
callbacks:
  rollout_validation:
    num_cases: 200
  online_expert:
    num_cases: 500
