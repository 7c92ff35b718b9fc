"""Degradation curves (issue 23): success and collision against each perception fault, for
``orca``, ``paper`` and ``predictive``, on the crowd and dense suites (held-out seeds).

Each point is one ``probavoid bench --suite S --planners orca,paper,predictive
--perception F=V --episodes N --first-seed 5000 --json``; the curves vary one fault at a
time (position noise σ, dropout, latency), the others off. Writes
``docs/figures/perception_<suite>.png`` and the ``perception-results`` block of
``docs/perception.md``; each bench's JSON is kept in ``out/perception`` (a rerun at the same
commit reuses it).

    python benchmarks/perception.py                      # make perception
    python benchmarks/perception.py --crowd-episodes 40 --dense-episodes 10   # quicker
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from results import replace_block  # noqa: E402

CLI = [sys.executable, "-m", "probavoid.cli"]
PLANNERS = ("orca", "paper", "predictive")
FAULTS = {
    "noise": ("position noise σ (m)", (0.0, 0.05, 0.1, 0.2, 0.3)),
    "dropout": ("dropout (probability per frame)", (0.0, 0.1, 0.2, 0.3, 0.5)),
    "latency": ("latency (s)", (0.0, 0.1, 0.2, 0.3, 0.5)),
}
HELD_OUT = 5000
KEPT = ROOT / "out" / "perception"


def _commit() -> str:
    return subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True,
                          text=True).stdout.strip()  # fmt: skip


def bench(suite: str, fault: str, value: float, episodes: int) -> dict[str, Any]:
    """One point: the bench JSON (kept under the commit and the arguments)."""
    args = ["bench", "--suite", suite, "--planners", ",".join(PLANNERS), "--episodes",
            str(episodes), "--first-seed", str(HELD_OUT), "--json", "--workers", "1"]  # fmt: skip
    if value > 0:
        args += ["--perception", f"{fault}={value:g}"]
    key = hashlib.sha256(" ".join([_commit(), *args]).encode()).hexdigest()[:16]
    kept = KEPT / f"{key}.json"
    if kept.exists():
        return dict(json.loads(kept.read_text()))
    run = subprocess.run([*CLI, *args], check=True, capture_output=True, text=True, cwd=ROOT)
    KEPT.mkdir(parents=True, exist_ok=True)
    kept.write_text(run.stdout)
    return dict(json.loads(run.stdout))


def run_grid(episodes: dict[str, int], jobs: int) -> dict[str, dict[str, list[dict[str, Any]]]]:
    """``{suite: {fault: [bench JSON per value]}}``; the fault-free point is run once."""
    points = [(suite, fault, value) for suite in episodes for fault, (_, values) in
              FAULTS.items() for value in values]  # fmt: skip
    unique = sorted({(s, f if v > 0 else "none", v) for s, f, v in points})
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        done = dict(zip(unique, pool.map(lambda p: bench(p[0], p[1], p[2], episodes[p[0]]),
                                          unique), strict=True))  # fmt: skip
    out: dict[str, dict[str, list[dict[str, Any]]]] = {}
    for s, f, v in points:
        out.setdefault(s, {}).setdefault(f, []).append(done[(s, f if v > 0 else "none", v)])
    return out


def figure(suite: str, grid: dict[str, list[dict[str, Any]]], path: Path, episodes: int) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5), sharey="row")
    colours = {"orca": "tab:blue", "paper": "tab:orange", "predictive": "tab:green"}
    for col, (fault, (label, values)) in enumerate(FAULTS.items()):
        for row, metric in enumerate(("success_rate", "collision_rate")):
            ax = axes[row, col]
            for p in PLANNERS:
                ys = [g["planners"][p][metric] for g in grid[fault]]
                lo = [g["planners"][p][metric.replace("_rate", "_ci95")][0] for g in grid[fault]]
                hi = [g["planners"][p][metric.replace("_rate", "_ci95")][1] for g in grid[fault]]
                ax.plot(values, ys, "o-", color=colours[p], label=p)
                ax.fill_between(values, lo, hi, color=colours[p], alpha=0.15)
            ax.set_ylim(-0.02, 1.02)
            ax.grid(alpha=0.3)
            if row == 1:
                ax.set_xlabel(label)
            if col == 0:
                ax.set_ylabel(metric.replace("_rate", "").replace("_", " "))
    axes[0, 0].legend(loc="lower left")
    fig.suptitle(f"{suite} suite, {episodes} held-out episodes per point (seeds from "
                 f"{HELD_OUT}); bands: 95 % intervals")  # fmt: skip
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def table(grid: dict[str, dict[str, list[dict[str, Any]]]], episodes: dict[str, int]) -> str:
    lines = []
    for suite, faults in grid.items():
        lines.append(f"**{suite}** ({episodes[suite]} episodes per point, seeds from "
                     f"{HELD_OUT}; success / collision):\n")  # fmt: skip
        lines.append("| fault | value | " + " | ".join(f"`{p}`" for p in PLANNERS) + " |")
        lines.append("| --- | --- |" + " --- |" * len(PLANNERS))
        for fault, runs in faults.items():
            for value, g in zip(FAULTS[fault][1], runs, strict=True):
                cells = [f"{g['planners'][p]['success_rate']:.3f} / "
                         f"{g['planners'][p]['collision_rate']:.3f}" for p in PLANNERS]  # fmt: skip
                lines.append(f"| {fault} | {value:g} | " + " | ".join(cells) + " |")
        lines.append(f"\n![{suite}](figures/perception_{suite}.png)\n")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--crowd-episodes", type=int, default=200)
    ap.add_argument("--dense-episodes", type=int, default=50)
    ap.add_argument("--jobs", type=int, default=2, help="benches at once (each one process)")
    args = ap.parse_args()
    episodes = {"crowd": args.crowd_episodes, "dense": args.dense_episodes}
    grid = run_grid(episodes, args.jobs)
    for suite in grid:
        figure(suite, grid[suite], ROOT / "docs" / "figures" / f"perception_{suite}.png",
               episodes[suite])  # fmt: skip
    doc = ROOT / "docs" / "perception.md"
    doc.write_text(replace_block(doc.read_text(), "perception-results", table(grid, episodes),
                                 "docs/perception.md"))  # fmt: skip
    print("docs/perception.md: perception-results updated; figures in docs/figures")


if __name__ == "__main__":
    main()
