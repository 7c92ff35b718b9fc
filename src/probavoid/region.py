"""The prediction region — eq (2)–(6) of the paper — and its nearest point ``X_d``.

The region of an obstacle is the 2-D normal density of eq (2) centred on the predicted
position ``mu`` (eq 1) with the covariance of the obstacle's recent movements (eq 7–14).
As a set, the region is the Mahalanobis ellipse of radius ``k``::

    {p : (p - mu)^T Σ^{-1} (p - mu) <= k^2}   i.e.  f(p) >= f_max exp(-k^2 / 2),

(``D`` of eq 4 is half the squared Mahalanobis distance). A zero variance (uniform motion,
the paper's Fig. 9/13 case) or ``|rho| = 1`` (``P = 0`` in eq 3) makes it degenerate: a
segment, or the single point ``mu``. Every function here handles those cases without
dividing by zero.

All functions broadcast over leading batch dimensions: ``mean (..., 2)``, ``cov (..., 2, 2)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from probavoid._checks import as_cov, as_points, positive, positive_int
from probavoid.prediction import last_velocity, movement_statistics, predict_mean

__all__ = [
    "PredictionRegion",
    "predict_region",
    "pdf",
    "principal_axes",
    "nearest_point_on_ellipse",
    "mahalanobis_sq",
    "DegenerateRegionError",
    "MINOR_AXIS_RATIO",
    "POINT_AXIS",
]

FloatArray = NDArray[np.float64]

#: An eigenvalue below ``MINOR_AXIS_RATIO * largest`` is treated as zero (the ellipse is a
#: segment). Covariances of exactly collinear movements come out of floating-point
#: arithmetic with a minor eigenvalue of ~1e-17 relative; this absorbs that noise. The
#: resulting error in ``X_d`` is below ``1e-6`` of the major semi-axis.
MINOR_AXIS_RATIO = 1e-12
#: A semi-axis shorter than this (metres) is zero: the region is the point ``mu``.
POINT_AXIS = 1e-12
_NEWTON_MAX_ITER = 200
#: The density's normalisation ``2 pi sigma_x sigma_y sqrt(P)`` below which eq (2) would
#: overflow to infinity: such a region is treated as degenerate.
_MIN_NORMALISATION = 1e-300


class DegenerateRegionError(ValueError):
    """The density of eq (2) does not exist: a variance is zero or ``|rho| = 1``."""


def _batch_shape(names: tuple[str, ...], *shapes: tuple[int, ...]) -> tuple[int, ...]:
    """The broadcast of the batch shapes, or a ``ValueError`` naming the arguments."""
    try:
        return tuple(np.broadcast_shapes(*shapes))
    except ValueError:
        listed = ", ".join(f"{n} {sh}" for n, sh in zip(names, shapes, strict=True))
        raise ValueError(f"{', '.join(names)}: batch shapes do not broadcast ({listed})") from None


def pdf(points: ArrayLike, mean: ArrayLike, cov: ArrayLike) -> FloatArray:
    """The 2-D normal density of eq (2)–(6) at ``points``.

    ``f(x, y) = exp(-D) / (2 pi sigma_x sigma_y sqrt(P))`` with ``P = 1 - rho^2`` (eq 3),
    ``D`` of eq (4), ``X = x - mu_x``, ``Y = y - mu_y`` (eq 5–6).

    Parameters
    ----------
    points : (..., 2), broadcast against ``mean``.
    mean : (..., 2) ``(mu_x, mu_y)``.
    cov : (..., 2, 2) ``[[sigma_x^2, sigma_xy], [sigma_xy, sigma_y^2]]``.

    Returns
    -------
    (...) densities, finite and >= 0 (0 where the point is so far out that ``D``
    overflows).

    Raises
    ------
    DegenerateRegionError
        When any ``sigma_x``, ``sigma_y`` is zero or ``|rho| >= 1``: the density is singular
        there (all its mass on a segment or a point) and has no finite value to return. Also
        when the normalisation ``2 pi sigma_x sigma_y sqrt(P)`` is below 1e-300, where the
        density would be infinite in floating point.
    """
    p = as_points(points, "points")
    mu = as_points(mean, "mean")
    c = as_cov(cov)
    _batch_shape(("points", "mean", "cov"), p.shape[:-1], mu.shape[:-1], c.shape[:-2])
    sx2, sy2, sxy = c[..., 0, 0], c[..., 1, 1], c[..., 0, 1]
    sx, sy = np.sqrt(sx2), np.sqrt(sy2)
    if np.any(sx * sy <= 0):
        raise DegenerateRegionError(
            "pdf: a variance is zero (uniform motion), the density of eq (2) is singular"
        )
    rho = sxy / (sx * sy)  # eq (13)
    P = 1.0 - rho**2  # eq (3)
    if np.any(P <= 1e-15):
        raise DegenerateRegionError("pdf: |rho| = 1 (P = 0 in eq 3), the density is singular")
    norm = 2.0 * np.pi * sx * sy * np.sqrt(P)
    if np.any(norm < _MIN_NORMALISATION):
        raise DegenerateRegionError(
            "pdf: the region is too small for a finite density (2 pi sigma_x sigma_y sqrt(P) "
            f"< {_MIN_NORMALISATION:g})"
        )
    X = p[..., 0] - mu[..., 0]  # eq (5)
    Y = p[..., 1] - mu[..., 1]  # eq (6)
    with np.errstate(over="ignore", invalid="ignore"):
        D = (X**2 / sx2 + Y**2 / sy2 - 2.0 * rho * X * Y / (sx * sy)) / (2.0 * P)  # eq (4)
    # NaN here is inf - inf from overflowing squares: the point is astronomically far out
    # (D > 1e290 whenever a term overflows, since P > 1e-15), so its density is 0.
    D = np.where(np.isnan(D), np.inf, D)
    return np.asarray(np.exp(-D) / norm, dtype=np.float64)  # eq (2)


def principal_axes(cov: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Eigen-decomposition of 2x2 covariances in closed form.

    Returns
    -------
    lam_major, lam_minor : (...,) eigenvalues, ``lam_major >= lam_minor >= 0``; a minor
        eigenvalue below ``MINOR_AXIS_RATIO * lam_major`` is returned as exactly 0.
    major : (..., 2) unit eigenvector of ``lam_major`` (the minor one is its left normal).
    """
    c = np.asarray(cov, dtype=np.float64)
    a, b, d = c[..., 0, 0], c[..., 0, 1], c[..., 1, 1]
    half_tr = 0.5 * (a + d)
    half_diff = 0.5 * (a - d)
    rad = np.hypot(half_diff, b)
    lam1 = np.maximum(half_tr + rad, 0.0)
    det = a * d - b * b
    # det / lam1 avoids the cancellation of half_tr - rad for thin ellipses.
    safe = np.where(lam1 > 0, lam1, 1.0)
    lam2 = np.where(lam1 > 0, np.maximum(det, 0.0) / safe, 0.0)
    lam2 = np.where(lam2 <= MINOR_AXIS_RATIO * lam1, 0.0, np.minimum(lam2, lam1))
    # The eigenvector without trigonometry: (lam1 - d, b) or (b, lam1 - a), divided by
    # rad, whichever has the component 1 + |a - d| / (2 rad) >= 1 (no cancellation, no
    # overflow); the sign makes its x component >= 0. rad = 0 (isotropic) gives (1, 0).
    r = np.where(rad > 0, rad, 1.0)
    p, q = half_diff / r, b / r
    vx = np.where(half_diff >= 0, 1.0 + p, q)
    vy = np.where(half_diff >= 0, q, 1.0 - p)
    sign = np.where(vx < 0, -1.0, 1.0)
    norm = np.sqrt(vx * vx + vy * vy)  # 1 <= norm <= sqrt(5): no overflow, no underflow
    major = np.stack([sign * vx / norm, sign * vy / norm], axis=-1)
    return lam1, lam2, major


