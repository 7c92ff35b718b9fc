"""``predictive``: a size-aware, look-ahead potential field over calibrated prediction regions.

The paper's own future work (section IV.C and 4), built in: the robot's and obstacles'
sizes, obstacles predicted several steps ahead, prediction regions that hold the true
position at their nominal rate, several obstacles, and the classic potential-field
failures (local minima, oscillation) detected and escaped — or reported as ``stuck``.

The field
---------
Each step the planner scores a fan of candidate steps ``delta_c`` (``headings`` directions
× the speed fractions ``speeds``, plus standing still and, within reach, the goal itself)
and takes the one of least potential::

    J(c) = U_att(c) + gain * sum_i U_i(c) + smooth * |delta_c - delta_prev| / (v dt)
           + VIOLATION * [step c enters an obstacle's safety region]

- ``U_att``: eq (15)'s attraction on the step: ``|delta_c - delta_pref| / (v dt)`` in
  ``[0, 2]``, ``delta_pref`` a full step at the goal (the goal itself within reach).
- ``U_i``: the repulsion of obstacle ``i``. Its region at horizon ``h = 1..H``
  (``H = ceil(horizon_s / dt)``) is the calibrated k-sigma ellipse of
  :mod:`probavoid.calibration` centred on eq (1)'s ``r_i + h (r_i - r_{i-1})``, *inflated by
  both radii* (and ``margin``): the outer ellipse of the Minkowski sum of the ellipse and the
  disc of radius ``R = r_robot + r_obstacle + margin``. The robot is assumed to keep the
  candidate velocity (a velocity-obstacle look-ahead), so at horizon ``h`` it is at
  ``x + h delta_c`` with clearance ``d_ih`` (metres, radial, negative inside) to that
  inflated region. ``U_i = max_h w_h phi(d_ih)``: the most urgent conflict with that
  obstacle, weighted by how soon, ``w_h = exp(-(h - 1) dt / tau)``.
- ``phi`` is *bounded*: ``(1 - d / influence)^2`` for ``0 <= d < influence``, ``0`` beyond,
  and ``1 + min(-d, R) / R <= 2`` inside, so no input gives NaN or an infinite force, and a
  sum over many obstacles is a sum of numbers in ``[0, 2]``: it grows with the crowd but
  never cancels (force vectors of eq 19 can cancel to ``|F| = 0`` — the field "collapses").
  Scoring the candidate steps instead of following the gradient is what keeps the field
  usable there.
- the safety check: over the first step (sub-sampled at ``substeps`` instants, so a crossing
  between samples is not missed) the candidate must stay outside every obstacle's region at
  ``k_safe`` sigma, inflated by ``R``; if no candidate can, the least-violating one is taken.
- speed modulation: candidates shorter than ``v dt`` (down to standing still) let the robot
  slow down or wait for a crossing obstacle to pass, which is what keeps the path short.

Local minima and oscillation
----------------------------
Progress is the best distance to the goal so far improving by ``progress_m``. Without
progress for ``detect_s`` seconds, or when the robot oscillates (over the last ``detect_s``
its net displacement is below ``oscillation_ratio`` of the path it drove), the planner
*escapes*: for ``escape_s`` seconds its attraction points ``escape_deg`` to one side of the
goal direction — the side whose direction is freer (lower repulsion), deterministically —
the way out of a symmetric head-on encounter or a goal beside an obstacle. Without progress
for ``stuck_s`` seconds despite that, the planner declares itself ``stuck``
(:attr:`PredictivePlanner.status`): it stops moving towards the goal and only steps away from
danger (a control loop should re-plan; the simulator ends such an episode as ``stuck``).

Every ingredient can be switched off for the ablation (``inflate``, ``lookahead``,
``time_weight``, ``calibrated``, ``bounded``, ``escape``, ``speed_modulation``, ``safety``).

Shapes: everything is vectorised over candidates ``C``, obstacles ``N`` and horizons ``H``
(batch dimensions first), so a batch engine can reuse :func:`inflated_shape`,
:func:`radial_clearance` and :func:`bounded_repulsion`.
"""

