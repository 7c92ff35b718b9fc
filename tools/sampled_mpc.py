"""Would a sampled, chance-constrained MPC reach zero / zero on the paper suite?

``predictive`` scores each candidate step by a rollout (hold the step, then head for the
goal) against calibrated regions, with a worst-case check on the first step. This tries a
different planner class on the erratic patterns (``random``, ``multi``), with nothing of
``predictive``'s cost. It is the library's ``sampled`` planner
(:mod:`probavoid.planners.sampled`), given the pattern's law where asked:

- **plans**: a heading (32 of them) at full or half speed held for 1, 2, 3, 5 or 8 steps,
  then straight at the goal; standing still for as long; and straight at the goal.
- **futures**: ``M`` sampled paths of every obstacle over ``H`` steps, from the pattern's
  own law of motion (``--particles law``: speed U(0, 1), heading ± U(0°, 60°), drawn
  afresh each step) or from the obstacle's own last 20 moves, resampled with a smoothing
  jitter (``--particles bootstrap``; a pedestrian seen once moves anywhere within 1.5 m).
- **risk** of a plan: the share of futures it hits (swept, both radii + 5 cm), each hit
  weighted ``gamma ** (t - 1)`` for the step ``t`` of the first one.
- **cost**: the plan's mean distance to the goal over the horizon, in steps, plus
  ``lam`` × risk; the cheapest plan whose first step passes a worst-case check against a
  one-step reach disc is taken: the law's disc (``--disc law``, as in
  ``tools/known_reach.py``) or ``predictive``'s estimate (``--disc estimated``). When no
  first step passes, the one of most clearance against the discs.

Options: ``--futures``, ``--horizon`` and ``--lam`` set the budget and the weight of the
risk (the tool's default ``lam`` is 40, the library planner's 320); ``--window`` and
``--jitter`` the resampling; ``--deadline`` makes the robot prefer any risk to a plan the
suite's 10 s no-progress rule would end as stuck; ``--head-start K`` shows the robot ``K``
earlier moves of each obstacle, drawn from the law, as if it had watched them before the
episode.

It changes nothing in the planner or the benchmark. It prints the collisions and stuck
episodes and the mean path of the successes::

    python tools/sampled_mpc.py --pattern multi --episodes 1000 --lam 320
    python tools/sampled_mpc.py --pattern random --first-seed 1000 --episodes 2000 \\
        --particles bootstrap --disc estimated
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np
from _args import add_seed_range, count, positive, seed_range
from known_reach import law_disc
from numpy.typing import NDArray

from probavoid.planners.base import EpisodeInfo, Planner
from probavoid.planners.sampled import (  # noqa: F401  (the tests import them from here)
    SampledPlanner,
    first_step_clearance,
    plan_risk,
    robot_plans,
)
from probavoid.scenarios.paper import (
    _MULTI,
    _RANDOM,
    _SINGLE,
    HEADING_SPREAD_DEG,
    MAX_SPEED,
    PATTERNS,
    SPEED,
    paper_scenario,
)
from probavoid.sim.batch import simulate_batch

FloatArray = NDArray[np.float64]


class SampledMPC(SampledPlanner):
    """The library's ``sampled`` planner on the paper suite, as described in the module
    docstring: its futures and first-step disc from the pattern's law, or its own."""

    name = "sampled-mpc"

    def __init__(
        self,
        pattern: str,
        particles: str = "law",
        disc: str = "law",
        futures: int = 128,
        horizon: int = 8,
        lam: float = 40.0,
        window: int = 20,
        jitter: float = 1.0,
        deadline: bool = False,
        head_start: int = 0,
        model: str = "resample",
    ) -> None:
        super().__init__(
            futures=futures,
            horizon=horizon,
            horizon_s=0.0,  # exactly `horizon` steps: the law's futures are drawn that long
            lam=lam,
            window=window,
            jitter=jitter,
            model=model,
            deadline_s=10.0 if deadline else 0.0,
        )
        if particles not in ("law", "bootstrap") or disc not in ("law", "estimated"):
            raise ValueError(f"particles law|bootstrap, disc law|estimated: {particles}, {disc}")
        obstacles = _MULTI if pattern == "multi" else _SINGLE
        self.heading = np.radians([o.heading_deg for o in obstacles])
        self.rand_speed, self.rand_heading = _RANDOM[pattern]
        ahead, self.law_radius = law_disc(pattern)
        self.law_offset = ahead * np.stack([np.cos(self.heading), np.sin(self.heading)], -1)
        self.particles, self.disc = particles, disc
        self.head_start = head_start
        self._before = np.zeros((len(obstacles), 0, 2))

    def reset(self, info: EpisodeInfo | None = None) -> None:
        super().reset(info)
        # the moves each obstacle made, by the law, before the episode (--head-start)
        n, k = len(self.heading), self.head_start
        draws = [self.law_moves(n)[0] for _ in range(-(-k // self.horizon))]
        self._before = np.concatenate(draws, 0)[:k].transpose(1, 0, 2) if k else np.zeros((n, 0, 2))

    def _plan(
        self, x: FloatArray, goal: FloatArray, histories: list[FloatArray], dt: float
    ) -> FloatArray:
        if self.head_start:  # as if each obstacle had been seen making its earlier moves
            histories = [
                np.concatenate([h[0] - np.cumsum(self._before[i][::-1], 0)[::-1], h])
                for i, h in enumerate(histories)
            ]
        return super()._plan(x, goal, histories, dt)

    def law_moves(self, n: int) -> FloatArray:
        """``(M, H, n, 2)`` moves drawn from the pattern's law."""
        shape = (self.n_futures, self.horizon, n)
        speed = (
            self.rng.uniform(0.0, MAX_SPEED, shape) if self.rand_speed else np.full(shape, SPEED)
        )
        spread = HEADING_SPREAD_DEG
        off = self.rng.uniform(-spread, spread, shape) if self.rand_heading else np.zeros(shape)
        head = self.heading[None, None, :n] + np.radians(off)
        return speed[..., None] * np.stack([np.cos(head), np.sin(head)], -1)

    def futures(self, histories: list[FloatArray], dt: float) -> FloatArray:
        if self.particles == "bootstrap":
            return super().futures(histories, dt)
        pos = np.array([h[-1] for h in histories])
        moves = self.law_moves(len(histories))
        start = np.broadcast_to(pos, (self.n_futures, 1, len(histories), 2))
        return np.concatenate([start, pos + np.cumsum(moves, axis=1)], axis=1)

    def reach_discs(
        self, histories: list[FloatArray], dt: float
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        if self.disc == "estimated":
            return super().reach_discs(histories, dt)
        n = len(histories)
        pos = np.array([h[-1] for h in histories])
        return pos, self.law_offset[:n], np.full(n, self.law_radius + 1e-6)


def outcomes(pattern: str, seed_list: list[int], planner: Planner) -> dict[str, Any]:
    """Collided and stuck seeds, and the successes' mean path length."""
    results = simulate_batch(paper_scenario(pattern), planner, seed_list)
    by = {
        st: [s for s, r in zip(seed_list, results, strict=True) if r.status == st]
        for st in ("collision", "stuck", "timeout")
    }
    paths = [r.path_length for r in results if r.status == "success"]
    by["path"] = float(np.mean(paths)) if paths else math.nan
    return by


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pattern", default="multi", choices=PATTERNS)
    add_seed_range(ap)
    ap.add_argument("--particles", default="law", choices=("law", "bootstrap"))
    ap.add_argument("--disc", default="law", choices=("law", "estimated"))
    ap.add_argument("--futures", type=count, default=128, help="sampled futures (128)")
    ap.add_argument("--horizon", type=count, default=8, help="plan steps (8)")
    ap.add_argument("--lam", type=positive, default=40.0, help="weight of the risk (40)")
    ap.add_argument("--window", type=count, default=20, help="moves resampled (20)")
    ap.add_argument(
        "--jitter", type=float, default=1.0, help="scale of the resampling jitter (1)"
    )
    ap.add_argument(
        "--model",
        default="resample",
        choices=("resample", "polar"),
        help="how --particles bootstrap draws a move (resample)",
    )
    ap.add_argument(
        "--head-start",
        type=int,
        default=0,
        help="law moves each obstacle is seen making before the episode (0)",
    )
    ap.add_argument(
        "--deadline",
        action="store_true",
        help="prefer any risk to a plan the 10 s no-progress rule would end as stuck",
    )
    args = ap.parse_args()
    seed_list = seed_range(ap, args)
    planner = SampledMPC(
        args.pattern,
        particles=args.particles,
        disc=args.disc,
        futures=args.futures,
        horizon=args.horizon,
        lam=args.lam,
        window=args.window,
        jitter=args.jitter,
        deadline=args.deadline,
        head_start=args.head_start,
        model=args.model,
    )
    print(
        f"{args.pattern}, {len(seed_list)} seeds from {seed_list[0]}, futures "
        f"{args.particles} x {args.futures} (window {args.window}, jitter {args.jitter:g}), "
        f"horizon {args.horizon}, lam {args.lam:g}, "
        f"first-step disc {args.disc}{', deadline' if args.deadline else ''}"
        f"{f', head start {args.head_start}' if args.head_start else ''}"
        f"{', polar moves' if args.model == 'polar' else ''}",
        flush=True,
    )
    by = outcomes(args.pattern, seed_list, planner)
    print(
        f"  {len(by['collision'])} collisions {by['collision']}, {len(by['stuck'])} stuck "
        f"{by['stuck']}, {len(by['timeout'])} timeouts; mean path {by['path']:.2f} m",
        flush=True,
    )


if __name__ == "__main__":
    main()
