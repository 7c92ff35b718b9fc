"""Swept collision check: the minimum distance of two discs over a whole step.

Both bodies move linearly inside the interval, so their relative position is
``p(t) = p0 + t (p1 - p0)`` for ``t in [0, 1]`` and the minimum of ``|p(t)|`` has a closed
form. Checking only the sample times would miss two discs that pass through each other
between samples.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["swept_min_distance"]


def swept_min_distance(
    a0: ArrayLike, a1: ArrayLike, b0: ArrayLike, b1: ArrayLike
) -> NDArray[np.float64]:
    """Minimum centre distance between ``a`` moving ``a0 -> a1`` and ``b`` moving ``b0 -> b1``.

    All arguments ``(..., 2)`` and broadcast; returns ``(...)``.
    """
    p0 = np.asarray(a0, dtype=np.float64) - np.asarray(b0, dtype=np.float64)
    p1 = np.asarray(a1, dtype=np.float64) - np.asarray(b1, dtype=np.float64)
    dp = p1 - p0
    den = np.einsum("...i,...i->...", dp, dp)
    num = -np.einsum("...i,...i->...", p0, dp)
    t = np.clip(np.divide(num, den, out=np.zeros_like(den), where=den > 0), 0.0, 1.0)
    closest = p0 + t[..., None] * dp
    return np.asarray(np.linalg.norm(closest, axis=-1), dtype=np.float64)
