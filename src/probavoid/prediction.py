"""Path prediction of a moving obstacle — eq (1) and eq (7)–(14) of the paper.

Every function takes position histories shaped ``(..., T, 2)``, oldest first, with any
number of leading batch dimensions (obstacles, episodes, ...), and returns arrays with the
same leading dimensions.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from probavoid._checks import as_float_array, as_history, positive_int

__all__ = ["predict_mean", "movement_statistics", "masked_movement_statistics", "last_velocity"]

FloatArray = NDArray[np.float64]


def last_velocity(history: ArrayLike) -> FloatArray:
    """The last movement ``r_i - r_{i-1}`` per observation interval, shape ``(..., 2)``.

    A history of a single position has no movement: the obstacle is treated as static and
    the result is zero.
    """
    h = as_history(history)
    if h.shape[-2] < 2:
        return np.zeros(h.shape[:-2] + (2,))
    return h[..., -1, :] - h[..., -2, :]


def predict_mean(history: ArrayLike, horizon: int = 1) -> FloatArray:
    """Tangential (constant-velocity) prediction, eq (1): ``r_{i+1} = r_i + (r_i - r_{i-1})``.

    Over ``horizon`` steps the natural extension is ``r_i + h (r_i - r_{i-1})``.

    Parameters
    ----------
    history : (..., T, 2) positions, oldest first. With ``T = 1`` the obstacle is static.
    horizon : number of observation intervals ahead, ``h >= 1``.

    Returns
    -------
    (..., 2) predicted position ``mu`` (eq 5–6 use it as the centre ``(mu_x, mu_y)``).
    """
    if int(horizon) != horizon or horizon < 1:
        raise ValueError(f"horizon must be a positive integer, got {horizon!r}")
    h = as_history(history)
    return h[..., -1, :] + horizon * last_velocity(h)


def movement_statistics(history: ArrayLike, window: int = 5) -> tuple[FloatArray, FloatArray]:
    """Mean and population covariance of the last ``window`` movements, eq (7)–(14).

    The movements are ``Δr_k = r_k - r_{k-1}`` (eq 9–10) of the last ``window + 1``
    positions (fewer if the history is shorter). Their mean is eq (11)–(12); the variances
    ``sigma_x^2``, ``sigma_y^2`` (eq 7–8) and covariance ``sigma_xy`` (eq 14) use the
    population normalisation ``1/n``. With one movement or none the covariance is zero.

    Parameters
    ----------
    history : (..., T, 2) positions, oldest first.
    window : n, the number of movements used (``>= 1``).

    Returns
    -------
    mean : (..., 2) mean movement ``(Δr̄_x, Δr̄_y)``.
    cov : (..., 2, 2) ``[[sigma_x^2, sigma_xy], [sigma_xy, sigma_y^2]]``.
    """
    if int(window) != window or window < 1:
        raise ValueError(f"window must be a positive integer, got {window!r}")
    h = as_history(history)
    batch = h.shape[:-2]
    if h.shape[-2] < 2:
        return np.zeros(batch + (2,)), np.zeros(batch + (2, 2))
    recent = h[..., -(window + 1) :, :]
    moves = np.diff(recent, axis=-2)  # eq (9)-(10), (..., n, 2)
    n = moves.shape[-2]
    mean = moves.sum(axis=-2) / n  # eq (11)-(12)
    dev = moves - mean[..., None, :]
    cov = np.einsum("...ki,...kj->...ij", dev, dev) / n  # eq (7), (8), (14)
    return mean, cov


def masked_movement_statistics(
    history: ArrayLike, valid: ArrayLike, window: int = 5
) -> tuple[FloatArray, FloatArray]:
    """Eq (7)–(14) over the *valid* movements only: histories padded to a common length.

    A movement ``r_k - r_{k-1}`` counts when both its positions are valid; the statistics
    use the valid movements among the last ``window`` (those of the last ``window + 1``
    positions). When the valid positions of a row are a suffix — an obstacle seen since it
    last appeared, as the simulator hands them over — the numbers are exactly
    :func:`movement_statistics` of that suffix, bit for bit (the invalid movements enter
    the sums as exact zeros ahead of the valid ones).

    Parameters
    ----------
    history : (..., T, 2) positions, oldest first; invalid entries may hold anything.
    valid : (..., T) bool, which positions were observed.
    window : n, the number of movements used (``>= 1``).

    Returns
    -------
    mean : (..., 2), cov : (..., 2, 2) as :func:`movement_statistics`; zero for rows with
        fewer than one valid movement (with one, the covariance is zero).
    """
    window = positive_int(window, "window")
    h = as_float_array(history, "history")
    if h.ndim < 2 or h.shape[-1] != 2:
        raise ValueError(f"history: expected shape (..., T, 2), got {h.shape}")
    v = np.asarray(valid, dtype=bool)
    if v.shape != h.shape[:-1]:
        raise ValueError(f"valid: expected shape {h.shape[:-1]}, got {v.shape}")
    if not np.isfinite(h[v]).all():
        raise ValueError("history: contains NaN or infinite values where valid")
    return _masked_movement_statistics(h, v, window)


def _masked_movement_statistics(
    h: FloatArray, v: NDArray[np.bool_], window: int
) -> tuple[FloatArray, FloatArray]:
    """:func:`masked_movement_statistics` on validated arrays."""
    recent = h[..., -(window + 1) :, :]
    ok = v[..., -(window + 1) :]
    both = (ok[..., 1:] & ok[..., :-1])[..., None]
    moves = np.where(both, np.diff(recent, axis=-2), 0.0)  # eq (9)-(10)
    n = np.maximum(both.sum(axis=-2), 1)  # (..., 1)
    mean = moves.sum(axis=-2) / n  # eq (11)-(12)
    dev = np.where(both, moves - mean[..., None, :], 0.0)
    cov = np.einsum("...ki,...kj->...ij", dev, dev) / n[..., None]  # eq (7), (8), (14)
    return mean, cov
