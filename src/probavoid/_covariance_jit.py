"""The calibrated covariance of a batch of histories, compiled (numba).

:func:`adaptive_covariance` is :func:`probavoid.calibration.calibrated_covariance`'s
arithmetic — the features of :func:`~probavoid.calibration._track_features`, the covariance of
:func:`~probavoid.calibration._covariance_from_features` and the adaptation of
:func:`~probavoid.calibration._adaptive_covariance` — track by track, with the same
operations in the same order, numpy's ``power`` (:mod:`probavoid._vecmath`) and numpy's
fast paths for ``x ** 2``, ``x ** 0.5``, ``x ** 1`` and ``x ** -1``: the same numbers bit
for bit (``tests/test_calibration.py`` checks it). The numpy functions stay for the fit,
which evaluates one set of features under many parameters.

The terms that depend on the horizon alone (``floor^2 + growth^2 t^p``, ``noise_gain h^p``,
``t^p`` of the speed and acceleration terms) are computed by the caller, with numpy.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from probavoid._vecmath import power_into

FloatArray = NDArray[np.float64]


@njit(cache=True)
def _spow(x: float, p: float, svml: bool, buf: FloatArray) -> float:
    """``x ** p`` as numpy computes it for an array and a scalar exponent."""
    if p == 2.0:
        return x * x
    if p == 0.5:
        return math.sqrt(x)
    if p == 1.0:
        return x
    if p == -1.0:
        return 1.0 / x
    buf[0], buf[1] = x, p
    power_into(buf[2:3], buf[0:1], buf[1:2], 1, svml)
    return buf[2]


@njit(cache=True)
def _features(
    pts: FloatArray, lo: int, hi: int, window: int, dt: float, out: FloatArray
) -> None:
    """``out[:8]``: velocity (2), ``S_acc`` (4, row-major) and acceleration (2) of the
    history ``pts[lo:hi]`` (``_features`` of :mod:`probavoid.calibration`)."""
    n_pts = hi - lo
    if n_pts >= 2:
        out[0] = pts[hi - 1, 0] - pts[hi - 2, 0]
        out[1] = pts[hi - 1, 1] - pts[hi - 2, 1]
    else:
        out[0] = 0.0
        out[1] = 0.0
    start = max(lo, hi - (window + 1))
    n = hi - start - 1  # moves
    for j in range(2, 8):
        out[j] = 0.0
    if n >= 2:
        s00 = s01 = s10 = s11 = 0.0
        for k in range(n - 1):
            a0 = (pts[start + k + 2, 0] - pts[start + k + 1, 0]) - \
                (pts[start + k + 1, 0] - pts[start + k, 0])
            a1 = (pts[start + k + 2, 1] - pts[start + k + 1, 1]) - \
                (pts[start + k + 1, 1] - pts[start + k, 1])
            s00 += a0 * a0
            s01 += a0 * a1
            s10 += a1 * a0
            s11 += a1 * a1
        m = n - 1
        out[2], out[3], out[4], out[5] = s00 / m, s01 / m, s10 / m, s11 / m
        scale = dt * dt * (n - 1)
        first0 = pts[start + 1, 0] - pts[start, 0]
        first1 = pts[start + 1, 1] - pts[start, 1]
        last0 = pts[start + n, 0] - pts[start + n - 1, 0]
        last1 = pts[start + n, 1] - pts[start + n - 1, 1]
        out[6] = (last0 - first0) / scale
        out[7] = (last1 - first1) / scale


@njit(cache=True)
def _covariance(
    f: FloatArray, j_diag: float, j_noise: float, j_speed: float, j_accel: float,
    dt: float, sg2: float, speed_power: float, cross: float, ag2: float, svml: bool,
    buf: FloatArray, out: FloatArray,
) -> None:  # fmt: skip
    """``out[:4]`` (row-major 2 × 2): the covariance of features ``f`` at one horizon
    (``_covariance_from_features``; ``j_*`` the horizon's terms)."""
    v0, v1 = f[0], f[1]
    step = math.hypot(v0, v1)
    speed = step / dt
    if step > 0:
        safe = step
        u0, u1 = v0 / safe, v1 / safe
    else:
        u0, u1 = 1.0, 0.0
    uu00, uu01, uu10, uu11 = u0 * u0, u0 * u1, u1 * u0, u1 * u1
    an00 = uu00 + cross * (1.0 - uu00)
    an01 = uu01 + cross * (0.0 - uu01)
    an10 = uu10 + cross * (0.0 - uu10)
    an11 = uu11 + cross * (1.0 - uu11)
    sp = speed if speed > 0 else 0.0
    speed_term = sg2 * _spow(sp, speed_power, svml, buf)
    a2 = f[6] * f[6] + f[7] * f[7]
    acc = ag2 * a2
    c = speed_term * j_speed
    d = acc * j_accel
    out[0] = ((j_diag * 1.0 + j_noise * f[2]) + c * an00) + d * 1.0
    out[1] = ((j_diag * 0.0 + j_noise * f[3]) + c * an01) + d * 0.0
    out[2] = ((j_diag * 0.0 + j_noise * f[4]) + c * an10) + d * 0.0
    out[3] = ((j_diag * 1.0 + j_noise * f[5]) + c * an11) + d * 1.0


@njit(cache=True)
def adaptive_covariance(
    hist: FloatArray, hs: FloatArray, dt: float, window: int, residual_horizons: int,
    now_terms: FloatArray, past_terms: FloatArray, sg2: float, speed_power: float,
    cross: float, ag2: float, nu: float, scale: float, cap: float, svml: bool,
) -> FloatArray:  # fmt: skip
    """``(n, H, 2, 2)``: ``calibrated_covariance(hist (n, T, 2), hs (H,), dt)``.
    ``now_terms (4, H)`` and ``past_terms (4, R)``: each horizon's diagonal, noise, speed
    and acceleration terms (the module docstring) at ``hs`` and at ``1..R``."""
    n, t_len = hist.shape[0], hist.shape[1]
    n_h = hs.shape[0]
    out = np.empty((n, n_h, 2, 2))
    f = np.empty(8)
    c4 = np.empty(4)
    buf = np.empty(3)
    num = np.empty(n_h)
    den = np.empty(n_h)
    r_lo = max(0, t_len - (window + 1))  # the recent positions: r_lo .. t_len - 1
    n_recent = t_len - r_lo
    for i in range(n):
        pts = hist[i]
        _features(pts, 0, t_len, window, dt, f)
        for j in range(n_h):
            _covariance(f, now_terms[0, j], now_terms[1, j], now_terms[2, j], now_terms[3, j],
                        dt, sg2, speed_power, cross, ag2, svml, buf, c4)  # fmt: skip
            out[i, j, 0, 0], out[i, j, 0, 1] = c4[0], c4[1]
            out[i, j, 1, 0], out[i, j, 1, 1] = c4[2], c4[3]
        any_past = False
        for j in range(n_h):
            num[j] = nu
            den[j] = nu
        for hp in range(1, residual_horizons + 1):
            for k in range(hp + 1, n_recent):
                any_past = True
                hi = r_lo + k - hp + 1  # the prefix: recent[: k - hp + 1]
                lv0 = pts[hi - 1, 0] - pts[hi - 2, 0]
                lv1 = pts[hi - 1, 1] - pts[hi - 2, 1]
                e0 = pts[r_lo + k, 0] - (pts[hi - 1, 0] + float(hp) * lv0)
                e1 = pts[r_lo + k, 1] - (pts[hi - 1, 1] + float(hp) * lv1)
                _features(pts, r_lo, hi, window, dt, f)
                p = hp - 1
                _covariance(f, past_terms[0, p], past_terms[1, p], past_terms[2, p],
                            past_terms[3, p], dt, sg2, speed_power, cross, ag2, svml, buf,
                            c4)  # fmt: skip
                a, b, c = c4[0], c4[1], c4[3]
                det = a * c - b * b
                regular = det > 1e-300
                safe = det if regular else 1.0
                m2 = (c * (e0 * e0) - 2.0 * b * e0 * e1 + a * (e1 * e1)) / safe
                if not regular:
                    m2 = np.inf
                if not math.isfinite(m2):
                    m2 = cap
                m2 = m2 if m2 < cap else cap
                for j in range(n_h):
                    use = hs[j] >= hp or hp == 1
                    num[j] = num[j] + (m2 if use else 0.0)
                    den[j] = den[j] + (2.0 if use else 0.0)
        if residual_horizons > 0 and any_past:
            for j in range(n_h):
                ratio = num[j] / den[j]
                for a_ in range(2):
                    for b_ in range(2):
                        out[i, j, a_, b_] = out[i, j, a_, b_] * ratio
        for j in range(n_h):
            for a_ in range(2):
                for b_ in range(2):
                    out[i, j, a_, b_] = scale * out[i, j, a_, b_]
    return out
