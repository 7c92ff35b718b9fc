"""What a planner can tell of an obstacle from its observed positions alone.

Shared by the planners that look ahead (``predictive`` and ``sampled``): the worst-case
reach of an obstacle's next move, and the back-test that tells a walker whose moves
follow on from each other (eq (1) predicts it) from one whose moves look independent (the
mean of its past moves predicts it better).

:func:`looks_independent` works on ``(n, T, 2)`` stacks of histories of one length
(:func:`probavoid.planners.base.group_histories`), oldest position first;
:class:`ReachModel` on a list of them, compiled
(:func:`probavoid.planners._obstacles_jit.reach_discs`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from probavoid.planners.base import concat_histories

__all__ = ["ReachModel", "looks_independent"]

FloatArray = NDArray[np.float64]


def looks_independent(stacked: FloatArray, window: int) -> NDArray[np.bool_]:
    """``(n,)`` for histories ``(n, T >= 4, 2)``: whether each obstacle's moves look
    independent.

    Over its last ``window`` moves ``M_k``, eq (1) predicted ``M_k`` by ``M_{k-1}`` and the
    drift model by the mean of the moves before it; the obstacle looks independent when
    the drift model's mean squared error is the smaller.
    """
    moves = np.diff(stacked[:, -(window + 1) :], axis=1)  # (n, K, 2)
    k_moves = moves.shape[1]
    err_eq1 = np.square(moves[:, 1:] - moves[:, :-1]).sum(-1).mean(-1)
    csum = np.cumsum(moves, axis=1)[:, :-1]
    prev_mean = csum / np.arange(1, k_moves)[None, :, None]
    err_drift = np.square(moves[:, 1:] - prev_mean).sum(-1).mean(-1)
    return np.asarray(err_drift < err_eq1)


class ReachModel:
    """Where an obstacle's next move can take it, worst case: a disc.

    The disc is centred on the mean of the obstacle's last ``window`` moves and reaches
    as far as the farthest of them strayed from that mean, at least ``floor`` times its
    fastest observed move, all grown by ``1 + margin``. An obstacle seen once may walk
    ``unknown_speed`` m/s in any direction; one seen twice reaches as far as its one move.

    Parameters
    ----------
    window : moves the disc is estimated from.
    floor : least radius, as a fraction of the fastest move seen.
    margin : relative growth of the disc (and of the fastest move).
    unknown_speed : m/s an obstacle seen once may move at.
    min_speed : m/s the fastest move is taken to be at least (for the reach cap of the
        prediction regions; 0.15 and 0.6 plan the same on every suite as 0.3,
        ``studies/sensitivity.py``).
    """

    def __init__(
        self,
        window: int = 8,
        floor: float = 0.5,
        margin: float = 0.2,
        unknown_speed: float = 1.5,
        min_speed: float = 0.3,
    ) -> None:
        self.window = window
        self.floor = floor
        self.margin = margin
        self.unknown_speed = unknown_speed
        self.min_speed = min_speed

    def __call__(
        self, histories: list[FloatArray], dt: float
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Current positions ``(N, 2)``, the fastest observed move ``(N,)`` (metres, with
        ``min_speed`` and ``margin``), and the one-step reach disc: its offset from the
        position ``(N, 2)`` and its radius ``(N,)``, metres."""
        from probavoid.planners._obstacles_jit import reach_discs

        window, floor, unknown_step, min_step, grow = self.kernel_args(dt)
        pos, top, disc_c, disc_r = reach_discs(*concat_histories(histories), window, floor,
                                               unknown_step, min_step, grow)  # fmt: skip
        return pos, top, disc_c, disc_r

    def kernel_args(self, dt: float) -> tuple[int, float, float, float, float]:
        """The arguments after the histories of
        :func:`probavoid.planners._obstacles_jit.reach_discs` for steps of ``dt``: the
        window, the floor, an unknown obstacle's step before growth, the least step and
        the growth."""
        return (int(self.window), float(self.floor),
                self.unknown_speed * dt / (1.0 + self.margin), self.min_speed * dt,
                1.0 + self.margin)  # fmt: skip
