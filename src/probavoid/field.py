"""Khatib's potential field — eq (15)–(21) of the paper, Table I defaults.

Shapes: the robot ``x`` and ``goal`` are ``(..., 2)``; the regions of the obstacles are
batched ``(..., N)`` (mean ``(..., N, 2)``), with an optional boolean ``mask (..., N)`` that
marks the obstacles present. Every function is finite for every finite input.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from probavoid._backend import backend, jit
from probavoid._checks import as_points, positive
from probavoid.region import PredictionRegion, _nearest_point

__all__ = ["PotentialField", "attraction", "repulsion"]

FloatArray = NDArray[np.float64]
Repulsion = Literal["paper", "gradient"]
Regions = PredictionRegion | Sequence[PredictionRegion] | None


def as_region_batch(regions: Regions) -> PredictionRegion | None:
    """One batched region ``(..., N)`` from a batched region, a single one, or a list.

    A list of regions with different ``k`` is stacked with ``k = 1`` and each covariance
    scaled by its ``k^2``: the same ellipses, which is all the field uses.
    """
    if regions is None:
        return None
    if isinstance(regions, PredictionRegion):
        if regions.mean.ndim == 1:
            vel = None if regions.velocity is None else regions.velocity[None]
            return PredictionRegion(regions.mean[None], regions.cov[None], regions.k, vel)
        return regions
    items = list(regions)
    if not items:
        return None
    for i, r in enumerate(items):
        if not isinstance(r, PredictionRegion) or r.mean.ndim != 1:
            raise ValueError(f"regions[{i}]: expected a single PredictionRegion")
    ks = {r.k for r in items}
    k = items[0].k if len(ks) == 1 else 1.0
    scale = [1.0 if len(ks) == 1 else r.k**2 for r in items]
    vel = np.stack([np.zeros(2) if r.velocity is None else r.velocity for r in items])
    return PredictionRegion(
        np.stack([r.mean for r in items]),
        np.stack([c * r.cov for c, r in zip(scale, items, strict=True)]),
        k,
        vel,
    )


def _check_batch(
    x: FloatArray, goal: FloatArray, regions: PredictionRegion | None, mask: ArrayLike | None
) -> None:
    """Shapes: ``x``, ``goal`` (..., 2) broadcast; ``regions`` (..., N) and ``mask`` (..., N)
    broadcast against the robot's batch. A ``ValueError`` names the argument that does not."""
    try:
        batch = np.broadcast_shapes(x.shape[:-1], goal.shape[:-1])
    except ValueError:
        raise ValueError(
            f"goal: shape {goal.shape} does not broadcast against x {x.shape}"
        ) from None
    if regions is None:
        return
    n_batch = regions.mean.shape[:-1]  # (..., N)
    try:
        np.broadcast_shapes(batch, n_batch[:-1])
    except ValueError:
        raise ValueError(
            f"regions: batch shape {n_batch} (..., N) does not broadcast against x {x.shape}"
        ) from None
    if mask is not None:
        m = np.shape(mask)
        try:
            ok = np.broadcast_shapes(m, n_batch) == n_batch
        except ValueError:
            ok = False
        if not ok:
            raise ValueError(f"mask: shape {m} does not broadcast to the regions' {n_batch}")


def attraction(x: ArrayLike, goal: ArrayLike, c1: float) -> FloatArray:
    """Eq (17): ``F_attract = -grad U_attract = -C1 (X - X_goal)`` (eq 15)."""
    return -c1 * (as_points(x, "x") - as_points(goal, "goal"))


def _perp(v: FloatArray) -> FloatArray:
    """``v`` rotated by +90 degrees."""
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


