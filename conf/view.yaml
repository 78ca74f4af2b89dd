# tokf-view: one run's replay as a self-contained HTML page (script and style inline, no network,
# no server): play, step, scrub, zoom, follow a robot (its path, goals, neighbours split towards /
# behind as TOKF splits them), robots coloured by state.
#   tokf-view outputs/eval/demo-lifelong/agents_040/pibt-pibt_distance       # -> RUN_DIR/view.html
#   tokf-view run_dir=outputs/eval/lorr2023/pibt case=I-03 out_file=outputs/report/i03.html
run_dir: ???          # a run folder with rollouts.jsonl (tokf-evaluate, any suite, the LoRR suite)
case: null            # a case_id or an index; null: as tokf-animate picks (LoRR: the first instance)
out_file: ${run_dir}/view.html
comm_radius: null     # null: the run's own where its summary.json says, else 7 (SPEC §2)
stuck_steps: 5        # a robot still this many steps (not on its goal) is drawn as stuck

hydra:
  job:
    chdir: false
  output_subdir: null
  run:
    dir: outputs/hydra/view/${now:%Y-%m-%d_%H-%M-%S}
  job_logging:
    handlers:
      console:
        stream: ext://sys.stderr
