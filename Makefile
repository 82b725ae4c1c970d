PY ?= python3
VENV := .venv
BIN := $(VENV)/bin

.DEFAULT_GOAL := help

help:  ## Show this help
	@grep -E '^[a-zA-Z_-]+:.*?## ' $(MAKEFILE_LIST) | awk 'BEGIN {FS = ":.*?## "}; {printf "  %-10s %s\n", $$1, $$2}'

$(BIN)/fmnbench: pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[dev]'
	@touch $@

install: $(BIN)/fmnbench  ## Create .venv and install fmnbench with its dev extra

test: install  ## Run the test suite
	$(BIN)/pytest -q

test-fast: install  ## Run the tests without the slow ones
	$(BIN)/pytest -q -m "not slow"

reproduce: install  ## Set up and run the main job: fmnbench reproduce fig5 (paper scale)
	$(BIN)/fmnbench reproduce fig5

figures: install  ## Regenerate paper_figures/ (scaling, resilience, routing, all figures, CLAIMS.md)
	$(BIN)/fmnbench scale --n 1e6 --out results/scale
	$(BIN)/fmnbench resilience --out results/resilience
	$(BIN)/fmnbench routing --out results/routing --no-progress
	$(BIN)/fmnbench reproduce all --out results
	$(BIN)/python -m fmnbench.publish results paper_figures

bench: install  ## Run the side-by-side benchmarks in bench/
	$(BIN)/python bench/bench_fmn.py
	$(BIN)/python bench/bench_efficiency.py
	$(BIN)/python bench/bench_fmm.py
	$(BIN)/python bench/bench_motion.py
	$(BIN)/python bench/bench_cold.py

lint: install  ## Lint with ruff
	$(BIN)/ruff check fmnbench tests bench

clean:  ## Remove the virtual environment, caches and build outputs
	rm -rf $(VENV) .pytest_cache .ruff_cache .hypothesis build dist *.egg-info

.PHONY: help install test test-fast reproduce figures bench lint clean
