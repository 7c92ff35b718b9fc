"""``risk``: the sampled MPC's plans and checks, with each person's risk in closed form.

A development planner for issue 22 (dense crowds at control rate). It is
:class:`probavoid.planners.sampled.SampledPlanner` with one thing changed: where ``sampled``
draws ``futures`` random walks of every obstacle and counts the share a plan hits, ``risk``
takes the first two moments of the same random walk and scores each plan in closed form,
with no random numbers.

- **motion of a person**: ``sampled``'s law of one move (speed and heading uniform between
  the least and greatest seen, widened; one move seen: that move with a Gaussian jitter;
  seen once: uniform in the disc of ``unknown_speed * dt``), reduced to its mean ``mu`` and
  covariance ``C`` (:meth:`RiskPlanner.move_moments`). Moves are independent, so after
  ``t`` steps the person is at mean ``p + t mu`` with covariance ``t C``.
- **hit probability at a step**: the person's centre within ``R`` (both radii plus
  ``margin``) of the robot's, at distance ``d`` from the mean: 1 if ``d <= R``, else the
  smaller of the half-plane bound ``Phi((R - d) / s_r)`` (``s_r`` the spread towards the
  robot; exact as the spread shrinks) and the small-disc value
  ``pi R^2 N(robot; mean, t C)`` (exact as it grows).
- **a plan's risk**: each person's worst discounted step ``r_i = max_t gamma^(t-1) p_t``
  (risk bounded per step, not summed along the plan), people independent:
  ``risk = 1 - prod_i (1 - r_i)`` in ``[0, 1]``; with walls, a wall hit (``sampled``'s
  first-contact discount) joins as one more independent risk.

Everything else — the plans, the cost (mean distance to the goal per step plus ``lam`` ×
risk), the deadline, the worst-case first-step check, the robot models — is ``sampled``'s.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from probavoid.planners.base import register_planner
from probavoid.planners.sampled import DEADLINE_COST, SampledPlanner, wall_hits

__all__ = ["RiskPlanner", "moment_risk"]

FloatArray = NDArray[np.float64]

#: Quadrature points per axis (speed, heading) for the moments of the uniform polar law.
_QUAD = 12


def moment_risk(
    plans: FloatArray,
    pos: FloatArray,
    mean_move: FloatArray,
    cov_move: FloatArray,
    reach: float,
    gamma: float,
) -> FloatArray:
    """``(P,)``: each plan's risk (module docstring) against people at ``pos (N, 2)``
    whose moves have mean ``mean_move (N, 2)`` and covariance ``cov_move (N, 2, 2)``;
    ``plans (P, H + 1, 2)``, their present first."""
    from probavoid.planners import _hits

    if pos.shape[0] == 0:
        return np.zeros(plans.shape[0])
    return np.asarray(
        _hits.moment_risk(
            np.ascontiguousarray(plans, dtype=np.float64),
            np.ascontiguousarray(pos, dtype=np.float64),
            np.ascontiguousarray(mean_move, dtype=np.float64),
            np.ascontiguousarray(cov_move, dtype=np.float64),
            float(reach),
            float(gamma),
        ),
        dtype=np.float64,
    )


@register_planner("risk")
class RiskPlanner(SampledPlanner):
    """``sampled`` with each person's risk in closed form (module docstring); the same
    parameters (``futures`` and ``seed`` are unused)."""

    parameters: ClassVar[tuple[str, ...]] = SampledPlanner.parameters

    def move_moments(
        self, histories: list[FloatArray], dt: float
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Positions ``(N, 2)``, mean moves ``(N, 2)`` and their covariances ``(N, 2, 2)``
        of the law ``sampled`` draws each obstacle's future moves from."""
        n = len(histories)
        pos, mean, cov = np.empty((n, 2)), np.zeros((n, 2)), np.zeros((n, 2, 2))
        u = (np.arange(_QUAD) + 0.5) / _QUAD
        for i, hist in enumerate(histories):
            pos[i] = hist[-1]
            seen = np.diff(hist, axis=0)[-self.window :]
            k = len(seen)
            if k == 0:  # uniform in the disc of radius unknown_speed * dt
                cov[i] = np.eye(2) * (self.unknown_speed * dt) ** 2 / 4.0
                continue
            if k == 1:
                scale = float(np.hypot(*seen.T).mean()) / 2.0
                mean[i] = seen[0]
                cov[i] = np.eye(2) * scale**2
                continue
            speed = np.hypot(seen[:, 0], seen[:, 1])
            total = seen.sum(axis=0)
            ref = math.atan2(total[1], total[0]) if np.hypot(*total) > 1e-12 else 0.0
            rel = (np.arctan2(seen[:, 1], seen[:, 0]) - ref + np.pi) % (2 * np.pi) - np.pi
            lo_s, hi_s = float(speed.min()), float(speed.max())
            lo_h, hi_h = float(rel.min()), float(rel.max())
            ws, wh = (hi_s - lo_s) / (k - 1), (hi_h - lo_h) / (k - 1)
            s_lo, s_hi = max(lo_s - ws, 0.0), hi_s + ws
            a_lo, a_hi = max(lo_h - wh, -np.pi), min(hi_h + wh, np.pi)
            s = s_lo + (s_hi - s_lo) * u[:, None]
            a = ref + a_lo + (a_hi - a_lo) * u[None, :]
            moves = np.stack([s * np.cos(a), s * np.sin(a)], -1).reshape(-1, 2)
            mean[i] = moves.mean(axis=0)
            dev = moves - mean[i]
            cov[i] = dev.T @ dev / len(moves)
        return pos, mean, cov

    def plan_cost(
        self,
        x: FloatArray,
        goal: FloatArray,
        plans: FloatArray,
        histories: list[FloatArray],
        dt: float,
    ) -> FloatArray:
        """``(P,)`` each plan's mean distance to the goal per ``v dt`` plus ``lam`` × its
        risk in closed form (:func:`moment_risk`)."""
        step = self.info.speed * dt
        to_goal = np.hypot(*(goal - plans[:, 1:]).transpose(2, 0, 1)).mean(axis=1) / step
        reach = self.info.robot_radius + self.info.obstacle_radius + self.margin
        risk = np.zeros(plans.shape[0])
        if histories:
            pos, mean, cov = self.move_moments(histories, dt)
            risk = moment_risk(plans, pos, mean, cov, reach, self.gamma)
        if self._walls is not None:
            walls = wall_hits(self._walls, plans, self.info.robot_radius + self.margin, self.gamma)
            risk = 1.0 - (1.0 - risk) * (1.0 - walls)
        cost = to_goal + self.lam * risk
        if self.deadline_s > 0:
            cost = cost + DEADLINE_COST * self.misses_deadline(x, goal, plans, dt)
        return np.asarray(cost, dtype=np.float64)
