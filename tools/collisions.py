"""Why did it collide? The paper-suite collisions of ``predictive``, one by one.

Replays each given seed and, at the step that ends in a collision, looks at the planner's
worst-case first-step check (:meth:`PredictivePlanner.first_step_check`):

- how many of its candidate steps passed the check. None means the robot had walked into
  a pocket a step or more before: no step was safe against the obstacles' worst case;
- for each obstacle, whether its actual move stayed inside the reach disc that the check
  assumed (estimated from the obstacle's recent moves). A collision after a step that
  passed the check is an obstacle that moved farther than its disc allowed.

It is a diagnostic; it changes nothing in the planner or the benchmark::

    python tools/collisions.py --pattern multi --seeds 552,710,949
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass

import numpy as np
from _args import seeds

from probavoid.planners import make_planner
from probavoid.planners.predictive import PredictivePlanner
from probavoid.scenarios.paper import PATTERNS, paper_scenario
from probavoid.sim.batch import episode_info
from probavoid.sim.engine import EpisodeStepper


@dataclass(frozen=True)
class Collision:
    """The last step of an episode and the first-step check made before it."""

    status: str
    step: int
    candidates: int
    safe: int
    #: (obstacle, metres its move ended outside its reach disc, disc radius) for each
    #: obstacle whose move left its disc.
    outside: tuple[tuple[int, float, float], ...]


def diagnose(pattern: str, seed: int, **params: object) -> Collision:
    """Replay ``seed`` with ``predictive`` and describe its last step."""
    scenario = paper_scenario(pattern)
    tracks = scenario.obstacles(seed)
    stepper = EpisodeStepper(scenario, tracks, seed, "predictive")
    planner = make_planner("predictive", **params)
    assert isinstance(planner, PredictivePlanner)
    planner.reset(episode_info(scenario, tracks))
    while True:
        histories, _ = stepper.observe()
        x, k = stepper.x.copy(), stepper.steps
        cand, shortfall, disc_c, disc_r = planner.first_step_check(
            x, scenario.goal, histories, scenario.dt
        )
        stepper.advance(planner.plan(x, scenario.goal, histories, scenario.dt))
        if stepper.done:
            break
    moves = tracks.positions[k + 1] - tracks.positions[k]
    excess = np.hypot(*(moves - disc_c).T) - disc_r
    outside = tuple(
        (int(i), float(excess[i]), float(disc_r[i])) for i in np.flatnonzero(excess > 0)
    )
    return Collision(
        str(stepper.status), k, int(cand.shape[0]), int((shortfall == 0).sum()), outside
    )


def describe(pattern: str, seed: int, c: Collision) -> str:
    head = f"{pattern} seed {seed}: {c.status} at step {c.step}"
    if c.status != "collision":
        return head
    why = "no safe step (a pocket)" if c.safe == 0 else f"{c.safe} of {c.candidates} steps safe"
    outs = "; ".join(
        f"obstacle {i} moved {e:.2f} m outside its reach disc (r {r:.2f} m)"
        for i, e, r in c.outside
    )
    return f"{head}; {why}" + (f"; {outs}" if outs else "")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pattern", default="multi", choices=PATTERNS)
    ap.add_argument("--seeds", required=True, type=seeds, help="comma-separated seeds")
    args = ap.parse_args()
    for seed in args.seeds:
        print(describe(args.pattern, seed, diagnose(args.pattern, seed)), flush=True)


if __name__ == "__main__":
    main()
