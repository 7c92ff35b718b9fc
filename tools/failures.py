"""Why did it fail? The paper-suite collisions and stuck episodes of ``predictive``.

Replays each given seed with the planner's defaults, as its field alone
(``handoff=False``: no hand-off of erratic movers to the sampled MPC, whose steps this
check does not describe). For an episode that ends in a
collision it looks, at the step that collides, at the planner's worst-case first-step
check (:meth:`PredictivePlanner.first_step_check`):

- how many of its candidate steps passed the check. None means the robot had walked into
  a pocket a step or more before: no step was safe against the obstacles' worst case;
- for each obstacle, whether its actual move stayed inside the reach disc that the check
  assumed (estimated from the obstacle's recent moves). A collision after a step that
  passed the check is an obstacle that moved farther than its disc allowed.

For an episode that ends ``stuck`` (no progress within the suite's limit) it reports what
the robot did in that time: how far it drove, how far it got from where it started that
time, how much farther from the goal it ended than its best, and how near the nearest
obstacle came. A robot that waits drives little; one that is chased drives at full speed.

It is a diagnostic; it changes nothing in the planner or the benchmark::

    python tools/failures.py --pattern multi --seeds 552,710,949,189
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
class Failure:
    """How an episode ended, and why (see the module docstring)."""

    status: str
    step: int
    #: Collisions: the first-step check made before the last step.
    candidates: int = 0
    safe: int = 0
    #: (obstacle, metres its move ended outside its reach disc, disc radius) for each
    #: obstacle whose last move left its disc.
    outside: tuple[tuple[int, float, float], ...] = ()
    #: Stuck: over the suite's no-progress limit, metres driven, net displacement, how
    #: much farther from the goal than the best it ended, and the nearest obstacle
    #: (centre distance).
    driven: float = 0.0
    net: float = 0.0
    lost: float = 0.0
    nearest: float = 0.0


def diagnose(pattern: str, seed: int) -> Failure:
    """Replay ``seed`` with ``predictive`` and describe how it ended."""
    scenario = paper_scenario(pattern)
    tracks = scenario.obstacles(seed)
    stepper = EpisodeStepper(scenario, tracks, seed, "predictive")
    planner = make_planner("predictive", handoff=False)
    assert isinstance(planner, PredictivePlanner)
    planner.reset(episode_info(scenario, tracks))
    path, nearest = [stepper.x.copy()], []
    while True:
        histories, _ = stepper.observe()
        x, k = stepper.x.copy(), stepper.steps
        cand, shortfall, disc_c, disc_r = planner.first_step_check(
            x, scenario.goal, histories, scenario.dt
        )
        nearest.append(min((float(np.hypot(*(h[-1] - x))) for h in histories), default=np.inf))
        stepper.advance(planner.plan(x, scenario.goal, histories, scenario.dt))
        path.append(stepper.x.copy())
        if stepper.done:
            break
    status = str(stepper.status)
    if status == "collision":
        moves = tracks.positions[k + 1] - tracks.positions[k]
        excess = np.hypot(*(moves - disc_c).T) - disc_r
        outside = tuple(
            (int(i), float(excess[i]), float(disc_r[i])) for i in np.flatnonzero(excess > 0)
        )
        return Failure(status, k, int(cand.shape[0]), int((shortfall == 0).sum()), outside)
    if status == "stuck":
        n = scenario.stuck_steps
        xs = np.array(path)
        last = xs[-(n + 1) :]
        to_goal = np.hypot(*(xs - scenario.goal).T)
        return Failure(
            status,
            k,
            driven=float(np.hypot(*np.diff(last, axis=0).T).sum()),
            net=float(np.hypot(*(last[-1] - last[0]))),
            lost=float(to_goal[-1] - to_goal.min()),
            nearest=float(min(nearest[-n:])),
        )
    return Failure(status, k)


def describe(pattern: str, seed: int, f: Failure) -> str:
    head = f"{pattern} seed {seed}: {f.status} at step {f.step}"
    if f.status == "collision":
        why = "no safe step (a pocket)" if f.safe == 0 else f"{f.safe} of {f.candidates} steps safe"
        outs = "; ".join(
            f"obstacle {i} moved {e:.2f} m outside its reach disc (r {r:.2f} m)"
            for i, e, r in f.outside
        )
        return f"{head}; {why}" + (f"; {outs}" if outs else "")
    if f.status == "stuck":
        return (
            f"{head}; in the last stretch without progress it drove {f.driven:.2f} m "
            f"(net {f.net:.2f} m), ends {f.lost:.2f} m farther from the goal than its "
            f"best; nearest obstacle {f.nearest:.2f} m"
        )
    return head


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pattern", default="multi", choices=PATTERNS)
    ap.add_argument("--seeds", required=True, type=seeds, help="comma-separated seeds")
    args = ap.parse_args()
    for seed in args.seeds:
        print(describe(args.pattern, seed, diagnose(args.pattern, seed)), flush=True)


if __name__ == "__main__":
    main()
