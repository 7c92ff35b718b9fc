"""Stuck, or slow? Rerun paper-suite episodes with a longer no-progress limit.

The paper suite ends an episode as ``stuck`` after 10 s without 0.1 m of progress towards
the goal (:class:`probavoid.sim.scenario.Scenario`, ``stuck_time_s``). This reruns the
given seeds, the planner unchanged, with that limit raised to ``--stuck-s`` seconds (the
100-step time limit stays) and prints how each episode ends. An episode that then reaches
the goal was a slow detour cut short, not a robot with no way on. It is a diagnostic:
the benchmark's tables keep the 10 s limit.

``predictive`` runs as its field alone (``handoff=False``: no hand-off of erratic movers to
the sampled MPC), the planner whose failures the README's study of them is about.

    python tools/patience.py --pattern multi --seeds 102,222 --stuck-s 40
"""

from __future__ import annotations

import argparse
import dataclasses

from _args import seconds, seeds

from probavoid.scenarios.paper import PATTERNS, paper_scenario
from probavoid.sim.batch import EpisodeResult, simulate_batch


def rerun(
    pattern: str, seeds: list[int], stuck_s: float, planner: str = "predictive"
) -> list[EpisodeResult]:
    """The episodes of ``seeds`` with the no-progress limit raised to ``stuck_s`` seconds."""
    scenario = dataclasses.replace(paper_scenario(pattern), stuck_time_s=stuck_s)
    params = {"handoff": False} if planner == "predictive" else {}
    return simulate_batch(scenario, planner, seeds, **params)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pattern", default="multi", choices=PATTERNS)
    ap.add_argument("--seeds", required=True, type=seeds, help="comma-separated seeds")
    ap.add_argument("--stuck-s", type=seconds, default=40.0, help="no-progress limit, s")
    ap.add_argument("--planner", default="predictive")
    args = ap.parse_args()
    results = rerun(args.pattern, args.seeds, args.stuck_s, args.planner)
    for seed, res in zip(args.seeds, results, strict=True):
        print(f"{args.pattern} seed {seed}: {res.status} after {res.steps} steps", flush=True)


if __name__ == "__main__":
    main()
