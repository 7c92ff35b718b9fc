"""Would knowing the obstacles' law of motion remove the paper-suite failures?

``predictive``'s worst-case first-step check assumes that each obstacle's next move lands
in a disc estimated from its recent moves (:meth:`PredictivePlanner.obstacle_regions`).
Those discs are sometimes too small: the failures the README lists include moves that
left them. In the paper suite the law is known (:mod:`probavoid.scenarios.paper`): each
step an obstacle draws its speed from U(0, 1) m/s and its heading from the nominal one
± U(0°, 60°), or keeps either fixed, by pattern. The smallest disc that holds every move
that law allows is the sound one-step reach: for ``random`` and ``multi``, 0.866 m around
a point 0.5 m ahead along the nominal heading.

This reruns the seeds twice, with the planner's own discs and with the law's disc for
every obstacle from its first sighting, and nothing else changed. It prints the
collisions and stuck episodes of both. No real planner knows the law; this is the upper
bound of what a better reach estimate can give. ``predictive`` runs as its field alone
(``handoff=False`` unless ``--param handoff=true``), whose discs these are. It changes
nothing in the planner or the benchmark::

    python tools/known_reach.py --pattern random --first-seed 1000 --episodes 2000
    python tools/known_reach.py --pattern multi --episodes 1000 --param recovery_weight=3
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np
from _args import add_seed_range, seed_range

from probavoid.planners.predictive import PredictivePlanner
from probavoid.scenarios.paper import (
    _MULTI,
    _RANDOM,
    _SINGLE,
    DT,
    HEADING_SPREAD_DEG,
    MAX_SPEED,
    PATTERNS,
    SPEED,
    paper_scenario,
)
from probavoid.sim.batch import simulate_batch


def law_disc(pattern: str) -> tuple[float, float]:
    """``(ahead, radius)``, metres: the smallest disc holding every one-step move the
    pattern's law allows, its centre ``ahead`` along the nominal heading.

    The moves are ``s (cos a, sin a)``, ``s`` in ``[0, MAX_SPEED dt]`` (or ``SPEED dt``),
    ``a`` in ``[-60°, 60°]`` (or 0). The set is symmetric about the heading, so the centre
    is on it; the radius, the farthest boundary point from a centre ``c``, is convex in
    ``c`` and is minimised by ternary search over a dense sample of the boundary."""
    rand_speed, rand_heading = _RANDOM[pattern]
    s_lo, s_hi = (0.0, MAX_SPEED * DT) if rand_speed else (SPEED * DT, SPEED * DT)
    spread = math.radians(HEADING_SPREAD_DEG) if rand_heading else 0.0
    ang = np.linspace(-spread, spread, 721)
    rad = np.linspace(s_lo, s_hi, 201)
    pts = np.concatenate(
        [np.stack([s * np.cos(ang), s * np.sin(ang)], -1) for s in (s_lo, s_hi)]
        + [np.stack([rad * math.cos(a), rad * math.sin(a)], -1) for a in (-spread, spread)]
    )

    def radius(c: float) -> float:
        return float(np.hypot(pts[:, 0] - c, pts[:, 1]).max())

    lo, hi = 0.0, s_hi
    for _ in range(100):
        m1, m2 = lo + (hi - lo) / 3, hi - (hi - lo) / 3
        lo, hi = (lo, m2) if radius(m1) <= radius(m2) else (m1, hi)
    c = 0.5 * (lo + hi)
    return c, radius(c)


class KnownReachPlanner(PredictivePlanner):
    """``predictive``'s field (``handoff`` off unless given) whose first-step reach discs
    are the law's (:func:`law_disc`)."""

    def __init__(self, pattern: str, **params: Any) -> None:
        super().__init__(**{"handoff": False, **params})
        obstacles = _MULTI if pattern == "multi" else _SINGLE
        head = np.radians([o.heading_deg for o in obstacles])
        ahead, self.law_radius = law_disc(pattern)
        self.law_offset = ahead * np.stack([np.cos(head), np.sin(head)], -1)

    def obstacle_regions(self, histories, horizons, dt):  # type: ignore[no-untyped-def]
        pos, vel, cov, top, _, _ = super().obstacle_regions(histories, horizons, dt)
        if len(histories) != self.law_offset.shape[0]:
            raise ValueError("every obstacle of the pattern must be observed, in order")
        disc_r = np.full(len(histories), self.law_radius + 1e-6)
        return pos, vel, cov, top, self.law_offset.copy(), disc_r


def _param(text: str) -> tuple[str, Any]:
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expected key=value, got {text!r}")
    try:
        return key, float(value)
    except ValueError:
        return key, value


def failures(pattern: str, seed_list: list[int], planner: Any) -> tuple[list[int], list[int]]:
    """The seeds that end in a collision and those that end stuck."""
    results = simulate_batch(paper_scenario(pattern), planner, seed_list)
    collided = [s for s, r in zip(seed_list, results, strict=True) if r.status == "collision"]
    stuck = [s for s, r in zip(seed_list, results, strict=True) if r.status == "stuck"]
    return collided, stuck


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pattern", default="multi", choices=PATTERNS)
    add_seed_range(ap)
    ap.add_argument("--param", type=_param, action="append", default=[], help="planner key=value")
    args = ap.parse_args()
    seed_list = seed_range(ap, args)
    given = dict(args.param)
    params = {"handoff": False, **given}
    ahead, radius = law_disc(args.pattern)
    label = f"{args.pattern}, {len(seed_list)} seeds from {seed_list[0]}" + (
        f", {given}" if given else ""
    )
    try:
        runs = (
            ("estimated discs", PredictivePlanner(**params)),
            (
                f"law's disc (r {radius:.3f} m, {ahead:.3f} m ahead)",
                KnownReachPlanner(args.pattern, **params),
            ),
        )
    except (TypeError, ValueError) as exc:  # an unknown or bad --param
        ap.error(f"--param: {exc}")
    print(label, flush=True)
    for name, planner in runs:
        collided, stuck = failures(args.pattern, seed_list, planner)
        print(
            f"  {name}: {len(collided)} collisions {collided}, {len(stuck)} stuck {stuck}",
            flush=True,
        )


if __name__ == "__main__":
    main()
