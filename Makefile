# probavoid — everything a fresh machine needs goes through these targets.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
OUT ?= out

.PHONY: install demo test lint bench bench-readme results ablation soak perception ros-bench clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev,ros,foxglove]'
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

## Benchmarks: latency, batch throughput and scaling, suites, peers, memory, study, dask
## (a few minutes; BENCH_ARGS=--full-study runs the study at 1,000,000 episodes)
bench: $(STAMP)
	MPLBACKEND=Agg $(PY) benchmarks/run.py --out $(OUT)/bench $(BENCH_ARGS)

## Write docs/performance.md and the README's short table from the last `make bench`
bench-readme: $(STAMP)
	MPLBACKEND=Agg $(PY) benchmarks/run.py --from-json $(OUT)/bench/bench.json --readme README.md

## The soak run: one simulated hour of the control loop at 50 Hz, every perception fault on
## (prints exceptions, non-finite commands, collisions, memory growth; SOAK_ARGS=--minutes 5)
soak: $(STAMP)
	MPLBACKEND=Agg $(PY) benchmarks/soak.py --json $(OUT)/soak.json $(SOAK_ARGS)

## Degradation curves under perception faults -> docs/perception.md, docs/figures/perception_*.png
perception: $(STAMP)
	MPLBACKEND=Agg $(PY) benchmarks/perception.py $(PERCEPTION_ARGS)

## Ablation of the predictive planner (each ingredient off in turn) -> $(OUT)/ablation
ablation: $(STAMP)
	MPLBACKEND=Agg $(PY) benchmarks/ablation.py --out $(OUT)/ablation

## Regenerate the README's result sections from fresh runs
results: $(STAMP)
	MPLBACKEND=Agg $(PY) benchmarks/results.py

## The ROS node's latency over Zenoh on localhost, 20 people at 20 Hz (about 2 minutes;
## ROS_BENCH_ARGS="--seconds 600 --planner paper" is the 10-minute run)
ros-bench: $(STAMP)
	MPLBACKEND=Agg $(PY) benchmarks/ros_latency.py --json $(OUT)/ros_latency.json $(ROS_BENCH_ARGS)

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache .mypy_cache .ruff_cache