from __future__ import annotations

import math
from typing import ClassVar, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from probavoid._checks import positive
from probavoid.calibration import CalibratedModel, calibrated_covariance
from probavoid.planners.base import EpisodeInfo, Planner, group_histories, register_planner
from probavoid.prediction import movement_statistics
from probavoid.region import principal_axes

__all__ = [
    "PredictivePlanner",
    "inflated_shape",
    "radial_clearance",
    "bounded_repulsion",
    "Status",
]

FloatArray = NDArray[np.float64]
Status = Literal["ok", "escaping", "stuck"]

#: Added to every covariance (m^2): keeps the region's shape matrix invertible when the
#: paper's region is degenerate and the radii are switched off.
_EPS_COV = 1e-8
#: Cost of a candidate step that enters a safety region; any such step loses to any safe one.
_VIOLATION = 1e3


def inflated_shape(cov: ArrayLike, k: float, radius: ArrayLike) -> FloatArray:
    """Shape matrix ``Q`` of an ellipse containing the k-sigma region grown by ``radius``.

    The Minkowski sum of the ellipse ``{p: p^T (k^2 Σ)^-1 p <= 1}`` and a disc of radius
    ``R`` is not an ellipse; the outer ellipses ``(1 + 1/s) k^2 Σ + (1 + s) R^2 I`` (``s >
    0``) all contain it. ``s = a / R`` with ``a = k sqrt(tr Σ / 2)`` is exact for a circle
    (radius ``a + R``) and tight for the others::

        Q = k^2 Σ + R^2 I + (R / a) k^2 Σ + a R I        (the third term is 0 for a = 0)

    Parameters
    ----------
    cov : (..., 2, 2) covariances ``Σ``, m^2.
    k : Mahalanobis radius.
    radius : (...) or scalar ``R``, metres (``R = 0``: the ellipse itself).

    Returns
    -------
    (..., 2, 2) positive-definite ``Q`` (``_EPS_COV`` is added to the diagonal).
    """
    c = np.asarray(cov, dtype=np.float64) * (k * k)
    r = np.asarray(radius, dtype=np.float64)[..., None, None]
    a = np.sqrt(0.5 * np.maximum(c[..., 0, 0] + c[..., 1, 1], 0.0))[..., None, None]
    safe_a = np.where(a > 0, a, 1.0)
    eye = np.eye(2)
    q = c + r * r * eye + np.where(a > 0, r / safe_a, 0.0) * c + a * r * eye
    return np.asarray(q + _EPS_COV * eye, dtype=np.float64)


def cap_covariance(cov: ArrayLike, max_std: ArrayLike) -> FloatArray:
    """Covariances ``(..., 2, 2)`` with each principal standard deviation at most
    ``max_std (...)`` metres (same axes)."""
    c = np.asarray(cov, dtype=np.float64)
    lam1, lam2, major = principal_axes(c)
    cap = np.square(np.asarray(max_std, dtype=np.float64))
    l1, l2 = np.minimum(lam1, cap), np.minimum(lam2, cap)
    u = major[..., :, None] * major[..., None, :]
    return np.asarray(l1[..., None, None] * u + l2[..., None, None] * (np.eye(2) - u))


def _inverse_2x2(q: FloatArray) -> FloatArray:
    a, b, c, d = q[..., 0, 0], q[..., 0, 1], q[..., 1, 0], q[..., 1, 1]
    det = a * d - b * c
    inv = np.stack([np.stack([d, -b], -1), np.stack([-c, a], -1)], -2)
    return np.asarray(inv / det[..., None, None], dtype=np.float64)


