# tokf-report: the paper's figures and tables from finished evaluations and training runs.
#   tokf-report                                  # everything found under outputs/
#   tokf-report agents_data=demo out_dir=outputs/report
eval_dir: outputs/eval         # <eval_data>/<split>/<policy>/summary.json + results.csv
runs_dir: outputs/runs         # <run>/csv/metrics.csv + run.json (Figs 7-8, Table 1, ablations)
zoo_dir: tokf/zoo              # model cards (training time, test metrics) when runs are absent
agents_data: gen_agents        # Figs 5-6: 20x20 throughout (a density stress test), protocol tokf
li_data: li_agents             # Fig 9: Li et al.'s sets (the map grows with the team), protocol li
size_data: gen_size            # the evaluation set of Table 2
scale_data: scale              # the many-robots table (sweeps/scale.yaml)
experiment_name: cpu           # which training runs (<experiment>-...) Figs 7-8 and Table 1 use
out_dir: outputs/report

hydra:
  job:
    chdir: false
  output_subdir: null
  run:
    dir: outputs/hydra/report/${now:%Y-%m-%d_%H-%M-%S}
  job_logging:
    handlers:
      console:
        stream: ext://sys.stderr
