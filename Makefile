# Entry points of the project. `make` alone lists them.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# The lessons, then the evidence notebooks behind them (each runs on its own, in any order).
NOTEBOOKS := $(sort $(wildcard notebooks/[0-9]*.ipynb)) $(sort $(wildcard notebooks/evidence/[0-9]*.ipynb))
# Fixed seed for Python's hash so set/dict orders cannot move a figure between runs.
export PYTHONHASHSEED := 0
export MPLBACKEND := Agg
# Processes for tests, figures and knobs: one per core, at most 4; WORKERS=N sets them, WORKERS=0 runs
# the tests in this process and the notebooks one at a time.
WORKERS ?= $(shell n=$$(getconf _NPROCESSORS_ONLN 2>/dev/null || echo 1); [ $$n -gt 4 ] && n=4; echo $$n)
TEST_PROCESSES := $(if $(filter 0,$(WORKERS)),,-n $(WORKERS))
# A notebook's cells share one kernel: each notebook stays whole in one process.
NOTEBOOK_PROCESSES := $(if $(TEST_PROCESSES),$(TEST_PROCESSES) --dist loadfile)
# Notebooks executed at once by `make figures` and `make knobs` (each writes only its own figures).
FIGURE_JOBS := $(if $(filter 0,$(WORKERS)),1,$(WORKERS))
# Where `make data` finds the original public data sets (one folder per set, as downloaded).
SOURCE ?= ../shared/data

.DEFAULT_GOAL := help
.PHONY: help env figures test lint unit notebooks knobs lab bench defaults data clean

help: ## List the targets
	@echo "Pedestrian dead reckoning — a replication of a 2009 thesis. Targets:"
	@grep -E '^[a-z]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-9s %s\n", $$1, $$2}'

$(STAMP): requirements.lock pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade "pip>=23"
	$(BIN)/python -m pip install --quiet -r requirements.lock
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	@touch $(STAMP)

env: $(STAMP) ## Create .venv from python3 and install the exact versions of requirements.lock

figures: $(STAMP) ## Execute every notebook on a fresh kernel (several at once, one per core), writing figures/
	@printf '%s\n' $(NOTEBOOKS) | xargs -P $(FIGURE_JOBS) -n 1 env PDR_WRITE_FIGURES=1 $(BIN)/jupyter nbconvert \
	  --to notebook --execute --inplace --ExecutePreprocessor.timeout=1800 --ExecutePreprocessor.record_timing=False \
	  '--ExecutePreprocessor.extra_arguments=["--log-level=ERROR"]' \
	  || { echo "make figures: a notebook failed (its error is above)"; exit 1; }
	@$(BIN)/python -m pdr_lib.notebook_tools strip $(NOTEBOOKS)

lint: $(STAMP) ## ruff on the library, tests, benchmarks and notebooks
	$(BIN)/ruff check pdr_lib tests benchmarks notebooks

unit: $(STAMP) ## pytest on tests/
	$(BIN)/python -m pytest -q $(TEST_PROCESSES) tests

notebooks: $(STAMP) ## Execute every notebook under nbval (result cells assert the numbers)
	$(BIN)/python -m pytest -q -p no:cacheprovider $(NOTEBOOK_PROCESSES) --nbval-lax --nbval-current-env \
	  $(NOTEBOOKS)

test: lint unit notebooks ## ruff, pytest on tests/, and nbval on every notebook

knobs: $(STAMP) ## Execute every notebook with its parameters turned (its "# make knobs:" line): runs to the end
	@printf '%s\n' $(NOTEBOOKS) | xargs -P $(FIGURE_JOBS) -n 1 $(BIN)/python -m pdr_lib.notebook_tools knobs \
	  || { echo "make knobs: a notebook failed with its knobs turned (above)"; exit 1; }

# Figures inline (the Agg default above is for batch runs); root (containers) needs --allow-root.
lab: $(STAMP) ## Open JupyterLab in the project environment
	env -u MPLBACKEND $(BIN)/jupyter lab $(if $(filter 0,$(shell id -u)),--allow-root) notebooks/

bench: $(STAMP) ## Speed and memory benchmarks (figures printed, targets checked)
	@status=0; for b in $(sort $(wildcard benchmarks/bench_*.py)); do \
	  echo "== $$b"; $(BIN)/python "$$b" || status=1; done; exit $$status

defaults: $(STAMP) ## Every candidate default on every data set beside the plain baselines; leave one set out (D-0.8)
	$(BIN)/python benchmarks/defaults.py

data: $(STAMP) ## Re-convert the original data sets (sources in each data/*/DATACARD.md; SOURCE=their folder) into data/
	$(BIN)/python -m pdr_lib.datasets --source $(SOURCE) --out data

clean: ## Remove the environment and caches (figures/ and data/ stay: they are tracked)
	rm -rf $(VENV) .pytest_cache .ruff_cache build *.egg-info pdr_lib.egg-info
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