def _local_frame(
    x: FloatArray, mean: FloatArray, major: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Coordinates of ``x`` along the major and minor axes, centred on ``mean``."""
    rel = x - mean
    u = rel[..., 0] * major[..., 0] + rel[..., 1] * major[..., 1]
    w = -rel[..., 0] * major[..., 1] + rel[..., 1] * major[..., 0]
    return u, w


def _to_world(u: FloatArray, w: FloatArray, mean: FloatArray, major: FloatArray) -> FloatArray:
    wx = u * major[..., 0] - w * major[..., 1]
    wy = u * major[..., 1] + w * major[..., 0]
    return mean + np.stack([wx, wy], axis=-1)


def mahalanobis_sq(points: ArrayLike, mean: ArrayLike, cov: ArrayLike) -> FloatArray:
    """Squared Mahalanobis distance ``(p - mu)^T Σ^{-1} (p - mu)`` (``= 2 D`` of eq 4).

    For a degenerate region the distance is infinite off its support and finite on it
    (the pseudo-inverse along the non-zero axes), never NaN.
    """
    p = as_points(points, "points")
    mu = as_points(mean, "mean")
    c = as_cov(cov)
    _batch_shape(("points", "mean", "cov"), p.shape[:-1], mu.shape[:-1], c.shape[:-2])
    lam1, lam2, major = principal_axes(c)
    u, w = _local_frame(p, mu, major)
    tol = POINT_AXIS * (1.0 + np.abs(u) + np.abs(w))
    with np.errstate(divide="ignore", invalid="ignore"):
        m_u = np.where(lam1 > 0, u**2 / np.where(lam1 > 0, lam1, 1.0), np.where(
            np.abs(u) <= tol, 0.0, np.inf))
        m_w = np.where(lam2 > 0, w**2 / np.where(lam2 > 0, lam2, 1.0), np.where(
            np.abs(w) <= tol, 0.0, np.inf))
    return np.asarray(m_u + m_w, dtype=np.float64)


def nearest_point_on_ellipse(
    x: ArrayLike, mean: ArrayLike, cov: ArrayLike, k: float = 2.0
) -> FloatArray:
    """``X_d``: the point of the filled ellipse ``{(p-mu)^T Σ^-1 (p-mu) <= k^2}`` nearest ``x``.

    A true closest-point solve (Eberly, "Distance from a point to an ellipse"): in the
    ellipse's principal frame the closest boundary point is ``e_i^2 y_i / (t + e_i^2)``
    where ``t`` is the root of a convex, decreasing secular function, found by Newton's
    method started left of the root (so it converges monotonically and never overshoots).
    A point inside the region is its own nearest point. Degenerate regions: a segment
    (one zero semi-axis) gives the nearest point of the segment, a point gives ``mu``.

    Parameters
    ----------
    x : (..., 2) query points (the robot), broadcast against ``mean``.
    mean : (..., 2) centres ``mu``.
    cov : (..., 2, 2) covariances.
    k : Mahalanobis radius of the region.

    Returns
    -------
    (..., 2) nearest points.
    """
    k = positive(k, "k", allow_zero=True)
    xq = as_points(x, "x")
    mu = as_points(mean, "mean")
    c = as_cov(cov)
    _batch_shape(("x", "mean", "cov"), xq.shape[:-1], mu.shape[:-1], c.shape[:-2])
    return _nearest_point(xq, mu, c, k)


def _nearest_point(xq: FloatArray, mu: FloatArray, c: FloatArray, k: float) -> FloatArray:
    """:func:`nearest_point_on_ellipse` on validated arrays (the numpy path of
    :mod:`probavoid.kernel`; its compiled twin is ``probavoid._jit.nearest``)."""
    lam1, lam2, major = principal_axes(c)
    shape = np.broadcast_shapes(xq.shape, mu.shape, major.shape)
    xq, mu, major = (np.broadcast_to(v, shape) for v in (xq, mu, major))
    lam1 = np.broadcast_to(lam1, shape[:-1])
    lam2 = np.broadcast_to(lam2, shape[:-1])
    e0 = k * np.sqrt(lam1)
    e1 = k * np.sqrt(lam2)
    u, w = _local_frame(xq, mu, major)
    su, sw = np.sign(u), np.sign(w)
    y0, y1 = np.abs(u), np.abs(w)

    is_point = e0 <= POINT_AXIS
    is_segment = ~is_point & (e1 <= 0)
    general = ~is_point & ~is_segment

    # Segment along the major axis: clamp.
    x0 = np.where(is_segment, np.minimum(y0, e0), 0.0)
    x1 = np.zeros(shape[:-1])
    inside = np.zeros(shape[:-1], dtype=bool)

    if np.any(general):
        g0 = np.where(general, e0, 1.0)
        g1 = np.where(general, e1, 1.0)
        z0, z1 = y0 / g0, y1 / g1
        outside = general & (z0 * z0 + z1 * z1 > 1.0)
        r0 = (g0 / g1) ** 2
        a = r0 * z0
        # Start left of the root: at s = r0 (z0 - 1) or s = z1 - 1 one term of G equals 1,
        # so G >= 0 there (and G(0) > 0 outside).
        s = np.maximum(np.maximum(r0 * (z0 - 1.0), z1 - 1.0), 0.0)
        active = outside.copy()
        for _ in range(_NEWTON_MAX_ITER):
            if not np.any(active):
                break
            # Two reciprocals instead of four divisions (the compiled twin does the same).
            inv0 = 1.0 / (s + r0)
            inv1 = 1.0 / (s + 1.0)
            q0 = a * inv0
            q1 = z1 * inv1
            G = q0 * q0 + q1 * q1 - 1.0
            dG = -2.0 * (q0 * q0 * inv0 + q1 * q1 * inv1)
            step = np.where(active, -G / np.where(dG < 0, dG, -1.0), 0.0)
            s_new = np.maximum(s + step, 0.0)
            active = active & (np.abs(s_new - s) > 1e-15 * np.maximum(s_new, 1.0))
            s = s_new
        gx0 = r0 * y0 / (s + r0)
        gx1 = y1 / (s + 1.0)
        x0 = np.where(general, gx0, x0)
        x1 = np.where(general, gx1, x1)
        inside = general & ~outside

    out = _to_world(su * x0, sw * x1, mu, major)
    out = np.where(is_point[..., None], mu, out)
    # A point inside the region is its own nearest point, exactly (no round trip).
    return np.where(inside[..., None], xq, out)


@dataclass(frozen=True)
class PredictionRegion:
    """An obstacle's prediction region: eq (2) density and its k-sigma ellipse.

    Attributes
    ----------
    mean : (..., 2) predicted position ``mu`` (eq 1), metres.
    cov : (..., 2, 2) covariance of the movements (eq 7–14), square metres.
    k : Mahalanobis radius of the region (``k = 2`` holds ``1 - e^{-2}`` = 86.5 % of the mass).
    velocity : (..., 2) the obstacle's last movement per interval; used only to choose a
        deterministic push direction when the robot sits exactly on ``mu``.
    """

    mean: FloatArray
    cov: FloatArray
    k: float = 2.0
    velocity: FloatArray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "mean", as_points(self.mean, "mean"))
        object.__setattr__(self, "cov", as_cov(self.cov))
        object.__setattr__(self, "k", positive(self.k, "k", allow_zero=True))
        if self.cov.shape[:-2] != self.mean.shape[:-1]:
            raise ValueError(
                f"cov: batch shape {self.cov.shape[:-2]} does not match mean {self.mean.shape[:-1]}"
            )
        if self.velocity is not None:
            vel = as_points(self.velocity, "velocity")
            if _batch_shape(("velocity", "mean"), vel.shape, self.mean.shape) != self.mean.shape:
                raise ValueError(
                    f"velocity: shape {vel.shape} does not broadcast to mean {self.mean.shape}"
                )
            object.__setattr__(self, "velocity", np.broadcast_to(vel, self.mean.shape).copy())

    @property
    def batch_shape(self) -> tuple[int, ...]:
        return tuple(self.mean.shape[:-1])

    def pdf(self, points: ArrayLike) -> FloatArray:
        """Eq (2) at ``points (..., 2)``; see :func:`pdf` for the degenerate cases."""
        return pdf(points, self.mean, self.cov)

    def mahalanobis_sq(self, points: ArrayLike) -> FloatArray:
        return mahalanobis_sq(points, self.mean, self.cov)

    def contains(self, points: ArrayLike) -> NDArray[np.bool_]:
        """Whether ``points`` lie inside the k-sigma ellipse (boundary included)."""
        return np.asarray(self.mahalanobis_sq(points) <= self.k**2 * (1.0 + 1e-12))

    def nearest_point(self, x: ArrayLike) -> FloatArray:
        """``X_d`` of eq (16)–(18): the point of the region nearest ``x`` (``x`` if inside)."""
        return nearest_point_on_ellipse(x, self.mean, self.cov, self.k)

    def semi_axes(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Semi-axes ``(a, b)`` in metres and the major axis angle in radians."""
        lam1, lam2, major = principal_axes(self.cov)
        angle = np.arctan2(major[..., 1], major[..., 0])
        return self.k * np.sqrt(lam1), self.k * np.sqrt(lam2), angle

    def boundary(self, n: int = 100) -> FloatArray:
        """``(..., n, 2)`` points on the region's boundary, for drawing."""
        a, b, ang = self.semi_axes()
        t = np.linspace(0.0, 2.0 * np.pi, n)
        ca, sa = np.cos(ang)[..., None], np.sin(ang)[..., None]
        px = a[..., None] * np.cos(t)
        py = b[..., None] * np.sin(t)
        bx = self.mean[..., 0:1] + ca * px - sa * py
        by = self.mean[..., 1:2] + sa * px + ca * py
        return np.stack([bx, by], axis=-1)

    def __getitem__(self, index: int | slice | tuple[int, ...]) -> PredictionRegion:
        vel = None if self.velocity is None else self.velocity[index]
        return PredictionRegion(self.mean[index], self.cov[index], self.k, vel)


def predict_region(
    history: ArrayLike, window: int = 5, k: float = 2.0, horizon: int = 1
) -> PredictionRegion:
    """The paper's prediction region from a position history.

    Centre: eq (1), extended ``h`` steps ahead as ``r_i + h (r_i - r_{i-1})``.
    Covariance: eq (7)–(14) over the last ``window`` movements, scaled by ``h`` for a
    horizon of ``h`` steps (independent per-step deviations add up linearly; this is the
    paper's model carried forward, not a calibrated one).

    Parameters
    ----------
    history : (..., T, 2) positions, oldest first. ``T = 1`` is a static obstacle (region
        = the point itself); ``T = 2`` has one movement and zero variance.
    window : n, movements in the statistics (SPEC default 5).
    k : Mahalanobis radius (SPEC default 2).
    horizon : h, steps ahead (default 1, the paper's case).

    Raises
    ------
    ValueError
        Naming the argument: a history that is not ``(..., T, 2)`` with ``T >= 1`` or holds
        NaN/inf, a ``window`` or ``horizon`` that is not a positive integer, a negative or
        non-finite ``k``.
    """
    window = positive_int(window, "window")
    horizon = positive_int(horizon, "horizon")
    k = positive(k, "k", allow_zero=True)
    _, cov = movement_statistics(history, window)
    mean = predict_mean(history, horizon)
    return PredictionRegion(mean, horizon * cov, k, last_velocity(history))
