"""How often does ``predictive`` hand the step to the sampled MPC?

Runs a suite's episodes with ``predictive`` at its defaults and counts, per group (pattern,
crowd size or recording), the steps the MPC planned (:attr:`PredictivePlanner.mode`):
because an obstacle was an erratic mover, or because the watchdog's deadline was near
(``handoff_late``), and the median wall-clock time of a ``plan()`` call by who planned it
(one process; a rough figure, the benchmarks are in ``benchmarks/``). The outcome of each
episode is the benchmark's; this only watches::

    python tools/handoff_share.py --suite paper --episodes 200
    python tools/handoff_share.py --suite ethucy --data ../shared/data/ethucy/biwi_eth.txt
    python tools/handoff_share.py --suite crowd --episodes 100 --humans 10
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from _args import count, seeds

from probavoid.bench import EpisodeSpec, suite_episodes
from probavoid.planners import make_planner
from probavoid.planners.predictive import PredictivePlanner
from probavoid.sim.batch import episode_info
from probavoid.sim.engine import EpisodeStepper


def first_seed(text: str) -> int:
    """``"5000"`` -> ``5000``: a seed >= 0; anything else is a one-line usage error."""
    values = seeds(text)
    if len(values) != 1:
        raise argparse.ArgumentTypeError(f"expected one seed, got {text!r}")
    return values[0]


def share(
    spec_list: Sequence[EpisodeSpec], params: dict[str, object], ms: dict[str, list[float]]
) -> dict[str, tuple[int, int, int, int]]:
    """Per group: (episodes, episodes with any MPC step, MPC steps, steps). ``ms`` gets the
    milliseconds of every ``plan()`` call, by mode."""
    out: dict[str, list[int]] = defaultdict(lambda: [0, 0, 0, 0])
    for spec in spec_list:
        sc = spec.scenario
        tracks = sc.obstacles(spec.seed)
        stepper = EpisodeStepper(sc, tracks, spec.seed, "predictive")
        planner = make_planner("predictive", **params)
        assert isinstance(planner, PredictivePlanner)
        planner.reset(episode_info(sc, tracks))
        while not stepper.done:
            histories, _ = stepper.observe()
            t0 = time.perf_counter()
            x_next = planner.plan(stepper.x, sc.goal, histories, sc.dt)
            ms[planner.mode].append(1e3 * (time.perf_counter() - t0))
            stepper.advance(x_next)
        row = out[spec.group]
        row[0] += 1
        row[1] += planner.mpc_steps > 0
        row[2] += planner.mpc_steps
        row[3] += planner.steps
    return {g: (r[0], r[1], r[2], r[3]) for g, r in out.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--suite", choices=("paper", "crowd", "ethucy"), required=True)
    ap.add_argument("--episodes", type=count, default=None, help="seeds (per pattern)")
    ap.add_argument("--first-seed", type=first_seed, default=0)
    ap.add_argument("--pattern", default=None, help="paper suite: only this pattern")
    ap.add_argument("--humans", type=count, default=5, help="crowd suite: ORCA humans")
    ap.add_argument("--data", type=Path, nargs="*", default=None, help="ETH/UCY files")
    ap.add_argument("--no-late", action="store_true", help="handoff_late=False")
    args = ap.parse_args()
    try:
        specs = suite_episodes(
            args.suite, args.episodes, args.first_seed, pattern=args.pattern,
            data=args.data, humans=args.humans,
        )
    except (ValueError, OSError) as err:  # unknown pattern, unreadable or malformed file
        ap.error(str(err))
    params: dict[str, object] = {"handoff_late": False} if args.no_late else {}
    ms: dict[str, list[float]] = {"field": [], "mpc": []}
    print("| group | episodes | episodes with an MPC step | MPC steps | share of steps |")
    print("| --- | --- | --- | --- | --- |")
    for g, (n, some, mpc, steps) in share(specs, params, ms).items():
        print(f"| {g} | {n} | {some} | {mpc} | {mpc / max(steps, 1):.3f} |")
    for mode, t in ms.items():
        if t:
            print(f"{mode}: median {np.median(t):.2f} ms a step, 95th percentile "
                  f"{np.percentile(t, 95):.2f} ms ({len(t)} steps)")


if __name__ == "__main__":
    main()
