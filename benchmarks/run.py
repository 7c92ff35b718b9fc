"""Benchmarks: planning-step latency and suite wall time (medians, this machine).

    python benchmarks/run.py --out out/bench

Prints a table and writes ``bench.json``. Timing lives here, never in the tests.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

import probavoid as pa


def _median_time(fn, repeat: int, number: int) -> float:
    """Median seconds per call over ``repeat`` rounds of ``number`` calls."""
    rounds = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        rounds.append((time.perf_counter() - t0) / number)
    return statistics.median(rounds)


def planning_latency(n_obstacles: int, rng: np.random.Generator) -> float:
    planner = pa.make_planner("paper")
    hist = rng.normal(size=(n_obstacles, 6, 2)).cumsum(axis=1)
    x, goal = np.zeros(2), np.array([10.0, 10.0])
    number = max(1, 2000 // max(1, n_obstacles))
    return _median_time(lambda: planner.plan(x, goal, hist), repeat=7, number=number)


def suite_wall_time(planner: str, seeds: int) -> float:
    t0 = time.perf_counter()
    for pattern in pa.PATTERNS[:4]:
        sc = pa.paper_scenario(pattern)
        for s in range(seeds):
            pa.simulate(sc, planner, seed=s)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", type=Path, default=Path("out/bench"))
    ap.add_argument("--seeds", type=int, default=100)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    rows = {}
    for n in (1, 10, 100, 1000):
        rows[f"paper plan() latency, N={n} [us]"] = planning_latency(n, rng) * 1e6
    rows[f"paper suite 4 patterns x {args.seeds} seeds [s]"] = suite_wall_time("paper", args.seeds)
    machine = {
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "machine": platform.machine(),
        "numpy": np.__version__,
    }
    table = Table(title=f"probavoid benchmarks ({machine['cpus']} cores, medians)")
    table.add_column("measurement")
    table.add_column("value", justify="right")
    for k, v in rows.items():
        table.add_row(k, f"{v:.2f}")
    Console().print(table)
    args.out.mkdir(parents=True, exist_ok=True)
    report = {"machine": machine, "results": rows}
    (args.out / "bench.json").write_text(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
