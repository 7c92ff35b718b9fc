"""Many obstacles crossing the robot's path: the paper suite's ``random`` pattern with ``N``
obstacles (the scaling and study scenario of the benchmarks).

The paper's geometry: the robot from ``(0, 0)`` to ``(10, 10)`` at 0.5 m per step,
``dt = 1 s``, 100 steps. The obstacles start on the circle of radius ``5 sqrt(2)`` around
the crossing ``(5, 5)`` — the circle through the robot's start and goal — half of them
spread over the arc of ±70° around the paper's start ``(10, 0)`` (bearing -45°), the other
half around its mirror ``(0, 10)`` (bearing 135°), so none starts on the robot's path.
Each heads for the crossing and, per step, draws its speed ``U(0, 1)`` m/s and its heading
``nominal + U(-60°, 60°)``, as the paper's ``random`` pattern. ``N = 2`` is the paper's
obstacle and its mirror. Radii 0.3 m.

Random draws: ``numpy.random.default_rng(seed)``: speeds ``(steps, N)`` first, then the
heading offsets ``(steps, N)``. :meth:`CrossingObstacles.batch` draws the same numbers for
many seeds and does the rest vectorised.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from probavoid._checks import positive_int
from probavoid.scenarios.paper import (
    DT,
    GOAL,
    HEADING_SPREAD_DEG,
    MAX_SPEED,
    MAX_STEPS,
    RADIUS,
    SPEED,
    START,
)
from probavoid.sim.scenario import BatchTracks, ObstacleTracks, Scenario

__all__ = ["CrossingObstacles", "crossing_scenario", "crossing_starts"]

FloatArray = NDArray[np.float64]

CENTRE = (5.0, 5.0)
CIRCLE = 5.0 * np.sqrt(2.0)
#: Half-width of each arc of starts, degrees.
ARC_DEG = 70.0


def crossing_starts(n_obstacles: int) -> tuple[FloatArray, FloatArray]:
    """Start positions ``(N, 2)`` and nominal headings ``(N,)`` (degrees) of ``N`` obstacles."""
    n = positive_int(n_obstacles, "n_obstacles", allow_zero=True)
    right, left = (n + 1) // 2, n // 2
    bearings = []
    for m, centre in ((right, -45.0), (left, 135.0)):
        bearings.append(centre + 2 * ARC_DEG * ((np.arange(m) + 0.5) / max(m, 1) - 0.5))
    # Alternate sides so that the first obstacles are the paper's and its mirror.
    order = np.empty(n)
    order[0::2], order[1::2] = bearings[0], bearings[1]
    rad = np.deg2rad(order)
    start = np.array(CENTRE) + CIRCLE * np.stack([np.cos(rad), np.sin(rad)], axis=-1)
    return start.reshape(n, 2), (order + 180.0) % 360.0


@dataclass(frozen=True)
class CrossingObstacles:
    """``seed -> ObstacleTracks`` of the crossing scenario, and ``batch(seeds)``."""

    n_obstacles: int
    steps: int = MAX_STEPS

    def _moves(self, speed: FloatArray, offset: FloatArray) -> FloatArray:
        _, nominal = crossing_starts(self.n_obstacles)
        heading = np.deg2rad(nominal + offset)
        return (speed * DT)[..., None] * np.stack([np.cos(heading), np.sin(heading)], axis=-1)

    def _draws(self, seed: int) -> tuple[FloatArray, FloatArray]:
        shape = (self.steps, self.n_obstacles)
        rng = np.random.default_rng(seed)
        speed = rng.uniform(0.0, MAX_SPEED, shape)
        offset = rng.uniform(-HEADING_SPREAD_DEG, HEADING_SPREAD_DEG, shape)
        return speed, offset

    def __call__(self, seed: int) -> ObstacleTracks:
        start, _ = crossing_starts(self.n_obstacles)
        moves = self._moves(*self._draws(seed))
        positions = np.concatenate([start[None], start[None] + np.cumsum(moves, axis=0)])
        n = self.n_obstacles
        return ObstacleTracks(positions, np.ones(positions.shape[:2], bool), np.full(n, RADIUS))

    def batch(self, seeds: Sequence[int]) -> BatchTracks:
        """The tracks of many seeds, ``(E, steps + 1, N)``, equal to one seed at a time."""
        E, n = len(seeds), self.n_obstacles
        speed = np.empty((E, self.steps, n))
        offset = np.empty((E, self.steps, n))
        for e, seed in enumerate(seeds):
            speed[e], offset[e] = self._draws(int(seed))
        start, _ = crossing_starts(n)
        positions = np.empty((E, self.steps + 1, n, 2))
        positions[:, 0] = start
        np.cumsum(self._moves(speed, offset), axis=1, out=positions[:, 1:])
        positions[:, 1:] += start
        return BatchTracks(
            positions, np.ones(positions.shape[:3], bool), np.full((E, n), RADIUS)
        )


def crossing_scenario(n_obstacles: int = 10, max_steps: int = MAX_STEPS) -> Scenario:
    """The paper's task among ``n_obstacles`` crossing obstacles (module docstring)."""
    n = positive_int(n_obstacles, "n_obstacles", allow_zero=True)
    steps = positive_int(max_steps, "max_steps")
    return Scenario(
        name=f"crossing-{n}",
        start=np.array(START),
        goal=np.array(GOAL),
        obstacles=CrossingObstacles(n, steps),
        robot_radius=RADIUS,
        robot_speed=SPEED,
        dt=DT,
        max_steps=steps,
    )
