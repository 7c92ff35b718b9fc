"""The compiled hit test of the ``sampled`` planner (numba; loaded on its first plan, so
that importing the planners does not load numba)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
#: The disc's quadrature for :func:`moment_risk`: rings of equal area, points on each.
_RINGS, _SPOKES = 4, 8
#: Squared standard deviations beyond which a hit is taken as impossible (8 sd).
_FAR = 64.0


@njit(cache=True)
def plan_hits(plans: FloatArray, futures: FloatArray, reach: float, gamma: float) -> FloatArray:
    """:func:`probavoid.planners.sampled.plan_hits`, compiled."""
    n_plans, h1, _ = plans.shape
    n_fut, _, n_obs, _ = futures.shape
    r2 = reach * reach
    out = np.zeros((n_plans, n_fut))
    for p in range(n_plans):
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
                    out[p, m] = w
                    break
                w *= gamma
    return out


@njit(cache=True)
def plan_risk(plans: FloatArray, futures: FloatArray, reach: float, gamma: float) -> FloatArray:
    """:func:`probavoid.planners.sampled.plan_risk`, compiled."""
    hits = plan_hits(plans, futures, reach, gamma)
    n_plans, n_fut = hits.shape
    out = np.zeros(n_plans)
    for p in range(n_plans):
        acc = 0.0
        for m in range(n_fut):
            acc += hits[p, m]
        out[p] = acc / n_fut
    return out


@njit(cache=True)
def moment_risk(
    plans: FloatArray,
    pos: FloatArray,
    mean_move: FloatArray,
    cov_move: FloatArray,
    reach: float,
    gamma: float,
) -> FloatArray:
    """:func:`probavoid.planners.risk.moment_risk`, compiled."""
    n_plans, h1, _ = plans.shape
    n_obs = pos.shape[0]
    half_r2 = 0.5 * reach * reach
    out = np.zeros(n_plans)
    for p in range(n_plans):
        free = 1.0
        for n in range(n_obs):
            worst = 0.0
            w = 1.0
            for t in range(1, h1):
                # the means' closest approach over the step (swept, as sampled's hit test)
                r0x = plans[p, t - 1, 0] - (pos[n, 0] + (t - 1) * mean_move[n, 0])
                r0y = plans[p, t - 1, 1] - (pos[n, 1] + (t - 1) * mean_move[n, 1])
                ex = plans[p, t, 0] - (pos[n, 0] + t * mean_move[n, 0]) - r0x
                ey = plans[p, t, 1] - (pos[n, 1] + t * mean_move[n, 1]) - r0y
                ee = ex * ex + ey * ey
                f = 1.0
                if ee > 1e-12:
                    f = min(1.0, max(0.0, -(r0x * ex + r0y * ey) / ee))
                dx = r0x + f * ex
                dy = r0y + f * ey
                d = np.sqrt(dx * dx + dy * dy)
                s_xx = t * cov_move[n, 0, 0] + 1e-12
                s_xy = t * cov_move[n, 0, 1]
                s_yy = t * cov_move[n, 1, 1] + 1e-12
                det = s_xx * s_yy - s_xy * s_xy
                root = np.sqrt(0.25 * (s_xx - s_yy) ** 2 + s_xy * s_xy)
                s_min2 = 0.5 * (s_xx + s_yy) - root
                s_max2 = 0.5 * (s_xx + s_yy) + root
                if d > reach and (d - reach) ** 2 > _FAR * s_max2:
                    hit = 0.0  # the disc's nearest point is more than 8 sd away: < 1e-14
                elif 9.0 * s_min2 < reach * reach:
                    # narrow: the disc's edge is locally straight at the spread's scale
                    if d <= 1e-12:
                        hit = 1.0
                    else:
                        ux, uy = dx / d, dy / d
                        s_r = np.sqrt(ux * ux * s_xx + 2.0 * ux * uy * s_xy + uy * uy * s_yy)
                        hit = 0.5 * math.erfc((d - reach) / (s_r * math.sqrt(2.0)))
                else:
                    # wide: the density over the disc, equal-area midpoint rule
                    acc = 0.0
                    for k in range(_RINGS):
                        rk = reach * np.sqrt((k + 0.5) / _RINGS)
                        for j in range(_SPOKES):
                            a = (j + 0.5 * (k % 2)) * (2.0 * np.pi / _SPOKES)
                            qx = dx + rk * np.cos(a)
                            qy = dy + rk * np.sin(a)
                            acc += np.exp(
                                -0.5 * (s_yy * qx * qx - 2.0 * s_xy * qx * qy + s_xx * qy * qy)
                                / det
                            )
                    hit = min(1.0, acc * half_r2 / (_RINGS * _SPOKES) / np.sqrt(det))
                if w * hit > worst:
                    worst = w * hit
                w *= gamma
            free *= 1.0 - worst
        out[p] = 1.0 - free
    return out
