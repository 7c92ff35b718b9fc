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

FloatArray = NDArray[np.float64]


@njit(cache=True, inline="always")
def _clip(x: float, lo: float, hi: float) -> float:
    """``np.clip`` of a finite float (numpy's max, then min)."""
    m = x if x > lo else lo
    return m if m < hi else hi


@njit(cache=True)
def _block_sum(a: FloatArray, lo: int, n: int) -> float:
    """numpy's pairwise sum of ``a[lo:lo + n]``, ``n <= 128``: in order below 8, else in
    8 running sums combined as a tree, then the rest in order."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[lo + i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    while i < n - (n % 8):
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@njit(cache=True)
def row_sum(a: FloatArray, lo: int, n: int) -> float:
    """``numpy.sum`` of ``a[lo:lo + n]`` (contiguous): blocks of at most 128 summed
    pairwise, longer rows halved (at a multiple of 8) and their halves' sums added — numpy's
    recursion, on a stack (numba's cache cannot hold a recursive function)."""
    if n <= 128:
        return _block_sum(a, lo, n)
    s_lo = np.empty(64, dtype=np.int64)
    s_n = np.empty(64, dtype=np.int64)
    phase = np.zeros(64, dtype=np.int64)
    left = np.empty(64)
    s_lo[0], s_n[0], top, ret = lo, n, 1, 0.0
    while top > 0:
        f = top - 1
        if s_n[f] <= 128:
            ret = _block_sum(a, s_lo[f], s_n[f])
            top -= 1
            continue
        half = s_n[f] // 2
        half -= half % 8
        if phase[f] == 0:  # the left half first
            phase[f] = 1
            s_lo[top], s_n[top], phase[top] = s_lo[f], half, 0
            top += 1
        elif phase[f] == 1:  # the left half's sum is in ret: the right half
            left[f], phase[f] = ret, 2
            s_lo[top], s_n[top], phase[top] = s_lo[f] + half, s_n[f] - half, 0
            top += 1
        else:
            ret = left[f] + ret
            top -= 1
    return ret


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
                    s = _clip(dot / v2_safe[o], 0.0, span)
                    p0 = p0 - s * v0
                    p1 = p1 - s * v1
                m2 = (q_inv[o, h, 0, 0] * (p0 * p0) + 2.0 * q_inv[o, h, 0, 1] * p0 * p1) \
                    + q_inv[o, h, 1, 1] * (p1 * p1)
                m = math.sqrt(m2 if (m2 >= 0.0 or math.isnan(m2)) else 0.0)
                if m > 0:
                    d = math.hypot(p0, p1) * (1.0 - 1.0 / m)
                else:
                    d = at_centre[o, h]
                if bounded:
                    if d >= 0:
                        x = _clip(1.0 - d / influence, 0.0, 1.0)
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
            short[o] = v if (v >= 0.0 or v != v) else 0.0
        out[c] = row_sum(short, 0, n_o)
    return out