def radial_clearance(rel: ArrayLike, q_inv: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Distance from a point to the boundary of the ellipse ``{p: p^T Q^-1 p <= 1}``.

    Measured along the ray from the centre (exact for circles; for an ellipse it is
    between the true distance and that to the enclosing circle of its major axis).

    Parameters
    ----------
    rel : (..., 2) point minus the ellipse's centre, metres.
    q_inv : (..., 2, 2) ``Q^-1``.

    Returns
    -------
    clearance : (...) metres, negative inside (at worst minus the radius along the ray).
    m : (...) the Mahalanobis radius ``sqrt(rel^T Q^-1 rel)`` (``< 1`` inside).
    """
    p = np.asarray(rel, dtype=np.float64)
    qi = np.asarray(q_inv, dtype=np.float64)
    m2 = (
        qi[..., 0, 0] * p[..., 0] ** 2
        + 2.0 * qi[..., 0, 1] * p[..., 0] * p[..., 1]
        + qi[..., 1, 1] * p[..., 1] ** 2
    )
    m = np.sqrt(np.maximum(m2, 0.0))
    dist = np.hypot(p[..., 0], p[..., 1])
    # |rel| (1 - 1/m) = |rel| - (radius of the ellipse along rel).
    safe_m = np.where(m > 0, m, 1.0)
    clearance = np.where(m > 0, dist * (1.0 - 1.0 / safe_m), -np.sqrt(1.0 / np.max(
        np.linalg.eigvalsh(qi), axis=-1)))
    return np.asarray(clearance, dtype=np.float64), m


def bounded_repulsion(
    clearance: ArrayLike, influence: float, radius: ArrayLike, bounded: bool = True
) -> FloatArray:
    """The repulsive potential ``phi`` of a clearance (metres), in ``[0, 2]``.

    ``(1 - d / influence)^2`` for ``0 <= d < influence``, 0 beyond; inside the region
    (``d < 0``) ``1 + min(-d, R) / R`` — deeper is worse, but finitely. With
    ``bounded=False`` (ablation) Khatib's ``(1/d - 1/influence) * influence`` for
    ``d > 0``, clamped at ``d = 1e-3`` m (large, finite).
    """
    d = np.asarray(clearance, dtype=np.float64)
    r = np.maximum(np.asarray(radius, dtype=np.float64), 1e-9)
    if bounded:
        outside = np.square(np.clip(1.0 - d / influence, 0.0, 1.0))
        inside = 1.0 + np.minimum(-d, r) / r
        return np.asarray(np.where(d >= 0, outside, inside), dtype=np.float64)
    de = np.maximum(d, 1e-3)
    return np.asarray(
        np.where(d < influence, (1.0 / de - 1.0 / influence) * influence, 0.0), dtype=np.float64
    )


@register_planner("predictive")
class PredictivePlanner(Planner):
    """Size-aware look-ahead potential field with local-minimum escape (module docstring).

    Parameters (units: metres, seconds; the robot's speed, ``dt`` and both radii come
    from the episode, :class:`EpisodeInfo`):

    horizon_s : look-ahead, seconds (``H = ceil(horizon_s / dt)`` steps, at least 1).
    k : Mahalanobis radius of the look-ahead regions (2: 86.5 % when calibrated).
    k_safe : Mahalanobis radius of the first-step safety regions.
    margin : extra clearance added to both radii, metres.
    influence : clearance beyond which an obstacle does not repel, metres.
    tau : time constant of the "how soon" weight, seconds.
    gain : weight of the repulsion against the attraction (progress in ``[-1, 1]``).
    smooth : weight of a change of step (damps zig-zag).
    headings : number of candidate directions (evenly spaced, the goal direction first).
    speeds : candidate step lengths as fractions of ``v dt`` (standing still is added when
        ``speed_modulation``).
    substeps : samples of the first step in the safety check.
    detect_s, escape_s, escape_deg, stuck_s, progress_m, oscillation_ratio : the local
        minimum / oscillation detector and its escape (module docstring).
    model : the calibrated region model (default: the fitted values).
    window : movements in the paper's region when ``calibrated=False``.
    inflate, lookahead, time_weight, calibrated, bounded, escape, speed_modulation,
    safety : the ingredients (all on); ``lookahead=False`` keeps one step (``H = 1``).
    """

    parameters: ClassVar[tuple[str, ...]] = (
        "horizon_s", "k", "k_safe", "margin", "influence", "tau", "gain", "smooth",
        "headings", "speeds", "substeps", "detect_s", "escape_s", "escape_deg", "stuck_s",
        "progress_m", "oscillation_ratio", "velocity_window", "unknown_speed", "reach_cap",
        "reach_margin", "min_speed", "model", "window", "inflate", "lookahead",
        "time_weight", "calibrated", "bounded", "escape", "speed_modulation", "safety",
    )  # fmt: skip

    def __init__(
        self,
        horizon_s: float = 3.0,
        k: float = 1.5,
        k_safe: float = 2.0,
        margin: float = 0.05,
        influence: float = 0.5,
        tau: float = 1.5,
        gain: float = 3.0,
        smooth: float = 0.1,
        headings: int = 24,
        speeds: tuple[float, ...] | list[float] | str = (1.0, 0.66, 0.33),
        substeps: int = 4,
        detect_s: float = 4.0,
        escape_s: float = 3.0,
        escape_deg: float = 75.0,
        stuck_s: float = 8.0,
        progress_m: float = 0.1,
        oscillation_ratio: float = 0.25,
        velocity_window: int = 1,
        unknown_speed: float = 1.5,
        reach_cap: bool = True,
        reach_margin: float = 0.2,
        min_speed: float = 0.3,
        model: CalibratedModel | None = None,
        window: int = 5,
        inflate: bool = True,
        lookahead: bool = True,
        time_weight: bool = True,
        calibrated: bool = True,
        bounded: bool = True,
        escape: bool = True,
        speed_modulation: bool = True,
        safety: bool = True,
    ) -> None:
        super().__init__()
        self.horizon_s = positive(horizon_s, "horizon_s")
        self.k = positive(k, "k")
        self.k_safe = positive(k_safe, "k_safe", allow_zero=True)
        self.margin = positive(margin, "margin", allow_zero=True)
        self.influence = positive(influence, "influence")
        self.tau = positive(tau, "tau")
        self.gain = positive(gain, "gain", allow_zero=True)
        self.smooth = positive(smooth, "smooth", allow_zero=True)
        if int(headings) != headings or headings < 4:
            raise ValueError(f"headings: must be an integer >= 4, got {headings!r}")
        self.headings = int(headings)
        self.speeds = _parse_speeds(speeds)
        if int(substeps) != substeps or substeps < 1:
            raise ValueError(f"substeps: must be a positive integer, got {substeps!r}")
        self.substeps = int(substeps)
        self.detect_s = positive(detect_s, "detect_s")
        self.escape_s = positive(escape_s, "escape_s")
        self.escape_deg = float(escape_deg)
        self.stuck_s = positive(stuck_s, "stuck_s")
        self.progress_m = positive(progress_m, "progress_m")
        self.oscillation_ratio = positive(oscillation_ratio, "oscillation_ratio", allow_zero=True)
        if int(velocity_window) != velocity_window or velocity_window < 1:
            raise ValueError(
                f"velocity_window: must be a positive integer, got {velocity_window!r}"
            )
        self.velocity_window = int(velocity_window)
        self.unknown_speed = positive(unknown_speed, "unknown_speed", allow_zero=True)
        self.reach_cap = bool(reach_cap)
        self.reach_margin = positive(reach_margin, "reach_margin", allow_zero=True)
        self.min_speed = positive(min_speed, "min_speed", allow_zero=True)
        self.model = model if model is not None else CalibratedModel()
        if int(window) != window or window < 1:
            raise ValueError(f"window: must be a positive integer, got {window!r}")
        self.window = int(window)
        self.inflate = bool(inflate)
        self.lookahead = bool(lookahead)
        self.time_weight = bool(time_weight)
        self.calibrated = bool(calibrated)
        self.bounded = bool(bounded)
        self.escape = bool(escape)
        self.speed_modulation = bool(speed_modulation)
        self.safety = bool(safety)
        self._clear_memory()

    # --- episode memory ------------------------------------------------------------------

    def _clear_memory(self) -> None:
        self.status: Status = "ok"
        self.escapes = 0
        self._t = 0.0
        self._best = math.inf
        self._best_t = 0.0
        self._escape_until = -math.inf
        self._escape_side = 1.0
        self._choose_side_now = False
        self._prev_step = np.zeros(2)
        self._trail: list[tuple[float, FloatArray]] = []

    def reset(self, info: EpisodeInfo | None = None) -> None:
        super().reset(info)
        self._clear_memory()

    @property
    def stuck(self) -> bool:
        """Whether the planner gave up: no progress for ``stuck_s`` despite escaping."""
        return self.status == "stuck"

    # --- obstacles -----------------------------------------------------------------------

    def horizon_steps(self, dt: float) -> int:
        """``H``: look-ahead steps at interval ``dt`` (1 without look-ahead)."""
        if not self.lookahead:
            return 1
        return max(1, math.ceil(self.horizon_s / dt - 1e-9))

    def obstacle_regions(
        self, histories: list[FloatArray], steps: int, dt: float
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Current positions ``(N, 2)``, per-step velocities ``(N, 2)`` (eq 1) and region
        covariances ``(N, steps, 2, 2)`` for horizons ``1..steps``."""
        n = len(histories)
        pos = np.empty((n, 2))
        vel = np.empty((n, 2))
        cov = np.empty((n, steps, 2, 2))
        hs = np.arange(1, steps + 1)
        top = np.empty(n)
        for idx, stacked in group_histories(histories):
            pos[idx] = stacked[:, -1]
            recent = stacked[:, -(self.velocity_window + 1) :]
            span = recent.shape[1] - 1
            vel[idx] = (recent[:, -1] - recent[:, 0]) / span if span > 0 else 0.0
            if self.calibrated:
                cov[idx] = calibrated_covariance(stacked, hs, dt, self.model)
            else:
                _, c = movement_statistics(stacked, self.window)
                cov[idx] = hs[None, :, None, None] * c[:, None]
            if stacked.shape[1] >= 2:
                top[idx] = np.hypot(*np.diff(stacked, axis=1).T).max(axis=0)
            else:
                # Seen once: its velocity is unknown, it may walk off in any direction.
                spread = self.unknown_speed * hs * dt / self.k
                cov[idx] = cov[idx] + (spread**2)[None, :, None, None] * np.eye(2)
                top[idx] = self.unknown_speed * dt
        if self.reach_cap:
            # No obstacle gets farther in h steps than h times its fastest observed step.
            top = np.maximum(top, self.min_speed * dt) * (1.0 + self.reach_margin)
            cov = cap_covariance(cov, hs[None, :] * top[:, None] / self.k)
        return pos, vel, cov

    # --- one step ------------------------------------------------------------------------

    def candidates(self, x: FloatArray, goal: FloatArray, reach: float) -> FloatArray:
        """Candidate steps ``(C, 2)``: ``headings`` directions (the goal's first) × speeds,
        standing still (with speed modulation) and the goal itself when within reach."""
        to_goal = goal - x
        dist = float(np.hypot(*to_goal))
        base = math.atan2(to_goal[1], to_goal[0]) if dist > 0 else 0.0
        ang = base + 2.0 * np.pi * np.arange(self.headings) / self.headings
        unit = np.stack([np.cos(ang), np.sin(ang)], -1)
        fracs = self.speeds if self.speed_modulation else (1.0,)
        steps = [unit * (reach * f) for f in fracs]
        if self.speed_modulation:
            steps.append(np.zeros((1, 2)))
        if 0 < dist <= reach:
            steps.append(to_goal[None])
        return np.concatenate(steps, axis=0)

    def _plan(
        self, x: FloatArray, goal: FloatArray, histories: list[FloatArray], dt: float
    ) -> FloatArray:
        info = self.info
        reach = info.speed * dt
        dist_goal = float(np.hypot(*(goal - x)))
        self._track_progress(x, dist_goal, dt)
        cand = self.candidates(x, goal, reach)
        rep = np.zeros(cand.shape[0])
        viol = np.zeros(cand.shape[0])
        if histories:
            rep, viol = self._repulsion(x, cand, histories, dt)
        if self._choose_side_now:
            self._escape_side = self._freer_side(x, goal, cand, rep)
            self._choose_side_now = False
        cost = self._attraction(x, goal, cand, reach, dt) + self.gain * rep
        if self.smooth > 0:
            cost = cost + self.smooth * np.hypot(*(cand - self._prev_step).T) / max(reach, 1e-12)
        if self.safety:
            cost = cost + np.where(viol > 0, _VIOLATION * (1.0 + viol), 0.0)
        if self.status == "stuck":
            # Given up: hold position unless holding is unsafe.
            still = np.all(cand == 0.0, axis=-1)
            cost = cost + np.where(still, -_VIOLATION / 2, 0.0)
        best = int(np.argmin(cost))
        step = cand[best]
        self._prev_step = step.copy()
        x_next = x + step
        self._t += dt
        self._trail.append((self._t, x_next.copy()))
        horizon = self._t - self.detect_s - 2.0 * dt
        while len(self._trail) > 2 and self._trail[1][0] < horizon:
            self._trail.pop(0)
        return np.asarray(x_next, dtype=np.float64)

    def _attraction(
        self, x: FloatArray, goal: FloatArray, cand: FloatArray, reach: float, dt: float
    ) -> FloatArray:
        """Distance of each candidate step from the preferred one, in ``[0, 2]`` (units of
        ``v dt``): full speed at the goal (onto it within reach), or ``escape_deg`` to the
        escape side while escaping. Eq (15)'s attraction expressed on the step: it prefers
        slowing down on the way to the goal over a detour, which keeps the path short."""
        to_goal = goal - x
        d0 = float(np.hypot(*to_goal))
        if d0 == 0:
            preferred = np.zeros(2)
        elif d0 <= reach:
            preferred = to_goal
        else:
            u = to_goal / d0
            if self.status == "escaping":
                rad = math.radians(self.escape_deg)
                c, s = math.cos(rad), math.sin(rad)
                side = self._escape_side
                u = np.array([c * u[0] - side * s * u[1], side * s * u[0] + c * u[1]])
            preferred = reach * u
        return np.asarray(np.hypot(*(cand - preferred).T) / reach, dtype=np.float64)

    def _repulsion(
        self, x: FloatArray, cand: FloatArray, histories: list[FloatArray], dt: float
    ) -> tuple[FloatArray, FloatArray]:
        """Summed bounded repulsion ``(C,)`` and first-step safety violation ``(C,)``."""
        info = self.info
        steps = self.horizon_steps(dt)
        pos, vel, cov = self.obstacle_regions(histories, steps, dt)
        radius = (info.robot_radius + info.obstacle_radius if self.inflate else 0.0) + self.margin
        hs = np.arange(1, steps + 1, dtype=np.float64)
        # Look-ahead: robot at x + h delta, obstacle region centred on p + h v.
        q_inv = _inverse_2x2(inflated_shape(cov, self.k, radius))  # (N, H, 2, 2)
        rel = (
            x[None, None, None, :]
            + hs[None, None, :, None] * cand[:, None, None, :]
            - (pos[None, :, None, :] + hs[None, None, :, None] * vel[None, :, None, :])
        )  # (C, N, H, 2)
        clear, _ = radial_clearance(rel, q_inv[None])
        phi = bounded_repulsion(clear, self.influence, radius, self.bounded)
        if self.time_weight:
            w = np.exp(-(hs - 1.0) * dt / self.tau)
            phi = phi * w
        rep = phi.max(axis=-1).sum(axis=-1)  # (C,)
        # Safety: the first step, sub-sampled; the region grows from the observed position.
        ts = np.arange(1, self.substeps + 1, dtype=np.float64) / self.substeps
        cov1 = cov[:, 0]  # (N, 2, 2)
        shape_t = inflated_shape(
            ts[None, :, None, None] ** 2 * cov1[:, None], self.k_safe, radius
        )  # (N, S, 2, 2)
        rel1 = (
            x[None, None, None, :]
            + ts[None, None, :, None] * cand[:, None, None, :]
            - (pos[None, :, None, :] + ts[None, None, :, None] * vel[None, :, None, :])
        )  # (C, N, S, 2)
        _, m = radial_clearance(rel1, _inverse_2x2(shape_t)[None])
        viol = np.clip(1.0 - m, 0.0, 1.0).max(axis=-1).sum(axis=-1)  # (C,)
        return rep, viol

    # --- local minima --------------------------------------------------------------------

    def _track_progress(self, x: FloatArray, dist_goal: float, dt: float) -> None:
        now = self._t
        if not self._trail:
            self._trail.append((now, x.copy()))
        if dist_goal < self._best - self.progress_m:
            self._best, self._best_t = dist_goal, now
            if self.status != "ok":
                self.status = "ok"
                self.escapes = 0
            return
        if not self.escape or self.status == "stuck":
            return
        idle = now - self._best_t
        if idle >= self.stuck_s:
            self.status = "stuck"
            return
        if self.status == "escaping" and now < self._escape_until:
            return
        if idle >= self.detect_s or self._oscillating(now):
            self.status = "escaping"
            self.escapes += 1
            self._escape_until = now + self.escape_s
            self._choose_side_now = True
        elif self.status == "escaping":
            self.status = "ok"

    def _oscillating(self, now: float) -> bool:
        recent = [p for t, p in self._trail if t >= now - self.detect_s]
        if len(recent) < 3 or self._trail[0][0] > now - self.detect_s:
            return False
        pts = np.array(recent)
        driven = float(np.hypot(*np.diff(pts, axis=0).T).sum())
        if driven <= 2.0 * self.progress_m:
            return False
        net = float(np.hypot(*(pts[-1] - pts[0])))
        return net < self.oscillation_ratio * driven

    def _freer_side(
        self, x: FloatArray, goal: FloatArray, cand: FloatArray, rep: FloatArray
    ) -> float:
        """+1 (left of the goal direction) or -1: the side whose escape direction has the
        lower repulsion among the candidate steps nearest it; the right on a tie, and the
        other side than last time when this is a repeated escape without progress."""
        d0 = float(np.hypot(*(goal - x)))
        if d0 == 0 or cand.shape[0] == 0:
            return 1.0
        u = (goal - x) / d0
        c, s = math.cos(math.radians(self.escape_deg)), math.sin(math.radians(self.escape_deg))
        norms = np.hypot(*cand.T)
        moving = norms > 0
        scores = []
        for side in (1.0, -1.0):
            direction = np.array([c * u[0] - side * s * u[1], side * s * u[0] + c * u[1]])
            align = np.where(moving, (cand @ direction) / np.where(moving, norms, 1.0), -2.0)
            scores.append(float(rep[int(np.argmax(align))]))
        if self.escapes > 1:
            return -self._escape_side
        if abs(scores[0] - scores[1]) <= 1e-9:
            return -1.0
        return 1.0 if scores[0] < scores[1] else -1.0


def _parse_speeds(speeds: tuple[float, ...] | list[float] | str) -> tuple[float, ...]:
    if isinstance(speeds, str):
        try:
            values = tuple(float(s) for s in speeds.replace(";", ",").split(",") if s.strip())
        except ValueError as exc:
            raise ValueError(f"speeds: expected numbers, got {speeds!r}") from exc
    else:
        values = tuple(float(s) for s in speeds)
    if not values or any(not (0 < s <= 1) or not math.isfinite(s) for s in values):
        raise ValueError(f"speeds: each must be in (0, 1], got {speeds!r}")
    return values
