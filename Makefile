# probavoid — everything a fresh machine needs goes through these targets.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
OUT ?= out

.PHONY: install demo test lint bench results ablation clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

## Reproduce the paper: every figure plus summary.json in $(OUT)/paper
demo: $(STAMP)
	MPLBACKEND=Agg $(VENV)/bin/probavoid paper --out $(OUT)/paper

## The whole test suite (lint and type-check first: they are part of the contract)
test: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/mypy
	MPLBACKEND=Agg $(PY) -m pytest -q

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check src tests benchmarks || true
	$(VENV)/bin/mypy

bench: $(STAMP)
	MPLBACKEND=Agg $(PY) benchmarks/run.py --out $(OUT)/bench

## Ablation of the predictive planner (each ingredient off in turn) -> $(OUT)/ablation
ablation: $(STAMP)
	MPLBACKEND=Agg $(PY) tools/ablation.py --out $(OUT)/ablation

## Regenerate the README's result sections from fresh runs
results: $(STAMP)
	MPLBACKEND=Agg $(PY) tools/update_readme.py

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache .mypy_cache .ruff_cache
