# The two commands of a fresh machine: `make demo` (the main job) and `make test`.
# Each creates .venv when it is missing. GPU users: see README, "Installing".
VENV ?= .venv
PYTHON ?= python3
BIN := $(VENV)/bin
SHARED ?= ../shared

.PHONY: install pogema browser demo reproduce test lint bench docs gpu-check clean-outputs

$(BIN)/.installed: pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $@

install: $(BIN)/.installed

# POGEMA 1.4.0 in an environment of its own (it pins numpy < 2 and pydantic 1): the POGEMA
# suites and the world benchmark run it as a subprocess. tokf-evaluate suite=pogema_* also
# creates it on first use.
POGEMA_VENV ?= outputs/venv-pogema
pogema: install
	$(BIN)/python -m tokf.suites.pogema setup --venv $(POGEMA_VENV)

# The main job: a fresh test set (10...60 robots on 20x20), every shipped model (each under the
# execution its file carries) plus ORCA, PIBT, no_learning and the expert evaluated on it, each
# learned planner's counterparts (PIBT under its execution, the network alone), the comparison
# table, Figs 5-6, learning vs no learning, an animation of the best planner at 40 robots;
# then lifelong (a robot on its goal gets the next): the best model under plain PIBT with its
# ranking biased by distance (pibt_distance, the lifelong execution) and PIBT itself under the
# same execution on the 40-robot maps, 128 steps, an animation and a replay page (tokf-view).
BEST := tokf_sage_k3_ctg_mixed
LIFELONG := mode=lifelong instances=outputs/data/demo/agents_040 max_steps=128 tasks.seed=0
demo: install
	$(BIN)/tokf-generate data=demo
	$(BIN)/tokf-evaluate --config-dir sweeps --config-name fig5_6 eval_data=demo
	$(BIN)/tokf-evaluate --config-dir sweeps --config-name no_learning eval_data=demo
	$(BIN)/tokf-animate eval_dir=outputs/eval/demo/agents_040/$(BEST) \
		out_file=outputs/report/animation.gif
	$(BIN)/tokf-evaluate $(LIFELONG) policy=$(BEST) execution=pibt_distance \
		out_dir=outputs/eval/demo-lifelong/agents_040/$(BEST)-pibt_distance
	$(BIN)/tokf-evaluate $(LIFELONG) policy=pibt execution=pibt_distance \
		out_dir=outputs/eval/demo-lifelong/agents_040/pibt-pibt_distance
	$(BIN)/tokf-animate eval_dir=outputs/eval/demo-lifelong/agents_040/$(BEST)-pibt_distance \
		out_file=outputs/report/lifelong.gif
	$(BIN)/tokf-view outputs/eval/demo-lifelong/agents_040/$(BEST)-pibt_distance \
		out_file=outputs/report/lifelong.html
	$(BIN)/tokf-report agents_data=demo

# The whole reproduction, training included: EXPERIMENT=cpu (hours on 2 cores) or paper (GPU:
# add TRAIN_ARGS='trainer=gpu hydra.launcher.n_jobs=1'). Runs resume: rerun to continue.
EXPERIMENT ?= cpu
TRAIN_ARGS ?=
reproduce: install
	$(BIN)/tokf-generate data=$(EXPERIMENT)
	$(BIN)/tokf-train --config-dir sweeps --config-name zoo experiment=$(EXPERIMENT) $(TRAIN_ARGS)
	$(BIN)/tokf-zoo out_dir=outputs/zoo-$(EXPERIMENT) experiment_name=$(EXPERIMENT) \
		test_instances=outputs/data/$(EXPERIMENT)/test eval_dir=outputs/eval/$(EXPERIMENT)-test
	$(BIN)/tokf-train --config-dir sweeps --config-name zoo_ctg experiment=$(EXPERIMENT) $(TRAIN_ARGS)
	$(BIN)/tokf-zoo 'jobs=outputs/hydra/zoo_ctg/*/*' out_dir=outputs/zoo-$(EXPERIMENT) \
		experiment_name=$(EXPERIMENT) test_instances=outputs/data/$(EXPERIMENT)/test \
		eval_dir=outputs/eval/$(EXPERIMENT)-test
	for sweep in ablation_num_samples ablation_theta_init ablation_weighting; do \
		$(BIN)/tokf-train --config-dir sweeps --config-name $$sweep experiment=$(EXPERIMENT) \
			$(TRAIN_ARGS) || exit 1; done
	$(BIN)/tokf-generate data=gen_agents
	$(BIN)/tokf-generate data=gen_size
	$(BIN)/tokf-evaluate --config-dir sweeps --config-name fig5_6 zoo=outputs/zoo-$(EXPERIMENT)
	$(BIN)/tokf-evaluate --config-dir sweeps --config-name no_learning zoo=outputs/zoo-$(EXPERIMENT)
	$(BIN)/tokf-evaluate --config-dir sweeps --config-name table2 zoo=outputs/zoo-$(EXPERIMENT)
	$(BIN)/tokf-animate eval_dir=outputs/eval/gen_agents/agents_040/cnn_only_ctg \
		out_file=outputs/report/animation.gif
	$(BIN)/tokf-report zoo_dir=outputs/zoo-$(EXPERIMENT) experiment_name=$(EXPERIMENT)

lint: install
	$(BIN)/ruff check tokf tests

# tokf-view's browser test drives Debian's headless Chromium (skipped, with its reason, without).
browser:
	@command -v chromium >/dev/null && command -v chromedriver >/dev/null || { \
		echo "installing chromium and chromium-driver (apt-get) for tokf-view's browser test"; \
		(apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
			chromium chromium-driver >/dev/null) || \
		echo "could not install chromium: tokf-view's browser test will be skipped"; }

test: lint pogema browser
	$(BIN)/python -m pytest

# docs/results.md, its pages under docs/results/ and the README's summary table from the data
# committed under docs/data/ (runs found under outputs/ join it first: LoRR, Fig 5, dense crowds).
docs: install
	$(BIN)/tokf-report docs_dir=docs

# On a machine with a CUDA GPU: a smoke training (trainer=gpu, bf16), the training and rollout
# benchmarks and one evaluation on cuda; writes outputs/gpu-check/report.md. A few minutes.
gpu-check: install
	$(BIN)/python -m tokf.bench.gpu_check

bench: install
	$(BIN)/python -m tokf.bench world
	$(BIN)/python -m tokf.bench expert
	$(BIN)/python -m tokf.bench data

clean-outputs:
	find outputs -mindepth 1 -not -name README.md -delete
