"""Prediction quality on real pedestrians: ADE/FDE and region coverage (SPEC §4, §5).

The predictor is the paper's: eq (1) extended ``h`` steps, ``r_i + h (r_i - r_{i-1})``
(:func:`probavoid.predict_mean`), and its prediction region, the k-sigma ellipse of the
movement covariance (:func:`probavoid.predict_region`, covariance scaled by ``h``).

Windows
-------
A window is ``obs_len + pred_len`` (8 + 12 = 20) consecutive annotations of one
uninterrupted track (consecutive grid frames, ``frame_step`` apart, 0.4 s), taken at every
start position (stride 1). A track of ``T`` annotations gives ``max(0, T - 19)`` windows.
Tracks are split at gaps by the loader, so no window spans a gap and nothing is
interpolated. There is no minimum number of other pedestrians in the scene.

This per-track count is what the reference figures of ``shared/data/ethucy/README.md`` use
(ETH 364, Hotel 1197, Zara 1 2356 windows). It differs from Social GAN's
``TrajectoryDataset`` in one respect: that class keeps a 20-frame sequence only if it
holds more than ``min_ped = 1`` complete pedestrians, i.e. it drops pedestrians who walk
alone (ETH 181, Hotel 1053, Zara 1 2253 windows with the same files). Without that
filter it counts the same 364 / 1197 / 2356: its sequences run over the file's *distinct*
frame numbers, which differ from the uniform grid only where no one at all is annotated,
and would bridge a pedestrian's own gap only across such empty frames (these three files
have no gaps in any pedestrian's track).

Metrics
-------
For a window with observed positions ``r_1..r_8`` and true future ``r_9..r_20``:

* displacement error at horizon ``h``: ``|predict_mean(r_1..r_8, h) - r_{8+h}|``;
* ADE: the mean of the errors over ``h = 1..12`` — averaged over windows;
* FDE: the error at ``h = 12`` — averaged over windows;
* coverage at ``h``: the fraction of windows whose ``r_{8+h}`` lies inside
  ``predict_region(r_1..r_8, window, k, horizon=h)`` (only the last ``window + 1``
  observed positions enter the covariance; boundary included);
* nominal: ``1 - exp(-k^2 / 2)``, the mass of a 2-D normal inside its k-sigma ellipse —
  what coverage would be if the region were a calibrated predictive distribution.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from numpy.typing import NDArray

from probavoid.data.ethucy import DataError, Recording, load_ethucy
from probavoid.prediction import predict_mean
from probavoid.region import predict_region

__all__ = [
    "coverage_interval",
    "evaluate_prediction",
    "nominal_coverage",
    "prediction_windows",
    "prediction_windows_at",
    "window_tracks",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


def nominal_coverage(k: float) -> float:
    """``1 - exp(-k^2/2)``: the probability mass of a 2-D normal inside its k-sigma ellipse."""
    return 1.0 - math.exp(-(k**2) / 2.0)


def prediction_windows(recording: Recording, obs_len: int = 8, pred_len: int = 12) -> FloatArray:
    """All full windows of ``obs_len + pred_len`` consecutive positions, ``(W, L, 2)``.

    Stride 1 within every uninterrupted track, tracks in the recording's order (see the
    module docstring for the exact definition).
    """
    return prediction_windows_at(recording, obs_len, pred_len)[0]


def prediction_windows_at(
    recording: Recording, obs_len: int = 8, pred_len: int = 12
) -> tuple[FloatArray, IntArray]:
    """:func:`prediction_windows` and when each prediction is made.

    Returns
    -------
    windows : ``(W, L, 2)``, the windows of :func:`prediction_windows`, same order.
    frames : ``(W,)`` the frame number of each window's last observed position (index
        ``obs_len - 1``); its target at horizon ``h`` is at ``frames + h * frame_step``.
    """
    obs_len = _positive_int(obs_len, "obs_len")
    length = obs_len + _positive_int(pred_len, "pred_len")
    full = [t for t in recording.tracks if len(t) >= length]
    if not full:
        return np.empty((0, length, 2)), np.empty(0, dtype=np.int64)
    windows = np.concatenate(
        [np.moveaxis(sliding_window_view(t.positions, length, axis=0), -1, -2) for t in full],
        axis=0,
    )
    frames = np.concatenate([t.frames[obs_len - 1 : len(t) - length + obs_len] for t in full])
    return np.ascontiguousarray(windows, dtype=np.float64), frames.astype(np.int64)


def window_tracks(recording: Recording, obs_len: int = 8, pred_len: int = 12) -> IntArray:
    """``(W,)`` for each window of :func:`prediction_windows`, the index of its track in
    ``recording.tracks``: the clusters of :func:`probavoid.stats.cluster_interval`."""
    length = _positive_int(obs_len, "obs_len") + _positive_int(pred_len, "pred_len")
    counts = [len(t) - length + 1 if len(t) >= length else 0 for t in recording.tracks]
    return np.repeat(np.arange(len(counts), dtype=np.int64), counts)


def coverage_interval(
    inside: NDArray[np.bool_], tracks: IntArray, hs: Sequence[int]
) -> dict[str, list[float]]:
    """95 % interval of the coverage at each horizon (columns of ``inside (W, len(hs))``),
    resampling whole tracks (:func:`probavoid.stats.cluster_interval`)."""
    from probavoid.stats import cluster_interval  # on first use: it imports scipy

    ci = cluster_interval(inside, tracks)
    return {str(int(h)): [float(lo), float(hi)] for h, (lo, hi) in zip(hs, ci, strict=True)}


def evaluate_prediction(
    recording_or_path: Recording | str | os.PathLike[str],
    obs_len: int = 8,
    pred_len: int = 12,
    window: int = 5,
    k: float = 2.0,
    horizons: Sequence[int] | None = None,
) -> dict[str, Any]:
    """ADE/FDE of the constant-velocity predictor and coverage of its k-sigma region.

    Parameters
    ----------
    recording_or_path : a :class:`~probavoid.data.Recording` or an ETH/UCY file
        (loaded with :func:`~probavoid.data.load_ethucy`).
    obs_len : observed positions per window (>= 2: eq 1 needs one movement).
    pred_len : predicted positions per window.
    window : n, movements in the region's covariance (eq 7–14).
    k : Mahalanobis radius of the region.
    horizons : horizons at which coverage is measured; default every ``1..pred_len``.

    Returns
    -------
    A JSON-ready dict: ``file``, ``windows`` (count), ``ade``, ``fde`` (metres),
    ``coverage`` (``{"1": ..., ..., "12": ...}``, fractions in [0, 1]), ``coverage_ci95``
    (``{"1": [low, high], ...}``: 95 % interval, resampling whole tracks), ``nominal``,
    ``k``, ``window``, ``obs_len``, ``pred_len``, ``dt``, ``tracks``.

    Raises
    ------
    DataError
        The file is missing or malformed, or no track has ``obs_len + pred_len``
        consecutive annotations (there is nothing to evaluate).
    ValueError
        A parameter out of range.
    """
    obs_len = _positive_int(obs_len, "obs_len")
    pred_len = _positive_int(pred_len, "pred_len")
    if obs_len < 2:
        raise ValueError(f"obs_len: must be >= 2 (eq 1 needs two positions), got {obs_len}")
    window = _positive_int(window, "window")
    k = float(k)
    if not (math.isfinite(k) and k > 0):
        raise ValueError(f"k: must be finite and > 0, got {k!r}")
    hs = _horizons(horizons, pred_len)

    if isinstance(recording_or_path, Recording):
        rec = recording_or_path
    else:
        rec = load_ethucy(recording_or_path)
    label = str(rec.path) if rec.path is not None else rec.name

    windows = prediction_windows(rec, obs_len, pred_len)
    n = windows.shape[0]
    if n == 0:
        raise DataError(
            f"{label}: no track has {obs_len + pred_len} consecutive annotations "
            f"({obs_len} observed + {pred_len} predicted); nothing to evaluate"
        )
    obs, fut = windows[:, :obs_len], windows[:, obs_len:]

    pred = np.stack([predict_mean(obs, h) for h in range(1, pred_len + 1)], axis=1)
    err = np.linalg.norm(pred - fut, axis=-1)  # (W, pred_len)

    inside = np.empty((n, len(hs)), dtype=bool)
    for i, h in enumerate(hs):
        region = predict_region(obs, window=window, k=k, horizon=h)
        inside[:, i] = region.contains(fut[:, h - 1])
    coverage = {str(h): float(inside[:, i].mean()) for i, h in enumerate(hs)}

    return {
        "file": label,
        "windows": int(n),
        "ade": float(err.mean()),
        "fde": float(err[:, -1].mean()),
        "coverage": coverage,
        "coverage_ci95": coverage_interval(inside, window_tracks(rec, obs_len, pred_len), hs),
        "nominal": nominal_coverage(k),
        "k": k,
        "window": window,
        "obs_len": obs_len,
        "pred_len": pred_len,
        "dt": rec.dt,
        "tracks": len(rec.tracks),
    }


def _positive_int(value: int, name: str) -> int:
    if isinstance(value, bool) or int(value) != value or value < 1:
        raise ValueError(f"{name}: must be a positive integer, got {value!r}")
    return int(value)


def _horizons(horizons: Sequence[int] | None, pred_len: int) -> list[int]:
    if horizons is None:
        return list(range(1, pred_len + 1))
    out: list[int] = []
    for h in horizons:
        if isinstance(h, bool) or int(h) != h or not 1 <= h <= pred_len:
            raise ValueError(f"horizons: each must be an integer in 1..{pred_len}, got {h!r}")
        if int(h) not in out:
            out.append(int(h))
    if not out:
        raise ValueError("horizons: must not be empty")
    return sorted(out)
