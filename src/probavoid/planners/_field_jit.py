"""The predictive planner's region repulsion over its candidates, compiled (numba).

:func:`region_repulsion` is the part of
:meth:`probavoid.planners.predictive.PredictivePlanner._region_repulsion` that runs over
every candidate × obstacle × horizon — the forward capsule, :func:`radial_clearance`,
:func:`bounded_repulsion`, the time weights, the positions past the goal, the most over the
horizons and the sum over the obstacles — with numpy's operations in numpy's order (the
sum over the obstacles as numpy sums a row: pairwise, in blocks of 8), so its numbers are
numpy's bit for bit (``tests/test_predictive.py`` checks it). What depends on the
obstacles alone (the regions' inverse shapes, their centres, the clearance at a centre) the
caller computes with numpy.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from probavoid._vecmath import clip, maximum, row_sum

FloatArray = NDArray[np.float64]


@njit(cache=True)
def region_repulsion(
    path: FloatArray, centre: FloatArray, vel: FloatArray, q_inv: FloatArray,
    at_centre: FloatArray, capsule: bool, span: float, v2_safe: FloatArray,
    influence: float, radius: float, bounded: bool, weights: FloatArray, weighted: bool,
    done: NDArray[np.bool_], masked: bool,
) -> FloatArray:  # fmt: skip
    """``(C,)``: ``sum_n max_h w_h phi(d_cnh)`` for the robot at ``path (C, H, 2)``
    against the regions centred at ``centre (N, H, 2)`` with inverse shapes ``q_inv
    (N, H, 2, 2)``; ``at_centre (N, H)``: the clearance of a point at the centre;
    ``capsule``: stretch each region forward along ``vel (N, 2)`` by up to ``span`` steps
    (``v2_safe``: ``|v|^2``, 1 where 0); ``radius`` (at least 1e-9) and ``influence`` of
    :func:`bounded_repulsion`; ``weights (H,)`` if ``weighted``; ``done (C, H)`` if
    ``masked``: positions that do not count."""
    n_c, n_h = path.shape[0], path.shape[1]
    n_o = centre.shape[0]
    out = np.empty(n_c)
    best = np.empty(n_o)
    for c in range(n_c):
        for o in range(n_o):
            top = -np.inf
            v0, v1 = vel[o, 0], vel[o, 1]
            for h in range(n_h):
                p0 = path[c, h, 0] - centre[o, h, 0]
                p1 = path[c, h, 1] - centre[o, h, 1]
                if capsule:
                    dot = 0.0
                    dot += p0 * v0
                    dot += p1 * v1
                    s = clip(dot / v2_safe[o], 0.0, span)
                    p0 = p0 - s * v0
                    p1 = p1 - s * v1
                m2 = (q_inv[o, h, 0, 0] * (p0 * p0) + 2.0 * q_inv[o, h, 0, 1] * p0 * p1) \
                    + q_inv[o, h, 1, 1] * (p1 * p1)
                m = math.sqrt(maximum(m2, 0.0))
                if m > 0:
                    d = math.hypot(p0, p1) * (1.0 - 1.0 / m)
                else:
                    d = at_centre[o, h]
                if bounded:
                    if d >= 0:
                        x = clip(1.0 - d / influence, 0.0, 1.0)
                        phi = x * x
                    else:
                        nd = -d
                        phi = 1.0 + (nd if nd <= radius else radius) / radius
                else:
                    de = d if d >= 1e-3 else 1e-3
                    phi = (1.0 / de - 1.0 / influence) * influence if d < influence else 0.0
                if weighted:
                    phi = phi * weights[h]
                if masked and done[c, h]:
                    phi = 0.0
                if phi > top or h == 0:
                    top = phi
            best[o] = top
        out[c] = row_sum(best, 0, n_o)
    return out


@njit(cache=True)
def sweep_violation(
    sweep: FloatArray, pos: FloatArray, disc_c: FloatArray, ts: FloatArray,
    disc_r: FloatArray, need: float,
) -> FloatArray:  # fmt: skip
    """``(C,)``: the first-step safety violation of a robot model's candidates
    (``PredictivePlanner._violation`` of their swept distances): for each candidate's
    points ``sweep (C, S + 1, 2)`` at the fractions ``ts (S + 1,)`` of the step and each
    obstacle's reach disc (centre ``pos + ts disc_c``, radius ``ts disc_r``), the
    shortfall of the least clearance against ``need``, per ``need``, summed over the
    obstacles (as numpy sums a row)."""
    n_c, n_s = sweep.shape[0], sweep.shape[1]
    n_o = pos.shape[0]
    out = np.empty(n_c)
    short = np.empty(n_o)
    scale = need if need >= 1e-9 else 1e-9
    for c in range(n_c):
        for o in range(n_o):
            worst = np.inf
            for s in range(n_s):
                r0 = sweep[c, s, 0] - (pos[o, 0] + ts[s] * disc_c[o, 0])
                r1 = sweep[c, s, 1] - (pos[o, 1] + ts[s] * disc_c[o, 1])
                gap = np.hypot(r0, r1) - ts[s] * disc_r[o]
                if gap < worst or s == 0:
                    worst = gap
            v = (need - worst) / scale
            short[o] = maximum(v, 0.0)
        out[c] = row_sum(short, 0, n_o)
    return out
