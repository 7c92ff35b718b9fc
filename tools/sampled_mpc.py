"""Would a sampled, chance-constrained MPC reach zero / zero on the paper suite?

``predictive`` scores each candidate step by a rollout (hold the step, then head for the
goal) against calibrated regions, with a worst-case check on the first step. This tries a
different planner class on the erratic patterns (``random``, ``multi``), with nothing of
``predictive``'s cost:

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

It changes nothing in the planner or the benchmark. It prints the collisions and stuck
episodes and the mean path of the successes::

    python tools/sampled_mpc.py --pattern multi --episodes 1000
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
from numba import njit
from numpy.typing import NDArray

from probavoid.planners.base import EpisodeInfo, Planner
from probavoid.planners.predictive import PredictivePlanner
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


@njit(cache=True)
def plan_risk(plans: FloatArray, futures: FloatArray, reach: float, gamma: float) -> FloatArray:
    """``(P,)``: for each robot plan ``(P, H+1, 2)``, the mean over the obstacle futures
    ``(M, H+1, N, 2)`` of ``gamma ** (t - 1)`` for the first step ``t`` at which the plan
    comes within ``reach`` of any obstacle (robot and obstacle moving straight over the
    step), 0 for a future it never comes that close to."""
    n_plans, h1, _ = plans.shape
    n_fut, _, n_obs, _ = futures.shape
    r2 = reach * reach
    out = np.zeros(n_plans)
    for p in range(n_plans):
        acc = 0.0
        for m in range(n_fut):
            w = 1.0
            for t in range(h1 - 1):
                hit = False
                for n in range(n_obs):
                    r0x = futures[m, t, n, 0] - plans[p, t, 0]
                    r0y = futures[m, t, n, 1] - plans[p, t, 1]
                    dx = futures[m, t + 1, n, 0] - plans[p, t + 1, 0] - r0x
                    dy = futures[m, t + 1, n, 1] - plans[p, t + 1, 1] - r0y
                    dd = dx * dx + dy * dy
                    s = 0.0
                    if dd > 1e-12:
                        s = min(1.0, max(0.0, -(r0x * dx + r0y * dy) / dd))
                    qx = r0x + s * dx
                    qy = r0y + s * dy
                    if qx * qx + qy * qy < r2:
                        hit = True
                        break
                if hit:
                    acc += w
                    break
                w *= gamma
        out[p] = acc / n_fut
    return out


def robot_plans(
    x: FloatArray,
    goal: FloatArray,
    step: float,
    horizon: int,
    headings: int,
    holds: tuple[int, ...],
) -> FloatArray:
    """``(P, horizon + 1, 2)`` robot positions: each heading at ``step`` and ``step / 2``
    held for each of ``holds`` steps, standing still as long, then at ``step`` straight for
    the goal (stopping on it); last, straight for the goal from the start."""
    ang = np.linspace(0.0, 2 * np.pi, headings, endpoint=False)
    a = np.concatenate([np.repeat(np.tile(ang, 2), len(holds)), np.zeros(len(holds) + 1)])
    s = np.concatenate(
        [np.repeat([step, step / 2], headings * len(holds)), np.zeros(len(holds) + 1)]
    )
    k = np.concatenate([np.tile(holds, 2 * headings), holds, [0]]).astype(np.float64)
    t = np.arange(1, horizon + 1, dtype=np.float64)[None, :]
    move = s[:, None] * np.stack([np.cos(a), np.sin(a)], -1)
    held = x + np.minimum(t, k[:, None])[..., None] * move[:, None, :]
    turn = x + k[:, None] * move
    g = goal - turn
    dist = np.hypot(g[:, 0], g[:, 1])
    unit = g / np.maximum(dist, 1e-12)[:, None]
    go = np.minimum(np.maximum(t - k[:, None], 0.0) * step, dist[:, None])
    pos = held + go[..., None] * unit[:, None, :]
    return np.concatenate([np.broadcast_to(x, (a.size, 1, 2)), pos], axis=1)


def first_step_clearance(
    x: FloatArray, first: FloatArray, pos: FloatArray, disc_c: FloatArray, disc_r: FloatArray
) -> FloatArray:
    """``(P,)`` the least centre distance, over the step and over every obstacle move into
    its disc (offset ``disc_c (N, 2)``, radius ``disc_r (N,)``), between the robot going
    ``x -> first (P, 2)`` and the obstacles going from ``pos (N, 2)``: at the fraction
    ``tau`` of the step the obstacle is within ``tau * disc_r`` of ``pos + tau * disc_c``."""
    tau = np.linspace(0.0, 1.0, 21)
    move = first - x
    q = (pos - x)[None, None] + tau[None, :, None, None] * (
        disc_c[None, None] - move[:, None, None]
    )
    return (np.hypot(q[..., 0], q[..., 1]) - tau[None, :, None] * disc_r[None, None]).min(
        axis=(1, 2)
    )


class SampledMPC(Planner):
    """The paper suite's robot, planned as described in the module docstring."""

    name = "sampled-mpc"

    def __init__(
        self,
        pattern: str,
        particles: str = "law",
        disc: str = "law",
        futures: int = 128,
        horizon: int = 8,
        lam: float = 40.0,
        gamma: float = 0.85,
        margin: float = 0.05,
        headings: int = 32,
        holds: tuple[int, ...] = (1, 2, 3, 5, 8),
        window: int = 20,
        unknown: float = 1.5,
    ) -> None:
        super().__init__()
        if particles not in ("law", "bootstrap") or disc not in ("law", "estimated"):
            raise ValueError(f"particles law|bootstrap, disc law|estimated: {particles}, {disc}")
        obstacles = _MULTI if pattern == "multi" else _SINGLE
        self.heading = np.radians([o.heading_deg for o in obstacles])
        self.rand_speed, self.rand_heading = _RANDOM[pattern]
        ahead, self.law_radius = law_disc(pattern)
        self.law_offset = ahead * np.stack([np.cos(self.heading), np.sin(self.heading)], -1)
        self.particles, self.disc = particles, disc
        self.futures, self.horizon, self.lam, self.gamma = futures, horizon, lam, gamma
        self.margin, self.headings, self.holds = margin, headings, holds
        self.window, self.unknown = window, unknown
        self.estimator = PredictivePlanner()
        self.rng = np.random.default_rng(0)

    def reset(self, info: EpisodeInfo | None = None) -> None:
        super().reset(info)
        self.estimator.reset(info)
        self.rng = np.random.default_rng(12345)

    def law_moves(self, n: int) -> FloatArray:
        """``(M, H, n, 2)`` moves drawn from the pattern's law."""
        shape = (self.futures, self.horizon, n)
        speed = (
            self.rng.uniform(0.0, MAX_SPEED, shape) if self.rand_speed else np.full(shape, SPEED)
        )
        spread = HEADING_SPREAD_DEG
        off = self.rng.uniform(-spread, spread, shape) if self.rand_heading else np.zeros(shape)
        head = self.heading[None, None, :n] + np.radians(off)
        return speed[..., None] * np.stack([np.cos(head), np.sin(head)], -1)

    def bootstrap_moves(self, histories: list[FloatArray]) -> FloatArray:
        """``(M, H, N, 2)`` moves resampled from each obstacle's last ``window`` moves, with
        a Gaussian jitter of ``max(sd n^-1/5, mean speed / (n + 1))``."""
        m, h = self.futures, self.horizon
        out = np.empty((m, h, len(histories), 2))
        for i, hist in enumerate(histories):
            moves = np.diff(hist, axis=0)[-self.window :]
            n = len(moves)
            if n == 0:  # seen once: anywhere within `unknown` of where it is
                r = self.unknown * np.sqrt(self.rng.uniform(0.0, 1.0, (m, h)))
                a = self.rng.uniform(0.0, 2 * np.pi, (m, h))
                out[:, :, i] = np.stack([r * np.cos(a), r * np.sin(a)], -1)
                continue
            pick = moves[self.rng.integers(0, n, (m, h))]
            sd = float(moves.std(axis=0).mean()) if n > 1 else 0.0
            jitter = max(sd * n**-0.2, float(np.hypot(*moves.T).mean()) / (n + 1))
            out[:, :, i] = pick + jitter * self.rng.standard_normal((m, h, 2))
        return out

    def plan(self, x: Any, goal: Any, histories: Any, dt: float | None = None) -> FloatArray:
        x = np.asarray(x, dtype=np.float64)
        goal = np.asarray(goal, dtype=np.float64)
        hist = [np.asarray(h, dtype=np.float64) for h in histories]
        step = self.info.speed * self.info.dt
        pos = np.array([h[-1] for h in hist])
        n = len(hist)
        moves = self.law_moves(n) if self.particles == "law" else self.bootstrap_moves(hist)
        fut = np.concatenate(
            [np.broadcast_to(pos, (self.futures, 1, n, 2)), pos + np.cumsum(moves, axis=1)], 1
        )
        plans = robot_plans(x, goal, step, self.horizon, self.headings, self.holds)
        reach = self.info.robot_radius + self.info.obstacle_radius
        risk = plan_risk(
            np.ascontiguousarray(plans), np.ascontiguousarray(fut), reach + self.margin, self.gamma
        )
        to_goal = np.hypot(*(goal - plans[:, 1:]).transpose(2, 0, 1)).mean(axis=1) / step
        cost = to_goal + self.lam * risk
        if self.disc == "law":
            disc_c, disc_r = self.law_offset[:n], np.full(n, self.law_radius + 1e-6)
        else:
            *_, disc_c, disc_r = self.estimator.obstacle_regions(hist, [1.0], self.info.dt)
        clear = first_step_clearance(x, plans[:, 1], pos, disc_c, disc_r)
        ok = clear >= reach + 1e-3
        cost = np.where(ok, cost, np.inf) if ok.any() else -clear
        return np.array(plans[int(np.argmin(cost)), 1])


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
    args = ap.parse_args()
    seed_list = seed_range(ap, args)
    planner = SampledMPC(
        args.pattern,
        particles=args.particles,
        disc=args.disc,
        futures=args.futures,
        horizon=args.horizon,
        lam=args.lam,
    )
    print(
        f"{args.pattern}, {len(seed_list)} seeds from {seed_list[0]}, futures "
        f"{args.particles} x {args.futures}, horizon {args.horizon}, lam {args.lam:g}, "
        f"first-step disc {args.disc}",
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
