"""Would a tree of plans help the hand-off MPC?

The tree: a first step, then any of many continuations.

``predictive`` hands the step to the sampled MPC (:mod:`probavoid.planners.sampled`) near
erratic movers. That MPC scores open-loop plans: a heading held for 1–8 steps, then
straight at the goal. Here ``predictive`` runs with a different MPC in its place, whose
plans branch after the first step:

- **first steps**: each of the MPC's 32 headings at full or half speed, standing still and
  the step straight at the goal;
- **continuations** from each first step's end: ``--headings`` directions at full or half
  speed, held for each of ``--holds`` steps, then straight at the goal, standing still,
  and straight at the goal; ``H - 1`` steps, so every plan is as long as the MPC's;
- **value** of a first step, with ``c(f, g, m)`` the MPC's cost of the plan "first step
  ``f``, then continuation ``g``" against the sampled future ``m`` (its mean distance to
  the goal per step, plus ``lam`` times the discounted hit, plus the deadline cost):
  ``(1 - w) min_g mean_m c + w mean_m min_g c``. With ``--recourse w = 0`` it is the best
  open-loop plan of the tree; with ``w = 1`` the robot is credited with picking, after the
  first step, the continuation that suits each future, as if it then knew the future.
- **first-step check**: as the MPC's, against ``predictive``'s one-step reach discs.

The futures (``--futures``, 64 by default: the tree has some 4,400 plans) are drawn as the
MPC draws them. It changes nothing in the planner or the benchmark and prints the
collisions and stuck episodes and the mean path of the successes::

    python tools/mpc_tree.py --pattern multi --episodes 500
    python tools/mpc_tree.py --pattern random --first-seed 3000 --episodes 1000
    python tools/mpc_tree.py --pattern multi --episodes 100 --recourse 1
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from _args import add_seed_range, count, seed_range
from numpy.typing import NDArray

from probavoid.planners.predictive import PredictivePlanner
from probavoid.planners.sampled import (
    DEADLINE_COST,
    SampledPlanner,
    first_step_clearance,
    plan_hits,
    robot_plans,
)
from probavoid.scenarios.paper import PATTERNS, paper_scenario
from probavoid.sim.batch import simulate_batch

FloatArray = NDArray[np.float64]


def tree_value(cost: FloatArray, recourse: float) -> FloatArray:
    """``(F,)`` from the costs ``(F, G, M)`` of first step × continuation × future:
    ``(1 - recourse) min_g mean_m + recourse mean_m min_g``."""
    open_loop = cost.mean(axis=2).min(axis=1)
    clairvoyant = cost.min(axis=1).mean(axis=1)
    return np.asarray((1.0 - recourse) * open_loop + recourse * clairvoyant)


class TreeMPC(SampledPlanner):
    """The hand-off MPC with the plan tree of the module docstring."""

    def __init__(
        self,
        futures: int = 64,
        headings: int = 16,
        holds: tuple[int, ...] = (2, 7),
        recourse: float = 0.0,
    ) -> None:
        super().__init__(futures=futures)
        self.cont_headings = headings
        self.cont_holds = holds
        self.recourse = recourse

    def _plan(
        self, x: FloatArray, goal: FloatArray, histories: list[FloatArray], dt: float
    ) -> FloatArray:
        if not histories:
            return super()._plan(x, goal, histories, dt)
        step = self.info.speed * dt
        h = self.steps(dt)
        first = robot_plans(x, goal, step, h, self.headings, (h,))[:, 1]  # (F, 2)
        cont = np.stack(
            [robot_plans(y, goal, step, h - 1, self.cont_headings, self.cont_holds) for y in first]
        )  # (F, G, h, 2), each from its first step's end
        n_f, n_g = cont.shape[:2]
        plans = np.concatenate([np.broadcast_to(x, (n_f, n_g, 1, 2)), cont], axis=2)
        plans = np.ascontiguousarray(plans.reshape(n_f * n_g, h + 1, 2))
        to_goal = np.hypot(*(goal - plans[:, 1:]).transpose(2, 0, 1)).mean(axis=1) / step
        reach = self.info.robot_radius + self.info.obstacle_radius + self.margin
        fut = np.ascontiguousarray(self.futures(histories, dt))
        cost = to_goal[:, None] + self.lam * plan_hits(plans, fut, reach, self.gamma)
        if self.deadline_s > 0:
            late = self.misses_deadline(x, goal, plans, dt)
            cost = cost + DEADLINE_COST * late[:, None]
        value = tree_value(cost.reshape(n_f, n_g, -1), self.recourse)
        pos, disc_c, disc_r = self.reach_discs(histories, dt)
        clear = first_step_clearance(x, first, pos, disc_c, disc_r)
        ok = clear >= self.info.robot_radius + self.info.obstacle_radius + 1e-3
        value = np.where(ok, value, np.inf) if ok.any() else -clear
        return np.array(first[int(np.argmin(value))])


def tree_predictive(**tree: object) -> PredictivePlanner:
    """``predictive`` at its defaults with a :class:`TreeMPC` as its hand-off MPC."""
    planner = PredictivePlanner()
    planner._mpc = TreeMPC(**tree)  # type: ignore[arg-type]
    return planner


def unit_interval(text: str) -> float:
    """``"0.5"`` -> ``0.5``: a number in [0, 1]; anything else is a one-line usage error."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1], got {text!r}")
    return value


def hold_list(text: str) -> tuple[int, ...]:
    """``"2,7"`` -> ``(2, 7)``: whole numbers >= 1."""
    return tuple(count(part) for part in text.split(","))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pattern", default="multi", choices=PATTERNS)
    add_seed_range(ap)
    ap.add_argument("--futures", type=count, default=64, help="sampled futures (64)")
    ap.add_argument("--headings", type=count, default=16, help="continuation headings (16)")
    ap.add_argument("--holds", type=hold_list, default=(2, 7), help="continuation holds (2,7)")
    ap.add_argument(
        "--recourse", type=unit_interval, default=0.0, help="weight of the recourse (0)"
    )
    args = ap.parse_args()
    seed_list = seed_range(ap, args)
    planner = tree_predictive(
        futures=args.futures, headings=args.headings, holds=args.holds, recourse=args.recourse
    )
    print(
        f"{args.pattern}, {len(seed_list)} seeds from {seed_list[0]}, tree MPC: futures "
        f"{args.futures}, continuations {args.headings} headings x holds {args.holds}, "
        f"recourse {args.recourse:g}",
        flush=True,
    )
    results = simulate_batch(paper_scenario(args.pattern), planner, seed_list)
    by = {
        st: [s for s, r in zip(seed_list, results, strict=True) if r.status == st]
        for st in ("collision", "stuck", "timeout")
    }
    paths = [r.path_length for r in results if r.status == "success"]
    print(
        f"  {len(by['collision'])} collisions {by['collision']}, {len(by['stuck'])} stuck "
        f"{by['stuck']}, {len(by['timeout'])} timeouts; "
        f"mean path {np.mean(paths) if paths else math.nan:.2f} m",
        flush=True,
    )


if __name__ == "__main__":
    main()
