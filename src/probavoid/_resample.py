"""The tracker's resampling, compiled (numba; loaded on the first :meth:`Tracker.histories`).

A transcription, in scalar loops, of the numpy path it replaced (``np.searchsorted``, the
snap of sample times onto observation times, ``np.interp``, the extrapolation at the last
velocity) with the same operations in the same order, so the two agree bit for bit
(``tests/test_resample.py`` checks it against :func:`resample_reference`).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


@njit(cache=True)
def _interp(x: float, xp: FloatArray, fp: FloatArray, lo: int, hi: int) -> float:
    """``np.interp(x, xp[lo:hi], fp[lo:hi])`` for ``xp[lo] <= x <= xp[hi - 1]`` and
    strictly increasing ``xp`` (numpy's ``arr_interp``: the bracketing ``j`` with
    ``xp[j] <= x < xp[j + 1]``, ``fp[j]`` on an observation, else ``slope (x - xp[j]) +
    fp[j]``)."""
    n = hi - lo
    if n == 1 or x >= xp[hi - 1]:
        return fp[hi - 1] if x >= xp[hi - 1] else fp[lo]
    a, b = lo, hi - 1  # xp[a] <= x < xp[b]
    while b - a > 1:
        mid = (a + b) // 2
        if xp[mid] <= x:
            a = mid
        else:
            b = mid
    if xp[a] == x:
        return fp[a]
    slope = (fp[a + 1] - fp[a]) / (xp[a + 1] - xp[a])
    return slope * (x - xp[a]) + fp[a]


@njit(cache=True)
def _resample_track(
    times: FloatArray, px: FloatArray, py: FloatArray, lo: int, hi: int, n: int,
    first_row: int, out: FloatArray, t_ref: float, dt: float, max_extrapolation: float,
    latest: float, snap: float,
) -> None:  # fmt: skip
    """One track's history into ``out[first_row : first_row + n]`` from its observations
    ``times / px / py[lo:hi]`` (:meth:`probavoid.tracker.Tracker._resample`)."""
    last = hi - 1
    last_t = times[last]
    vx = vy = 0.0
    if hi - lo >= 2 and times[last] > times[last - 1]:
        gap = times[last] - times[last - 1]
        vx = (px[last] - px[last - 1]) / gap
        vy = (py[last] - py[last - 1]) / gap
    unseen = latest - last_t
    for i in range(n):
        s = t_ref - dt * float(n - 1 - i)
        # np.searchsorted(times, s) (side left) within the track
        a, b = lo, hi
        while a < b:
            mid = (a + b) // 2
            if times[mid] < s:
                a = mid + 1
            else:
                b = mid
        idx = a - lo
        for cand in (idx - 1, idx):
            c = lo + min(max(cand, 0), hi - lo - 1)
            if abs(times[c] - s) <= snap * dt:
                s = times[c]
        s = max(s, times[lo])
        row = first_row + i
        if s <= last_t:
            out[row, 0] = _interp(s, times, px, lo, hi)
            out[row, 1] = _interp(s, times, py, lo, hi)
        else:
            ahead = min(s - last_t, max_extrapolation + unseen)
            out[row, 0] = px[last] + ahead * vx
            out[row, 1] = py[last] + ahead * vy


@njit(cache=True)
def resample_rows(
    times: FloatArray, pos: FloatArray, rows: NDArray[np.intp], lo: NDArray[np.intp],
    hi: NDArray[np.intp], max_history: int, t_ref: float, dt: float,
    max_extrapolation: float, latest: float, snap: float,
) -> tuple[FloatArray, NDArray[np.intp], NDArray[np.intp]]:  # fmt: skip
    """Every track's history, the tracker's store read in place: track ``k``'s
    observations are ``times[rows[k], lo[k]:hi[k]]`` and ``pos[rows[k], lo[k]:hi[k]]``.
    Returns the histories end to end ``(sum(counts), 2)`` (track ``k`` at ``offsets[k] :
    offsets[k] + counts[k]``), ``offsets`` and ``counts``: each track's samples back from
    ``t_ref`` to its first observation, at most ``max_history``."""
    n = rows.shape[0]
    counts = np.empty(n, dtype=np.intp)
    offsets = np.empty(n, dtype=np.intp)
    total = 0
    for k in range(n):
        span = t_ref - times[rows[k], lo[k]]
        counts[k] = min(max_history, int(np.floor(span / dt + snap)) + 1)
        offsets[k] = total
        total += counts[k]
    out = np.empty((total, 2))
    for k in range(n):
        r = rows[k]
        _resample_track(times[r], pos[r, :, 0], pos[r, :, 1], lo[k], hi[k], counts[k],
                        offsets[k], out, t_ref, dt, max_extrapolation, latest, snap)  # fmt: skip
    return out, offsets, counts


def resample_reference(
    times: FloatArray, pos: FloatArray, t_ref: float, dt: float, max_history: int,
    max_extrapolation: float, latest: float, snap: float,
) -> FloatArray:  # fmt: skip
    """The numpy path: one track's history ``(n, 2)`` (what :func:`resample_rows`
    transcribes; kept to test it)."""
    span = t_ref - times[0]
    n = min(max_history, int(np.floor(span / dt + snap)) + 1)
    s = t_ref - dt * np.arange(n - 1, -1, -1, dtype=np.float64)
    idx = np.searchsorted(times, s)
    last = len(times) - 1
    for cand in (np.clip(idx - 1, 0, last), np.clip(idx, 0, last)):
        close = np.abs(times[cand] - s) <= snap * dt
        s = np.where(close, times[cand], s)
    s = np.maximum(s, times[0])
    out = np.empty((n, 2))
    last_t = times[-1]
    inside = s <= last_t
    out[inside, 0] = np.interp(s[inside], times, pos[:, 0])
    out[inside, 1] = np.interp(s[inside], times, pos[:, 1])
    if np.any(~inside):
        if len(times) >= 2 and times[-1] > times[-2]:
            vel = (pos[-1] - pos[-2]) / (times[-1] - times[-2])
        else:
            vel = np.zeros(2)
        ahead = np.minimum(s[~inside] - last_t, max_extrapolation + (latest - last_t))
        out[~inside] = pos[-1] + ahead[:, None] * vel
    return out
