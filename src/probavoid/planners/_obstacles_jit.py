"""What the look-ahead planners read off the obstacles' histories each step, compiled (numba),
on every history at once (``points`` their positions end to end,
:func:`probavoid.planners.base.concat_histories`):

- :func:`erratic_movers`: ``PredictivePlanner.erratic_movers`` with its back-test
  (:func:`probavoid.planners.obstacles.looks_independent`);
- :func:`future_laws`: the sampled MPC's laws of each obstacle's future moves;
- :func:`reach_discs`: :class:`probavoid.planners.obstacles.ReachModel`.

Each does numpy's operations in numpy's order (a mean over the moves summed in order, a mean
of squares over them summed pairwise as numpy sums a row, numpy's ``arctan2``:
:mod:`probavoid._vecmath`), so its answers are the numpy code's (hypothesis tests in
``tests/test_predictive.py`` and ``tests/test_sampled.py``).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from probavoid._vecmath import atan2_into, maximum, minimum, row_sum

FloatArray = NDArray[np.float64]


@njit(cache=True)
def erratic_movers(
    points: FloatArray, starts: NDArray[np.intp], lengths: NDArray[np.intp], least: int,
    window: int, min_step: float, min_turn: float, min_scatter: float, svml: bool,
) -> NDArray[np.bool_]:  # fmt: skip
    """``(N,)``: for each history ``points[starts[i] : starts[i] + lengths[i]]``, whether
    it is seen at least ``least`` times, its last ``window`` moves look independent (the
    back-test), their mean is at least ``min_step`` long, one of them turns at least
    ``min_turn`` (radians) off the mean's direction and their scatter about the mean
    exceeds ``min_scatter`` (m^2)."""
    n = starts.shape[0]
    out = np.zeros(n, dtype=np.bool_)
    two_pi = 2 * np.pi
    for i in range(n):
        t = lengths[i]
        if t < least:
            continue
        lo = starts[i] + max(0, t - (window + 1))
        k = starts[i] + t - lo - 1  # moves
        mv = np.empty((2, k))
        for j in range(k):
            mv[0, j] = points[lo + j + 1, 0] - points[lo + j, 0]
            mv[1, j] = points[lo + j + 1, 1] - points[lo + j, 1]
        # the back-test: eq (1) against the mean of the moves before
        e1 = np.empty(k - 1)
        ed = np.empty(k - 1)
        c0, c1 = mv[0, 0], mv[1, 0]
        for j in range(1, k):
            a0 = mv[0, j] - mv[0, j - 1]
            a1 = mv[1, j] - mv[1, j - 1]
            e1[j - 1] = 0.0 + a0 * a0 + a1 * a1
            p0, p1 = c0 / float(j), c1 / float(j)
            d0, d1 = mv[0, j] - p0, mv[1, j] - p1
            ed[j - 1] = 0.0 + d0 * d0 + d1 * d1
            c0, c1 = c0 + mv[0, j], c1 + mv[1, j]
        independent = row_sum(ed, 0, k - 1) / (k - 1) < row_sum(e1, 0, k - 1) / (k - 1)
        if not independent:
            continue
        m0, m1 = mv[0, 0], mv[1, 0]
        for j in range(1, k):
            m0 += mv[0, j]
            m1 += mv[1, j]
        m0, m1 = m0 / k, m1 / k
        if not np.hypot(m0, m1) >= min_step:
            continue
        ref = np.empty(1)
        atan2_into(ref, np.array([m1]), np.array([m0]), 1, svml)
        ang = np.empty(k)
        atan2_into(ang, mv[1], mv[0], k, svml)
        turn = -np.inf
        sq = np.empty(k)
        for j in range(k):
            w = abs((ang[j] - ref[0] + np.pi) % two_pi - np.pi)
            if w > turn:
                turn = w
            d0, d1 = mv[0, j] - m0, mv[1, j] - m1
            sq[j] = 0.0 + d0 * d0 + d1 * d1
        out[i] = turn >= min_turn and row_sum(sq, 0, k) / k > min_scatter
    return out


@njit(cache=True)
def future_laws(
    points: FloatArray, starts: NDArray[np.intp], lengths: NDArray[np.intp], window: int,
    sigma: float, svml: bool,
) -> tuple[FloatArray, NDArray[np.int8], FloatArray]:  # fmt: skip
    """The sampled MPC's laws of each obstacle's future moves
    (:meth:`probavoid.planners.sampled.SampledPlanner.futures`): positions ``(N, 2)``,
    kinds ``(N,)`` (moves seen: 0, 1, or 2 and more) and laws ``(N, 5)`` from each
    history's last ``window`` moves, measurement noise ``sigma`` (metres) taken out of
    them first (``_less_noise``, then ``_polar_laws``)."""
    n = starts.shape[0]
    pos = np.empty((n, 2))
    kind = np.empty(n, dtype=np.int8)
    law = np.zeros((n, 5))
    two_pi = 2 * np.pi
    for i in range(n):
        t = lengths[i]
        end = starts[i] + t
        lo = starts[i] + max(0, t - (window + 1))
        pos[i, 0], pos[i, 1] = points[end - 1, 0], points[end - 1, 1]
        k = end - lo - 1
        kind[i] = min(k, 2)
        if k == 0:
            continue
        if k == 1:
            s0 = points[lo + 1, 0] - points[lo, 0]
            s1 = points[lo + 1, 1] - points[lo, 1]
            law[i, 0], law[i, 1] = s0, s1
            law[i, 2] = np.hypot(s0, s1) / (k + 1)
            continue
        seen = np.empty((2, k))
        for j in range(k):
            seen[0, j] = points[lo + j + 1, 0] - points[lo + j, 0]
            seen[1, j] = points[lo + j + 1, 1] - points[lo + j, 1]
        if sigma != 0:  # _less_noise
            m0, m1 = seen[0, 0], seen[1, 0]
            for j in range(1, k):
                m0 += seen[0, j]
                m1 += seen[1, j]
            m0, m1 = m0 / k, m1 / k
            sq = np.empty(k)
            for j in range(k):
                d0, d1 = seen[0, j] - m0, seen[1, j] - m1
                sq[j] = 0.0 + d0 * d0 + d1 * d1
            scatter = row_sum(sq, 0, k) / k
            keep = np.sqrt(maximum(0.0, 1.0 - 4.0 * sigma**2 / maximum(scatter, 1e-300)))
            for j in range(k):
                seen[0, j] = m0 + (seen[0, j] - m0) * keep
                seen[1, j] = m1 + (seen[1, j] - m1) * keep
        # _polar_laws
        tx, ty = seen[0, 0], seen[1, 0]
        for j in range(1, k):
            tx += seen[0, j]
            ty += seen[1, j]
        ref = np.arctan2(ty, tx) if np.hypot(tx, ty) > 1e-12 else 0.0
        ang = np.empty(k)
        atan2_into(ang, seen[1], seen[0], k, svml)
        lo_s = hi_s = np.hypot(seen[0, 0], seen[1, 0])
        lo_h = hi_h = (ang[0] - ref + np.pi) % two_pi - np.pi
        for j in range(1, k):
            sp = np.hypot(seen[0, j], seen[1, j])
            rel = (ang[j] - ref + np.pi) % two_pi - np.pi
            lo_s, hi_s = minimum(lo_s, sp), maximum(hi_s, sp)
            lo_h, hi_h = minimum(lo_h, rel), maximum(hi_h, rel)
        ws, wh = (hi_s - lo_s) / (k - 1), (hi_h - lo_h) / (k - 1)
        law[i, 0] = ref
        law[i, 1], law[i, 2] = maximum(lo_s - ws, 0.0), hi_s + ws
        law[i, 3], law[i, 4] = maximum(lo_h - wh, -np.pi), minimum(hi_h + wh, np.pi)
    return pos, kind, law


@njit(cache=True)
def reach_discs(
    points: FloatArray, starts: NDArray[np.intp], lengths: NDArray[np.intp], window: int,
    floor: float, unknown_step: float, min_step: float, grow: float,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:  # fmt: skip
    """:class:`probavoid.planners.obstacles.ReachModel` on every history at once: positions
    ``(N, 2)``, fastest moves ``(N,)`` and the reach discs' offsets ``(N, 2)`` and radii
    ``(N,)``. ``unknown_step``: ``unknown_speed dt / (1 + margin)``; ``min_step``:
    ``min_speed dt``; ``grow``: ``1 + margin``."""
    n = starts.shape[0]
    pos = np.empty((n, 2))
    top = np.empty(n)
    disc_c = np.zeros((n, 2))
    disc_r = np.empty(n)
    for i in range(n):
        lo, t = starts[i], lengths[i]
        end = lo + t
        pos[i, 0], pos[i, 1] = points[end - 1, 0], points[end - 1, 1]
        if t < 2:
            top[i] = unknown_step
            disc_r[i] = top[i]
        else:
            k = t - 1
            fastest = -np.inf
            for j in range(k):
                s = np.hypot(points[lo + j + 1, 0] - points[lo + j, 0],
                             points[lo + j + 1, 1] - points[lo + j, 1])  # fmt: skip
                fastest = s if s > fastest else fastest
            top[i] = fastest
            disc_r[i] = fastest
            if k >= 3:
                first = max(0, k - window) if window > 0 else 0  # the last `window` moves
                m0 = points[lo + first + 1, 0] - points[lo + first, 0]
                m1 = points[lo + first + 1, 1] - points[lo + first, 1]
                for j in range(first + 1, k):
                    m0 += points[lo + j + 1, 0] - points[lo + j, 0]
                    m1 += points[lo + j + 1, 1] - points[lo + j, 1]
                m0, m1 = m0 / (k - first), m1 / (k - first)
                dev = -np.inf
                for j in range(first, k):
                    d = np.hypot((points[lo + j + 1, 0] - points[lo + j, 0]) - m0,
                                 (points[lo + j + 1, 1] - points[lo + j, 1]) - m1)  # fmt: skip
                    dev = d if d > dev else dev
                disc_c[i, 0], disc_c[i, 1] = m0, m1
                disc_r[i] = maximum(dev, floor * fastest)
        top[i] = maximum(top[i], min_step) * grow
        disc_r[i] = disc_r[i] * grow
    return pos, top, disc_c, disc_r
