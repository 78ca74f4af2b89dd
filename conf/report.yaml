# tokf-report: the paper's figures and tables from finished evaluations and training runs, and
# the headline results page (results.md) from the data committed under docs/data/.
#   tokf-report                                  # everything found under outputs/
#   tokf-report agents_data=demo out_dir=outputs/report
#   tokf-report docs_dir=docs                    # also (re)write docs/results.md
eval_dir: outputs/eval         # <eval_data>/<split>/<policy>/summary.json + results.csv
runs_dir: outputs/runs         # <run>/csv/metrics.csv + run.json (Figs 7-8, Table 1, ablations)
zoo_dir: tokf/zoo              # model cards (training time, test metrics) when runs are absent
agents_data: gen_agents        # Figs 5-6: 20x20 throughout (a density stress test), protocol tokf
li_data: li_agents             # Fig 9: Li et al.'s sets (the map grows with the team), protocol li
size_data: gen_size            # the evaluation set of Table 2
scale_data: scale              # the many-robots table (sweeps/scale.yaml)
dense_data: dense              # the dense-crowds table (sweeps/dense.yaml, its test splits)
experiment_name: cpu           # which training runs (<experiment>-...) Figs 7-8 and Table 1 use
seeds_csv: docs/data/seeds_per_run.csv        # the seeds study's per-run rows (sweeps/seeds.yaml)
comm_dir: docs/data                           # the communication studies' <study>_per_run.csv (sweeps/comm_*.yaml)
headline_csv: docs/data/headline.csv          # the headline results: a row per measured number
headline_suites_csv: docs/data/headline_suites.csv  # what each suite of headline_csv is
lorr_csv: docs/data/lorr2023.csv              # the League of Robot Runners' rows (suite=lorr2023 runs join them)
paper_csv: docs/data/paper_fig5.csv          # Fig 5 of the paper's models (the front page; an agents_data evaluation replaces it)
dense_csv: docs/data/dense_crowds.csv         # the dense crowds' test rows (the front page; a dense_data evaluation replaces them)
wandb_dir: null                # evaluations logged with tokf-evaluate tracking=wandb (its tracking.dir) join eval_dir's
docs_dir: null                 # docs: write <docs_dir>/results.md too (the page the README links)
readme: README.md              # with docs_dir: its generated block gets the summary table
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
