# The two commands of a fresh machine: `make demo` (the main job) and `make test`.
# Each creates .venv when it is missing. GPU users: see README, "Installing".
VENV ?= .venv
PYTHON ?= python3
BIN := $(VENV)/bin
SHARED ?= ../shared

.PHONY: install demo test lint bench clean-outputs

$(BIN)/.installed: pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $@

install: $(BIN)/.installed

demo: install
	$(BIN)/tokf-generate data=cpu
	$(BIN)/python -m tokf.data.show outputs/data/cpu --split test --cases 3
	$(BIN)/tokf-solve scen_file=$(SHARED)/maps/random-32-32-10-random-1.scen num_agents=30 \
		out=outputs/demo/random-32-32-10-random-1.30.json

lint: install
	$(BIN)/ruff check tokf tests

test: lint
	$(BIN)/python -m pytest

bench: install
	$(BIN)/python -m tokf.bench world
	$(BIN)/python -m tokf.bench expert
	$(BIN)/python -m tokf.bench data

clean-outputs:
	find outputs -mindepth 1 -not -name README.md -delete
