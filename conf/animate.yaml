# tokf-animate: one evaluated case as an animated GIF (map, robots, goals, communication edges,
# towards/backwards neighbours of one robot).
#   tokf-animate eval_dir=outputs/eval/demo/agents_040/tokf_sage_k3        # the most telling case
#   tokf-animate eval_dir=... case=agents_040-0003 focus_agent=7 out_file=outputs/case3.gif
eval_dir: ???         # an evaluation folder: rollouts.jsonl + results.csv
case: null            # a case_id or an index; null: the first failure (deadlocks first), else the longest
out_file: ${eval_dir}/animation.gif
comm_radius: 7.0
focus_agent: null     # null: the first robot not on its goal at the end
fps: 4

hydra:
  job:
    chdir: false
  output_subdir: null
  run:
    dir: outputs/hydra/animate/${now:%Y-%m-%d_%H-%M-%S}
  job_logging:
    handlers:
      console:
        stream: ext://sys.stderr
