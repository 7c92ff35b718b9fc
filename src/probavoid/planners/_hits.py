"""The compiled hit test of the ``sampled`` planner (numba; loaded on its first plan, so
that importing the planners does not load numba)."""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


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