def _unit(v: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``v / |v|`` and ``|v|``; exactly unit length for every non-zero finite ``v``.

    Scaled by the larger component first: a tiny force (``|F| ~ 1e-169``, or subnormal)
    must neither underflow to "``|F| = 0``" nor lose the unit length, a huge one must not
    overflow.
    """
    m = np.max(np.abs(v), axis=-1)
    safe_m = np.where(m > 0, m, 1.0)
    scaled = v / safe_m[..., None]
    n_scaled = np.hypot(scaled[..., 0], scaled[..., 1])
    safe = np.where(m > 0, n_scaled, 1.0)
    return scaled / safe[..., None], m * n_scaled


def repulsion(
    x: ArrayLike,
    xd: ArrayLike,
    c2: float,
    p0: float,
    *,
    mode: Repulsion = "paper",
    d_min: float = 1e-3,
    centre: ArrayLike | None = None,
    fallback: ArrayLike | None = None,
) -> FloatArray:
    """Eq (18): the repulsion of one region with nearest point ``X_d``.

    As printed (``mode="paper"``)::

        F_rep = C2 (1/d - 1/p0) (X - X_d) / d^2        for d = |X - X_d| <= p0, else 0,

    while the exact negative gradient of eq (16) (``mode="gradient"``) has ``d^3``.

    Degenerate cases (SPEC §1): ``d`` is clamped at ``d_min``. When the robot is inside the
    region (``X_d = X``) the push points from the region's ``centre`` (mu) to the robot;
    when it sits exactly on ``mu`` it points along ``fallback`` (the caller passes the
    normal of the obstacle's velocity), and along +x if that is zero too.

    Shapes: ``x``, ``xd``, ``centre``, ``fallback`` broadcast, ``(..., 2)``.
    """
    xq = as_points(x, "x")
    xd_ = as_points(xd, "xd")
    c = None if centre is None else as_points(centre, "centre")
    fb = None if fallback is None else as_points(fallback, "fallback")
    return _repulsion(xq, xd_, c2, p0, mode, d_min, c, fb)


def _repulsion(
    xq: FloatArray,
    xd: FloatArray,
    c2: float,
    p0: float,
    mode: Repulsion,
    d_min: float,
    centre: FloatArray | None,
    fallback: FloatArray | None,
) -> FloatArray:
    """:func:`repulsion` on validated arrays."""
    diff = xq - xd
    direction, d = _unit(diff)
    if centre is not None:
        from_centre, dc = _unit(xq - centre)
        direction = np.where((d > 0)[..., None], direction, from_centre)
        d_known = (d > 0) | (dc > 0)
    else:
        d_known = d > 0
    if fallback is None:
        fb = np.zeros_like(direction)
    else:
        fb, _ = _unit(np.broadcast_to(fallback, direction.shape))
    fb = np.where((np.linalg.norm(fb, axis=-1) > 0)[..., None], fb, np.array([1.0, 0.0]))
    direction = np.where(d_known[..., None], direction, fb)
    de = np.maximum(d, d_min)
    power = 1.0 if mode == "paper" else 2.0
    mag = np.where(d <= p0, c2 * (1.0 / de - 1.0 / p0) / de**power, 0.0)
    return np.asarray(mag[..., None] * direction, dtype=np.float64)


@dataclass(frozen=True)
class PotentialField:
    """The potential field of eq (15)–(21) with the paper's Table I defaults.

    Attributes
    ----------
    c1 : attraction gain ``C1`` of eq (15), 1/step (Table I: 0.010).
    c2 : repulsion gain ``C2`` of eq (16) (Table I: 3.5e-3).
    p0 : influence distance ``p0`` of eq (16), metres (Table I: 1.0).
    v : velocity parameter of eq (21); metres per observation interval ``dt``, i.e. m/s
        (Table I: 0.50 — 0.5 m per step with the paper suite's ``dt = 1 s``).
    repulsion : ``"paper"`` (eq 18 as printed, ``d^2``) or ``"gradient"`` (exact, ``d^3``).
    d_min : metres; the distance in eq (18) is clamped at this value (robot inside a region).
    """

    c1: float = 0.010
    c2: float = 3.5e-3
    p0: float = 1.0
    v: float = 0.50
    repulsion: Repulsion = "paper"
    d_min: float = 1e-3

    def __post_init__(self) -> None:
        for name in ("c1", "c2", "p0", "v", "d_min"):
            positive(getattr(self, name), name, allow_zero=name in ("c1", "c2"))
        if self.repulsion not in ("paper", "gradient"):
            raise ValueError(f"repulsion: must be 'paper' or 'gradient', got {self.repulsion!r}")

    def repulsions(
        self,
        x: ArrayLike,
        goal: ArrayLike,
        regions: Regions,
        mask: ArrayLike | None = None,
    ) -> FloatArray:
        """Eq (18) for every obstacle: ``(..., N, 2)`` (zero where ``mask`` is False)."""
        regions = as_region_batch(regions)
        xq = as_points(x, "x")
        if regions is None:
            return np.zeros(xq.shape[:-1] + (0, 2))
        g = as_points(goal, "goal")
        _check_batch(xq, g, regions, mask)
        return self._repulsions(xq, g, regions, mask)

    def _repulsions(
        self, xq: FloatArray, g: FloatArray, regions: PredictionRegion, mask: ArrayLike | None
    ) -> FloatArray:
        """:meth:`repulsions` on validated arguments."""
        return _repulsions(
            xq, g, regions.mean, regions.cov, regions.k, regions.velocity, mask,
            self.c2, self.p0, self.repulsion, self.d_min,
        )

    def force(
        self,
        x: ArrayLike,
        goal: ArrayLike,
        regions: Regions,
        mask: ArrayLike | None = None,
    ) -> FloatArray:
        """Eq (19): ``F = F_attract + sum F_rep`` over the obstacles, ``(..., 2)``.

        ``regions``: one batched :class:`PredictionRegion` ``(..., N)``, a single region, a
        list of single regions, or ``None`` (no obstacles).
        """
        xq, g = as_points(x, "x"), as_points(goal, "goal")
        regions = as_region_batch(regions)
        _check_batch(xq, g, regions, mask)
        return self._force(xq, g, regions, mask)

    def _force(
        self, xq: FloatArray, g: FloatArray, regions: PredictionRegion | None,
        mask: ArrayLike | None,
    ) -> FloatArray:
        """:meth:`force` on validated arguments (compiled when the backend is numba: the
        same numbers, :mod:`probavoid._jit`)."""
        if regions is not None and regions.mean.shape[-2] > 0 and backend() == "numba":
            return self._force_compiled(xq, g, regions, mask)
        f = -self.c1 * (xq - g)  # eq (17)
        if regions is not None and regions.mean.shape[-2] > 0:
            f = f + self._repulsions(xq, g, regions, mask).sum(axis=-2)  # eq (19)
        return f

    def _force_compiled(
        self, xq: FloatArray, g: FloatArray, regions: PredictionRegion, mask: ArrayLike | None
    ) -> FloatArray:
        n = regions.mean.shape[-2]
        batch = np.broadcast_shapes(xq.shape[:-1], g.shape[:-1], regions.mean.shape[:-2])

        def rows(a: ArrayLike, tail: tuple[int, ...], dtype: type = np.float64) -> NDArray[Any]:
            arr: NDArray[Any] = np.asarray(a, dtype=dtype)
            if arr.shape != batch + tail:
                arr = np.broadcast_to(arr, batch + tail)
            return np.ascontiguousarray(arr).reshape((-1,) + tail)

        vel = np.zeros(2) if regions.velocity is None else regions.velocity
        out = np.empty((int(np.prod(batch, dtype=np.int64)), 2))
        params = np.array([self.c1, self.c2, self.p0, self.d_min,
                           float(self.repulsion == "gradient"), 0.0, 0.0, 0.0])
        jit().field_force(
            rows(xq, (2,)), rows(g, (2,)), rows(regions.mean, (n, 2)),
            rows(regions.cov, (n, 2, 2)), rows(vel, (n, 2)),
            rows(True if mask is None else mask, (n,), bool), float(regions.k), params, out,
        )
        return out.reshape(batch + (2,))

    def step(
        self,
        x: ArrayLike,
        goal: ArrayLike,
        regions: Regions,
        dt: float = 1.0,
        mask: ArrayLike | None = None,
    ) -> FloatArray:
        """Eq (20)–(21): ``X_{i+1} = X_i + v dt F / |F|``.

        Within ``v dt`` of the goal the robot steps onto it (also when it is already there).
        With ``|F| = 0`` it stays (this counts towards stuck detection in the simulator).
        Otherwise the step is exactly ``v dt`` long. The result is finite for every finite
        input; wrong shapes or NaN/inf are a ``ValueError`` naming the argument.
        """
        dt = positive(dt, "dt")
        xq = as_points(x, "x")
        g = as_points(goal, "goal")
        batch = as_region_batch(regions)
        _check_batch(xq, g, batch, mask)
        return _step(xq, g, self._force(xq, g, batch, mask), self.v * dt)


def _step(xq: FloatArray, g: FloatArray, f: FloatArray, reach: ArrayLike) -> FloatArray:
    """Eq (20)-(21) on validated arrays: ``xq + reach F / |F|``, onto the goal within
    ``reach`` (``(...)``, broadcast against the robots), staying where ``|F| = 0``
    (compiled when the backend is numba: the same numbers)."""
    if backend() == "numba":
        shape = np.broadcast_shapes(xq.shape, g.shape, f.shape)

        def rows(a: ArrayLike, s: tuple[int, ...]) -> FloatArray:
            arr = np.asarray(a, dtype=np.float64)
            if arr.shape != s:
                arr = np.broadcast_to(arr, s)
            return np.ascontiguousarray(arr).reshape((-1,) + s[len(shape) - 1 :])

        out = np.empty(shape)
        jit().step_rows(rows(xq, shape), rows(g, shape), rows(f, shape),
                        rows(reach, shape[:-1]), out.reshape(-1, 2))
        return out
    r = np.asarray(reach, dtype=np.float64)[..., None]
    f0, norm = _unit(f)  # eq (20)
    nxt = np.where((norm > 0)[..., None], xq + r * f0, xq)  # eq (21)
    at_goal = np.linalg.norm(g - xq, axis=-1, keepdims=True) <= r
    return np.where(at_goal, np.broadcast_to(g, nxt.shape), nxt)


def _repulsions(
    xq: FloatArray,
    g: FloatArray,
    mean: FloatArray,
    cov: FloatArray,
    k: float,
    velocity: FloatArray | None,
    mask: ArrayLike | None,
    c2: float,
    p0: float,
    mode: Repulsion,
    d_min: float,
) -> FloatArray:
    """Eq (18) of every region ``(..., N)`` for robots ``xq (..., 2)``, on validated
    arrays: ``(..., N, 2)``, zero where ``mask`` is False. The numpy path of
    :mod:`probavoid.kernel` (its compiled twin: ``probavoid._jit``)."""
    xo = xq[..., None, :]
    xd = _nearest_point(xo, mean, cov, k)
    fallback = np.zeros_like(mean) if velocity is None else _perp(velocity)
    # Obstacle standing still on the robot: push across the goal direction instead.
    to_goal = g[..., None, :] - xo
    fallback = np.where(
        (np.linalg.norm(fallback, axis=-1) > 0)[..., None], fallback, _perp(to_goal)
    )
    f = _repulsion(xo, xd, c2, p0, mode, d_min, mean, fallback)
    if mask is not None:
        f = np.where(np.asarray(mask, dtype=bool)[..., None], f, 0.0)
    return f
