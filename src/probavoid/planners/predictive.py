"""``predictive``: a size-aware, look-ahead potential field over calibrated prediction regions.

The paper's own future work (section IV.C and 4), built in: the robot's and obstacles'
sizes, obstacles predicted several steps ahead, prediction regions that hold the true
position at their nominal rate, and several obstacles whose repulsions add up instead of
cancelling (eq 19's vectors can cancel to ``|F| = 0``, a local minimum).

The field
---------
Each step the planner scores a fan of candidate steps ``delta_c`` (``headings`` directions
× the speed fractions ``speeds``, plus standing still and, within reach, the goal itself)
and takes the one of least cost::

    J(c) = 1 - progress(c) + idle * (1 - |delta_c| / (v dt)) + gain * sum_i U_i(c)
           + smooth * |delta_c - delta_prev| / (v dt) + VIOLATION * [unsafe first step]
           + ground_weight * max(0, |x + delta_c - g| - best - ground_m) / (v dt)

- progress: the decrease of the distance to the goal over the step, in units of
  ``v dt``. A sidestep costs
  about as much as standing still, so the robot detours rather than waits; ``idle``
  makes standing still the last resort.
- ``U_i``: the repulsion of obstacle ``i`` along the candidate's *rollout*: the robot
  keeps ``delta_c`` for ``hold_m`` metres of travel, then drives straight at the goal at
  full speed, over a horizon of ``horizon_m`` metres of its own travel (``H`` steps,
  evaluated at ``max_samples`` horizons at most, spaced geometrically). At horizon ``h``
  the obstacle's region is the k-sigma ellipse of its prediction, *inflated by both
  radii* (and ``margin``) — the outer ellipse of the Minkowski sum with the disc of
  radius ``R = r_robot + r_obstacle + margin`` — and stretched forward into a capsule
  along the predicted motion (``ahead_m``; crossing where the obstacle has been is
  cheaper than crossing where it is going: the robot passes behind).
  ``U_i = max_h w_h phi(d_ih)``, ``d_ih`` the radial clearance, ``w_h =
  exp(-(h - 1) v dt / tau_m)``.
- prediction: eq (1)'s ``r_i + h (r_i - r_{i-1})`` with the calibrated covariance of
  :mod:`probavoid.calibration`; where an obstacle's moves look independent — the mean of
  its past moves predicted its next move better than eq (1) did — a random walk with
  drift instead (``adaptive``, :meth:`PredictivePlanner._drift_model`). Capped by the
  reach: no obstacle gets farther in ``h`` steps than ``h`` times its fastest observed
  step.
- ``phi`` is *bounded*: ``(1 - d / influence)^2`` for ``0 <= d < influence``, ``0`` beyond,
  and ``1 + min(-d, R) / R <= 2`` inside, so no input gives NaN or an infinite force, and a
  sum over many obstacles is a sum of numbers in ``[0, 2]``: it grows with the crowd but
  never cancels (force vectors of eq 19 can cancel to ``|F| = 0``).
- ``ground_weight``: a one-sided "don't lose ground" term, the distance a step ends
  beyond the best distance to the goal so far (plus ``ground_m``), per ``v dt``.
- the safety check, worst case over the first step: the obstacle may end anywhere in its
  reach disc (around the mean of its recent moves, as far as the farthest of them strayed,
  at least ``reach_floor`` × its fastest step, all × ``1 + reach_margin``); along the step
  (``SAFETY_SAMPLES`` samples) the robot must keep both radii plus ``safe_margin`` from it. If no
  candidate can, the least-violating one is taken.

Erratic movers: the hand-off
----------------------------
An obstacle that keeps changing its heading at random — seen at least 4 times, its moves
look independent (:meth:`PredictivePlanner.erratic`), it moves at ``handoff_speed`` or more
on average, and one of its last ``drift_window`` moves turned ``handoff_deg`` or more from
their mean direction — is an *erratic mover*, and stays one while it is tracked. While any
obstacle is, the step is planned by the sampled chance-constrained MPC
(:class:`probavoid.planners.sampled.SampledPlanner`), whose futures are drawn from each
obstacle's own observed moves: a single prediction region describes such an obstacle
badly, its sampled futures well. Walking people seldom are, so on ETH/UCY and in the
crowd suite the field plans most steps (the MPC plans 6 % of the steps on ETH, 16 % on
Hotel, 2 steps in all of Zara 1, 3 % with 5 ORCA humans, and 79–88 % in the paper suite's
``random-heading``, ``random`` and ``multi``; ``mode`` and ``mpc_steps`` count them). The
MPC also takes the step, whatever the obstacles, while
the no-progress watchdog's deadline lies within its horizon (``handoff_late``): it knows
the deadline (:meth:`probavoid.planners.sampled.SampledPlanner.misses_deadline`) and
prefers a plan that makes progress in time, where the field would go on yielding.
``handoff=False`` keeps the field always.

A robot model: planning in its own commands
-------------------------------------------
With a motion model (:attr:`EpisodeInfo.robot_model`: a unicycle, a differential drive,
CrowdNav's unicycle, a holonomic robot with limits) :meth:`PredictivePlanner.command`
plans in the model's commands, in the shape of Nav2's MPPI controller
(:mod:`probavoid.planners.lookahead`): motion model → candidates → critics.

- **candidates**: the model's lattice of admissible commands reachable in one step
  (``len(speeds) + 1`` speeds × ``headings + 1`` turn rates, for a holonomic model
  directions; its current command, braking, going straight) and the tracking law
  straight at the goal. Each is rolled out by the model under its limits: held for
  ``hold_m`` metres of travel (and, while there is room, for each of ``far_hold_m``), then
  the tracking law straight at the goal; every command clipped where it is applied. The
  chosen command is a row of that lattice, so it is admissible.
- **critics**, on the rollouts, the same terms as the field's: the bounded repulsion of
  the calibrated regions with the forward capsule (``U_i``, over the rollout's positions,
  those after it has come within the robot's radius of the goal not scored: the episode
  ends there), the ground and smoothness terms on the first step, and the worst-case
  first-step check along the first step's exact path (an arc). The attraction is time:
  ``1 + T(c) - d_0 / (v dt) + idle * (1 - |delta_c| / (v dt))``, with ``T(c)`` the steps
  the tracking law takes to the goal after the candidate's first step
  (:func:`~probavoid.planners.lookahead.arrival_steps`). For a holonomic robot this is
  ``1 - progress(c)`` exactly; a unicycle facing away pays for turning, so it turns
  towards the goal rather than away (the field's one-step progress is the same for every
  turn on the spot, and the rollouts' repulsion then prefers the turn that delays
  approaching anyone: on the doorway suite, 2 successes in 20 against 10).
- **hand-off**: the sampled MPC plans in the model's commands too
  (:meth:`probavoid.planners.sampled.SampledPlanner.command`).
- **compiled**: for a unicycle without walls the candidates, their rollouts, arcs and
  attraction are one compiled call and the costs' sum and the choice another
  (:func:`probavoid.planners._field_jit.unicycle_candidates`,
  :func:`~probavoid.planners._field_jit.field_choice`), with the numpy path's numbers.

Without a model, :meth:`PredictivePlanner.plan` is the field above, unchanged.

Walls: the static map
---------------------
With a map (:attr:`EpisodeInfo.static`), with or without a model, one more critic
(:mod:`probavoid.planners.lookahead`):

- **first step, hard**: a candidate whose first step comes within the robot's radius
  plus ``safe_margin`` of a wall (swept along its path, exact) loses to any that does not
  (a robot already nearer may still move as long as it comes no nearer); when every
  candidate does, the one that keeps farthest from the walls is taken;
- **over the horizon, bounded**: ``U_wall = max_h w_h phi(d_h)``, ``d_h`` the distance
  from the walls where step ``h`` of the rollout ends (or the swept clearance of a step
  that touches or crosses a wall) less the robot's radius and ``margin``, through the same
  bounded ``phi`` and weights as the regions (``influence``, ``tau_m``); added as
  ``gain * U_wall``, one more term of the sum over obstacles.

The critics keep the robot off the walls; they do not plan a way round them: a goal
straight behind a wall is a local minimum, where the robot waits or ends as ``stuck``.
Without a map (every suite but the doorway) nothing changes.

Every ingredient can be switched off for the ablation (``inflate``, ``lookahead``,
``time_weight``, ``calibrated``, ``adaptive``, ``bounded``, ``speed_modulation``,
``safety``, ``reach_cap``, ``pass_behind``, ``handoff``).

Shapes: everything is vectorised over candidates ``C``, obstacles ``N`` and horizons ``H``
(batch dimensions first), so a batch engine can reuse :func:`inflated_shape`,
:func:`radial_clearance` and :func:`bounded_repulsion`.
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING, ClassVar, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from probavoid._checks import flag, positive, positive_list
from probavoid.calibration import ModelLike, as_calibrated_model, calibrated_covariance
from probavoid.planners.base import (
    EpisodeInfo,
    Planner,
    PlanningRegions,
    concat_histories,
    group_histories,
    register_planner,
)
from probavoid.planners.lookahead import (
    arrival_steps,
    arrived,
    command_inputs,
    command_rollouts,
    first_commands,
    first_step_path,
    first_step_wall_clearance,
    pick,
    step_wall_clearance,
    unicycle_limits,
    walls_of,
)
from probavoid.planners.obstacles import ReachModel, looks_independent
from probavoid.planners.sampled import SampledPlanner
from probavoid.prediction import movement_statistics
from probavoid.region import principal_axes
from probavoid.robot.models import Unicycle

if TYPE_CHECKING:
    from probavoid.planners.base import Histories
    from probavoid.robot import RobotModel
    from probavoid.world import StaticMap

__all__ = [
    "PredictivePlanner",
    "inflated_shape",
    "radial_clearance",
    "bounded_repulsion",
]

FloatArray = NDArray[np.float64]

#: Added to every covariance (m^2): keeps the region's shape matrix invertible when the
#: paper's region is degenerate and the radii are switched off.
_EPS_COV = 1e-8
#: Cost of a candidate step that enters a safety region; any such step loses to any safe one.
_VIOLATION = 1e3
#: Movements in the paper's region (SPEC §1), the ablation's ``calibrated=False``.
PAPER_WINDOW = 5
#: Samples of the first step in the worst-case safety check (2 and 8 plan the same on
#: every suite: ``studies/sensitivity.py``).
SAFETY_SAMPLES = 4


@functools.lru_cache(maxsize=64)
def _horizon_samples(steps: int, max_samples: int) -> FloatArray:
    """:meth:`PredictivePlanner.horizon_samples` (read-only, shared)."""
    if steps <= max_samples:
        out = np.arange(1, steps + 1, dtype=np.float64)
    else:
        out = np.asarray(np.unique(np.round(np.geomspace(1.0, steps, max_samples))),
                         dtype=np.float64)  # fmt: skip
    out.flags.writeable = False
    return out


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
    clearance = np.where(
        m > 0, dist * (1.0 - 1.0 / safe_m), -np.sqrt(1.0 / np.max(np.linalg.eigvalsh(qi), axis=-1))
    )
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
    """Size-aware look-ahead potential field over calibrated regions (module docstring).

    Parameters (units: metres, seconds; the robot's speed, ``dt`` and both radii come
    from the episode, :class:`EpisodeInfo`):

    horizon_m : look-ahead, metres of the robot's travel (``H = ceil(horizon_m / (v dt))``
        steps, at least 1); ``hold_m``: the part of it that keeps the candidate step;
        ``max_samples``: horizons evaluated at most; ``ahead_m``: the forward capsule.
    k : Mahalanobis radius of the look-ahead regions (2: 86.5 % when calibrated).
    safe_margin : clearance kept beyond both radii in the worst-case first-step check.
    reach_floor, reach_margin : the reach disc of the safety check (module docstring).
    idle : extra cost of speed not used (standing still costs ``1 + idle``).
    drift_window : moves of the adaptive drift model and of the reach disc
        (:meth:`_drift_model`).
    margin : extra clearance added to both radii, metres.
    influence : clearance beyond which an obstacle does not repel, metres.
    tau_m : length scale of the "how soon" weight, metres of the robot's travel.
    gain : weight of the repulsion against the attraction (progress in ``[-1, 1]``).
    smooth : weight of a change of step (damps zig-zag).
    headings : number of candidate directions (evenly spaced, the goal direction first).
    speeds : candidate step lengths as fractions of ``v dt`` (standing still is added when
        ``speed_modulation``).
    progress_m : how much closer to the goal than its best so far the robot must come
        for that to count as progress (the "don't lose ground" term's best).
    ground_weight, ground_m : "don't lose ground": ``ground_weight`` times how much
        farther from the goal than the best distance so far (plus a free ``ground_m``
        metres) a step ends, per ``v dt``. One-sided — it never rewards progress, and a
        small give-way is free — so a robot caught between converging obstacles stands or
        sidesteps rather than retreats into a no-progress episode. Measured on the
        development seeds: ``multi`` stuck 31 -> 7 per 1000 with the crowd and ETH/UCY
        suites unchanged; ``ground_m < 0.4`` adds a collision in ``crowds_zara01``.
    far_hold_m, far_m : longer commitments while there is room: when every obstacle is
        farther than ``far_m`` metres (centre to centre), the candidate directions are
        also rolled out held for each of ``far_hold_m`` (metres; ``()`` or ``""``: off),
        so the robot picks its way round a crossing early, while it still can, and dodges
        with the short ``hold_m`` once obstacles are near. Measured on the development
        seeds of ``multi`` (0-1999), collisions / stuck 22 / 20 without, 7 / 13 with
        ``2,3`` and 4 m; always on (``hold_m=1,2,3``) gives 3 / 29 there but collides
        more on ETH/UCY.
    handoff, handoff_deg, handoff_speed : the hand-off of erratic movers to the sampled
        MPC (module docstring): on, 45 degrees, 0.3 m/s. Chosen on the development seeds
        of ``multi`` and ``random`` and the development scenes (``handoff_deg`` 30 adds a
        collision on ``biwi_eth``; 40-55 plan the same there).
    handoff_late : also hand the step to the MPC while the watchdog's deadline is within
        its horizon (on). Development seeds 0-4999 of ``random-speed``: stuck 4 -> 0.
    model : the calibrated region model: a ``CalibratedModel`` or the path of a model file
        (``probavoid fit --out``); default: the shipped fit.
    inflate, lookahead, time_weight, calibrated, adaptive, bounded, speed_modulation,
    safety, reach_cap, pass_behind : the ingredients (all on; the ablation switches each
    off); ``lookahead=False`` keeps one step (``H = 1``); ``calibrated=False`` uses the
    paper's region (window 5).
    """

    parameters: ClassVar[tuple[str, ...]] = (
        "horizon_m", "k", "safe_margin", "margin", "influence", "tau_m", "gain", "smooth",
        "idle", "headings", "speeds", "progress_m", "drift_window", "ahead_m",
        "hold_m",
        "max_samples", "reach_floor", "unknown_speed", "reach_margin",
        "ground_weight", "ground_m", "far_hold_m", "far_m", "handoff", "handoff_deg",
        "handoff_speed", "handoff_late", "model",
        "inflate", "lookahead", "time_weight", "calibrated", "adaptive", "bounded",
        "speed_modulation", "safety", "reach_cap", "pass_behind",
    )  # fmt: skip

    def __init__(
        self,
        horizon_m: float = 3.0,
        k: float = 1.5,
        safe_margin: float = 0.05,
        margin: float = 0.05,
        influence: float = 0.5,
        tau_m: float = 1.5,
        gain: float = 2.5,
        smooth: float = 0.1,
        idle: float = 0.2,
        headings: int = 24,
        speeds: tuple[float, ...] | list[float] | str = (1.0, 0.66, 0.33),
        progress_m: float = 0.1,
        drift_window: int = 8,
        ahead_m: float = 1.0,
        hold_m: float = 1.0,
        max_samples: int = 8,
        reach_floor: float = 0.5,
        unknown_speed: float = 1.5,
        reach_cap: bool = True,
        reach_margin: float = 0.2,
        ground_weight: float = 2.0,
        ground_m: float = 0.4,
        model: ModelLike = None,
        inflate: bool = True,
        lookahead: bool = True,
        time_weight: bool = True,
        calibrated: bool = True,
        adaptive: bool = True,
        bounded: bool = True,
        speed_modulation: bool = True,
        safety: bool = True,
        pass_behind: bool = True,
        far_hold_m: float | tuple[float, ...] | list[float] | str = (2.0, 3.0),
        far_m: float = 4.0,
        handoff: bool = True,
        handoff_deg: float = 45.0,
        handoff_speed: float = 0.3,
        handoff_late: bool = True,
    ) -> None:
        super().__init__()
        self.horizon_m = positive(horizon_m, "horizon_m")
        self.k = positive(k, "k")
        self.safe_margin = positive(safe_margin, "safe_margin", allow_zero=True)
        self.margin = positive(margin, "margin", allow_zero=True)
        self.influence = positive(influence, "influence")
        self.tau_m = positive(tau_m, "tau_m")
        self.gain = positive(gain, "gain", allow_zero=True)
        self.smooth = positive(smooth, "smooth", allow_zero=True)
        self.idle = positive(idle, "idle", allow_zero=True)
        if int(headings) != headings or headings < 4:
            raise ValueError(f"headings: must be an integer >= 4, got {headings!r}")
        self.headings = int(headings)
        self.speeds = _parse_speeds(speeds)
        self.progress_m = positive(progress_m, "progress_m")
        if int(drift_window) != drift_window or drift_window < 2:
            raise ValueError(f"drift_window: must be an integer >= 2, got {drift_window!r}")
        self.drift_window = int(drift_window)
        self.ahead_m = positive(ahead_m, "ahead_m", allow_zero=True)
        self.hold_m = positive(hold_m, "hold_m")
        self.ground_weight = positive(ground_weight, "ground_weight", allow_zero=True)
        self.ground_m = positive(ground_m, "ground_m", allow_zero=True)
        if int(max_samples) != max_samples or max_samples < 2:
            raise ValueError(f"max_samples: must be an integer >= 2, got {max_samples!r}")
        self.max_samples = int(max_samples)
        self.reach_floor = positive(reach_floor, "reach_floor", allow_zero=True)
        self.unknown_speed = positive(unknown_speed, "unknown_speed", allow_zero=True)
        self.reach_cap = flag(reach_cap, "reach_cap")
        self.reach_margin = positive(reach_margin, "reach_margin", allow_zero=True)
        self.model = as_calibrated_model(model)
        self.inflate = flag(inflate, "inflate")
        self.lookahead = flag(lookahead, "lookahead")
        self.time_weight = flag(time_weight, "time_weight")
        self.calibrated = flag(calibrated, "calibrated")
        self.adaptive = flag(adaptive, "adaptive")
        self.bounded = flag(bounded, "bounded")
        self.speed_modulation = flag(speed_modulation, "speed_modulation")
        self.safety = flag(safety, "safety")
        self.pass_behind = flag(pass_behind, "pass_behind")
        self.far_holds = positive_list(far_hold_m, "far_hold_m", allow_empty=True)
        self.far_m = positive(far_m, "far_m", allow_zero=True)
        self.handoff = flag(handoff, "handoff")
        self.handoff_deg = positive(handoff_deg, "handoff_deg", allow_zero=True)
        if self.handoff_deg > 180:
            raise ValueError(f"handoff_deg: must be in [0, 180], got {handoff_deg!r}")
        self.handoff_speed = positive(handoff_speed, "handoff_speed", allow_zero=True)
        self.handoff_late = flag(handoff_late, "handoff_late")
        self._reach = ReachModel(
            self.drift_window, self.reach_floor, self.reach_margin, self.unknown_speed
        )
        self._mpc = SampledPlanner() if self.handoff else None
        self._walls: StaticMap | None = None
        self._block = 0  # candidates in a block of model_candidates
        self._clear_memory()

    # --- episode memory ------------------------------------------------------------------

    def _clear_memory(self) -> None:
        self._best = math.inf  # the best distance to the goal so far
        self._prev_step = np.zeros(2)
        self._cand_hold: FloatArray | None = None
        self._room = False
        self._movers: set[tuple[float, float]] = set()  # last positions of erratic movers
        #: Who planned the last step: ``"field"`` or ``"mpc"`` (the hand-off).
        self.mode: Literal["field", "mpc"] = "field"
        #: Steps planned so far this episode, and how many of them the MPC planned.
        self.steps = 0
        self.mpc_steps = 0

    def reset(self, info: EpisodeInfo | None = None) -> None:
        super().reset(info)
        self._clear_memory()
        self._walls = walls_of(self.info.static)
        if self._mpc is not None:
            self._mpc.reset(info)

    # --- obstacles -----------------------------------------------------------------------

    def horizon_steps(self, dt: float) -> int:
        """``H``: look-ahead steps at interval ``dt`` (1 without look-ahead)."""
        if not self.lookahead:
            return 1
        return max(1, math.ceil(self.horizon_m / (self.info.speed * dt) - 1e-9))

    def horizon_samples(self, steps: int) -> FloatArray:
        """The horizons ``1..steps`` the look-ahead evaluates: all of them, or
        ``max_samples`` of them spaced geometrically (dense near, sparse far)."""
        return _horizon_samples(steps, self.max_samples).copy()

    def obstacle_regions(
        self, histories: list[FloatArray], horizons: ArrayLike, dt: float
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """Current positions ``(N, 2)``, predicted per-step velocities ``(N, 2)``, region
        covariances ``(N, H, 2, 2)`` at the ``horizons (H,)`` (steps), the fastest observed
        step ``(N,)`` (metres, with ``reach_margin``) and the one-step reach disc of the
        safety check: its offset from the position ``(N, 2)`` and radius ``(N,)``."""
        pos, vel, cov, top, disc_c, disc_r = self._uncapped_regions(histories, horizons, dt)
        if self.reach_cap:
            # No obstacle gets farther in h steps than h times its fastest observed step.
            hs = np.asarray(horizons, dtype=np.float64).reshape(-1)
            cov = cap_covariance(cov, hs[None, :] * top[:, None] / self.k)
        return pos, vel, cov, top, disc_c, disc_r

    def _uncapped_regions(
        self, histories: list[FloatArray], horizons: ArrayLike, dt: float
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """:meth:`obstacle_regions` before the reach cap."""
        n = len(histories)
        vel = np.empty((n, 2))
        hs = np.asarray(horizons, dtype=np.float64).reshape(-1)
        cov = np.empty((n, hs.size, 2, 2))
        pos, top, disc_c, disc_r = self._reach(histories, dt)
        for idx, stacked in group_histories(histories):
            # eq (1): the last movement, held
            vel[idx] = stacked[:, -1] - stacked[:, -2] if stacked.shape[1] >= 2 else 0.0
            if self.calibrated:
                cov[idx] = calibrated_covariance(stacked, hs, dt, self.model)
            else:
                _, c = movement_statistics(stacked, PAPER_WINDOW)
                cov[idx] = hs[None, :, None, None] * c[:, None]
            if stacked.shape[1] == 1:
                # Seen once: its velocity is unknown, it may walk off in any direction.
                spread = self.unknown_speed * hs * dt / self.k
                cov[idx] = cov[idx] + (spread**2)[None, :, None, None] * np.eye(2)
            elif self.adaptive and stacked.shape[1] >= 4:
                self._drift_model(idx, stacked, hs, vel, cov)
        return pos, vel, cov, top, disc_c, disc_r

    def planning_regions(self, histories: list[FloatArray], dt: float) -> PlanningRegions:
        """Its regions one step ahead (:meth:`obstacle_regions` at horizon 1: centred on
        ``p + v``, the calibrated covariance at ``k``) and, as its cost uses them, grown by
        both radii plus ``margin`` (:func:`inflated_shape`)."""
        kind = "calibrated" if self.calibrated else "the paper's covariance (eq 7–14)"
        label = f"{kind}, k = {self.k:g}, 1 step ahead"
        info = self.info
        r_sum = info.robot_radius + info.obstacle_radius if self.inflate else 0.0
        radius = r_sum + self.margin
        parts = ["robot radius + obstacle radius"] if self.inflate else []
        parts.append("margin")
        grown_label = (f"grown by {' + '.join(parts)} = {radius:g} m, as its cost uses it "
                       "(the robot's centre is kept out of it)")
        notes = []
        if self.lookahead:
            notes.append("its look-ahead also uses regions further ahead (not drawn)")
        if self.handoff:
            notes.append("steps it hands to the sampled MPC (erratic movers) plan with "
                         "sampled futures instead")
        note = "; ".join(notes)
        if not histories:
            return PlanningRegions.empty(self.k, label, grown=np.zeros((0, 2, 2)),
                                         grown_label=grown_label, note=note)
        pos, vel, cov, *_ = self.obstacle_regions(histories, np.ones(1), dt)
        covs = cov[:, 0]
        grown = inflated_shape(covs, self.k, radius) if radius > 0 else None
        return PlanningRegions(pos + vel, covs, self.k, label, grown,
                               grown_label if grown is not None else "", note=note)

    def erratic(self, stacked: FloatArray) -> NDArray[np.bool_]:
        """``(n,)`` for histories ``(n, T >= 4, 2)``: whether each obstacle's moves look
        independent — over its last ``drift_window`` moves, the mean of the moves before
        predicted each move better than the move before it did (eq 1). The back-test of
        :meth:`_drift_model` (:func:`~probavoid.planners.obstacles.looks_independent`)."""
        return looks_independent(stacked, self.drift_window)

    def erratic_movers(self, histories: list[FloatArray], dt: float) -> NDArray[np.bool_]:
        """``(N,)`` which obstacles are erratic movers *now* (module docstring), before the
        memory of earlier steps: seen at least 4 times, :meth:`erratic`, a mean move of at
        least ``handoff_speed * dt`` over the last ``drift_window`` moves, and one of those
        moves at least ``handoff_deg`` off their mean direction."""
        if not histories:
            return np.zeros(0, dtype=bool)
        return self._erratic_movers(*concat_histories(histories), dt)

    def _erratic_movers(
        self, points: FloatArray, starts: NDArray[np.intp], lengths: NDArray[np.intp],
        dt: float,
    ) -> NDArray[np.bool_]:  # fmt: skip
        """:meth:`erratic_movers` of the histories laid end to end
        (:func:`~probavoid.planners.base.concat_histories`)."""
        from probavoid._vecmath import SVML
        from probavoid.planners._obstacles_jit import erratic_movers

        # With measurement noise, a few moves cannot tell noise from motion: judge a full
        # window of them. Measurement noise of sigma makes moves scatter by 4 sigma^2 about
        # their mean (two positions' errors each, on two axes): only twice that is motion.
        least = 4 if self.info.position_noise == 0 else max(4, self.drift_window + 1)
        noise2 = 4.0 * self.info.position_noise**2
        return np.asarray(erratic_movers(
            points, starts, lengths, least, int(self.drift_window), self.handoff_speed * dt,
            math.radians(self.handoff_deg) - 1e-12, 2.0 * noise2, SVML))  # fmt: skip

    def _hand_off(self, histories: list[FloatArray], dt: float) -> bool:
        """Whether this step goes to the sampled MPC: some obstacle is an erratic mover now,
        or was one at the last step and is still tracked (its previous position is the last
        one an erratic mover was seen at). Call once per step: it keeps that memory."""
        points, starts, lengths = concat_histories(histories)
        movers = self._erratic_movers(points, starts, lengths, dt)
        ends = starts + lengths
        last = points[ends - 1].tolist()
        before = points[np.maximum(ends - 2, starts)].tolist()
        if self._movers:
            for i, (n, p) in enumerate(zip(lengths.tolist(), before, strict=True)):
                if n >= 2 and (p[0], p[1]) in self._movers:
                    movers[i] = True
        self._movers = {(p[0], p[1]) for p, m in zip(last, movers.tolist(), strict=True) if m}
        return bool(movers.any())

    def _drift_model(
        self,
        idx: NDArray[np.intp],
        stacked: FloatArray,
        hs: FloatArray,
        vel: FloatArray,
        cov: FloatArray,
    ) -> None:
        """Where the obstacle's moves look independent (an erratic walker), predict with
        their mean and scatter — a random walk with drift — instead of eq (1).

        Back-test on the observed moves ``M_k``: eq (1) predicted ``M_k`` by ``M_{k-1}``,
        the drift model by the mean of the moves before it. The obstacles whose drift
        prediction was better (a smaller squared error than eq (1)'s) are
        predicted at ``r + h mean(M)`` with covariance ``(h + h^2 / K) C``: ``C`` the
        population covariance of the last ``K`` moves (eq 7-14), ``h C`` the walk,
        ``h^2 C / K`` the uncertainty of the mean. Smooth walkers (pedestrians) keep eq (1)
        and the calibrated region."""
        moves = np.diff(stacked[:, -(self.drift_window + 1) :], axis=1)  # (n, K, 2)
        k_moves = moves.shape[1]
        use = self.erratic(stacked)
        if not np.any(use):
            return
        sel = idx[use]
        m = moves[use]
        mean = m.mean(axis=1)
        dev = m - mean[:, None]
        c = np.einsum("nki,nkj->nij", dev, dev) / k_moves
        grow = hs + hs * hs / k_moves
        vel[sel] = mean
        cov[sel] = grow[None, :, None, None] * c[:, None] + _EPS_COV * np.eye(2)

    # --- one step ------------------------------------------------------------------------

    def _fan(self, base: float, reach: float) -> FloatArray:
        """The moving steps ``(headings * speeds, 2)``: ``headings`` directions from angle
        ``base`` (radians), each at the speed fractions ``speeds`` of ``reach``."""
        ang = base + 2.0 * np.pi * np.arange(self.headings) / self.headings
        unit = np.stack([np.cos(ang), np.sin(ang)], -1)
        fracs = self.speeds if self.speed_modulation else (1.0,)
        return np.concatenate([unit * (reach * f) for f in fracs], axis=0)

    def candidates(self, x: FloatArray, goal: FloatArray, reach: float) -> FloatArray:
        """Candidate steps ``(C, 2)``: ``headings`` directions (the goal's first) × speeds,
        standing still (with speed modulation) and the goal itself when within reach."""
        to_goal = goal - x
        dist = float(np.hypot(*to_goal))
        base = math.atan2(to_goal[1], to_goal[0]) if dist > 0 else 0.0
        moving = self._fan(base, reach)
        steps = [moving]
        holds = [np.full(moving.shape[0], self.hold_m)]
        for extra in self.far_holds if self._room else ():
            steps.append(moving)
            holds.append(np.full(moving.shape[0], extra))
        if self.speed_modulation:
            steps.append(np.zeros((1, 2)))
            holds.append(np.full(1, self.hold_m))
        if 0 < dist <= reach:
            steps.append(to_goal[None])
            holds.append(np.full(1, self.hold_m))
        self._cand_hold = np.concatenate(holds)
        return np.concatenate(steps, axis=0)

    def _plan(
        self, x: FloatArray, goal: FloatArray, histories: list[FloatArray], dt: float
    ) -> FloatArray:
        info = self.info
        reach = info.speed * dt
        dist_goal = float(np.hypot(*(goal - x)))
        if dist_goal < self._best - self.progress_m:
            self._best = dist_goal
        if self._handed_off(x, goal, histories, dt):
            assert self._mpc is not None
            step = self._mpc._plan(x, goal, histories, dt) - x  # the inputs are checked
            self.steps += 1
            self._prev_step = step.copy()
            return np.asarray(x + step, dtype=np.float64)
        self._room = self._has_room(x, histories)
        cand = self.candidates(x, goal, reach)
        rep = np.zeros(cand.shape[0])
        viol = np.zeros(cand.shape[0])
        if histories:
            rep, viol = self._repulsion(x, goal, cand, histories, dt)
        cost = self._attraction(x, goal, cand, reach, dt) + self.gain * rep
        if self.ground_weight > 0:
            # Ground lost: how much farther from the goal than the best so far each step
            # ends, per v dt (0 for any step that keeps or regains the best).
            lost = np.maximum(np.hypot(*(x + cand - goal).T) - self._best - self.ground_m, 0.0)
            cost = cost + self.ground_weight * lost / max(reach, 1e-12)
        if self.smooth > 0:
            cost = cost + self.smooth * np.hypot(*(cand - self._prev_step).T) / max(reach, 1e-12)
        if self.safety:
            cost = cost + np.where(viol > 0, _VIOLATION * (1.0 + viol), 0.0)
        wall_clear = None
        if self._walls is not None:
            steps = np.arange(1.0, self.horizon_steps(dt) + 1.0)
            first = np.stack(np.broadcast_arrays(x, x + cand), axis=1)  # (C, 2, 2)
            wall_rep, wall_clear = self._wall_costs(
                x, self.rollout(x, goal, cand, steps, dt), first, dt
            )
            cost = cost + self.gain * wall_rep
        step = cand[pick(cost, wall_clear)]
        self.steps += 1
        self._prev_step = step.copy()
        x_next = x + step
        return np.asarray(x_next, dtype=np.float64)

    # --- a robot model: planning in its own commands -----------------------------------

    def command(
        self, state: ArrayLike, goal: ArrayLike, histories: Histories, dt: float | None = None
    ) -> FloatArray:
        """The command ``(2,)`` for the episode's robot model, planned in the model's own
        commands (module docstring, "A robot model"); without a model, :meth:`plan`'s next
        position. ``state``: ``(5,)`` ``[x, y, theta, v, omega]``."""
        model = self.info.robot_model
        if model is None:
            return super().command(state, goal, histories, dt)
        s, g, hist, step_dt = command_inputs(state, goal, histories, dt, self.info.dt)
        return self._command(model, s, g, hist, step_dt)

    def model_candidates(
        self, model: RobotModel, state: FloatArray, goal: FloatArray, dt: float
    ) -> FloatArray:
        """The first commands ``(C, 2)`` of the candidates for ``model`` at ``state (5,)``,
        in blocks of one hold each: the model's lattice of ``len(speeds) + 1`` speeds ×
        ``headings + 1`` turn rates (or directions), its current command, braking and going
        straight (:func:`~probavoid.planners.lookahead.first_commands`), held for
        ``hold_m``, and the tracking law straight at the goal from the start (the
        counterpart of the goal itself, held for its first step only); while there is
        room, the same block again for each of ``far_hold_m``. Sets ``_cand_hold`` (metres)
        and ``_block`` (the rows of a block)."""
        lattice = first_commands(model, state, dt, len(self.speeds) + 1, self.headings + 1)
        block = np.concatenate([lattice, model.track(state, goal, dt)[None]], axis=0)
        holds = [self.hold_m, *(self.far_holds if self._room else ())]
        per_block = [np.append(np.full(lattice.shape[0], h), 0.0) for h in holds]
        self._cand_hold = np.concatenate(per_block)
        self._block = block.shape[0]
        return np.tile(block, (len(holds), 1))

    def _command(
        self,
        model: RobotModel,
        state: FloatArray,
        goal: FloatArray,
        histories: list[FloatArray],
        dt: float,
    ) -> FloatArray:
        """:meth:`_plan` in the model's commands: the same critics on the model's rollouts."""
        x = state[:2]
        reach = self.info.speed * dt
        dist_goal = float(np.hypot(*(goal - x)))
        if dist_goal < self._best - self.progress_m:
            self._best = dist_goal
        if self._handed_off(x, goal, histories, dt):
            assert self._mpc is not None
            command = self._mpc.model_command(model, state, goal, histories, dt)
            self.steps += 1
            moved = self._mpc.first_position  # the plan's own first step, if it was kept
            if moved is None:
                moved = model.step(state, command, dt)[:2]
            self._prev_step = np.array(moved - x, dtype=np.float64)
            return np.array(command, dtype=np.float64)
        self._room = self._has_room(x, histories)
        if type(model) is Unicycle and self._walls is None:  # compiled, the same numbers
            return self._unicycle_command(model, state, goal, histories, dt)
        first = self.model_candidates(model, state, goal, dt)  # (C, 2)
        steps = self.horizon_steps(dt)
        hold = self.hold_steps(dt, steps, self._cand_hold)
        # One batch: the candidates' rollouts, and each first command of a block for one
        # step followed by the tracking law (the attraction's time to the goal).
        c, b = first.shape[0], self._block
        both = command_rollouts(model, state, goal, np.concatenate([first, first[:b]]),
                                np.concatenate([hold, np.ones(b)]), steps, dt)  # fmt: skip
        path = both[:c, 1:, :2]
        delta = path[:, 0] - x  # (C, 2) the first step's displacement
        sweep = first_step_path(model, state, first, dt, SAFETY_SAMPLES)  # (C, S + 1, 2)
        done = arrived(path, goal, self.info.robot_radius)  # (C, H)
        cost = np.tile(self._model_attraction(both[c:, 1:, :2], x, goal, reach), c // b)
        if histories:
            hs = self.horizon_samples(steps)
            pos, vel, cov, _, disc_c, disc_r = self.obstacle_regions(histories, hs, dt)
            at = hs.astype(np.intp) - 1
            sampled = path[:, at]
            rep = self._region_repulsion(sampled, hs, pos, vel, cov, dt,
                                         arrived(sampled, goal, self.info.robot_radius))
            cost = cost + self.gain * rep
            if self.safety:
                from probavoid.planners._field_jit import sweep_violation

                ts = np.arange(sweep.shape[1], dtype=np.float64) / (sweep.shape[1] - 1)
                viol = sweep_violation(np.ascontiguousarray(sweep), np.ascontiguousarray(pos),
                                       np.ascontiguousarray(disc_c), ts,
                                       np.ascontiguousarray(disc_r), float(self._need()))
                cost = cost + np.where(viol > 0, _VIOLATION * (1.0 + viol), 0.0)
        if self.ground_weight > 0:
            lost = np.maximum(np.hypot(*(x + delta - goal).T) - self._best - self.ground_m, 0.0)
            cost = cost + self.ground_weight * lost / max(reach, 1e-12)
        if self.smooth > 0:
            cost = cost + self.smooth * np.hypot(*(delta - self._prev_step).T) / max(reach, 1e-12)
        wall_clear = None
        if self._walls is not None:
            wall_rep, wall_clear = self._wall_costs(x, path, sweep, dt, done)
            cost = cost + self.gain * wall_rep
        best = pick(cost, wall_clear)
        command, step = first[best], delta[best]
        self.steps += 1
        self._prev_step = np.array(step, dtype=np.float64)
        return np.array(command, dtype=np.float64)

    def _unicycle_command(
        self, model: Unicycle, state: FloatArray, goal: FloatArray,
        histories: list[FloatArray], dt: float,
    ) -> FloatArray:  # fmt: skip
        """:meth:`_command`'s field step for a unicycle without walls: the candidates, their
        rollouts, first-step arcs and attraction in one compiled call
        (:func:`probavoid.planners._field_jit.unicycle_candidates`), the regions as ever,
        the costs combined and the cheapest taken in another
        (:func:`~probavoid.planners._field_jit.field_choice`)."""
        from probavoid._vecmath import SVML
        from probavoid.planners._field_jit import (
            field_choice,
            sweep_violation,
            unicycle_candidates,
        )
        from probavoid.robot.models import _MAX_CHORDS

        x = state[:2]
        reach = self.info.speed * dt
        steps = self.horizon_steps(dt)
        hs = self.horizon_samples(steps)
        holds = np.array([self.hold_m, *(self.far_holds if self._room else ())])
        lattice = np.ascontiguousarray(
            model._lattice(state, dt, len(self.speeds) + 1, self.headings + 1), dtype=np.float64)
        first, delta, cost, sweep, sampled, done, need = unicycle_candidates(
            state, goal, lattice, holds, reach, dt, unicycle_limits(model), steps,
            hs.astype(np.intp) - 1, self.info.robot_radius, SAFETY_SAMPLES, 1e-3,
            float(_MAX_CHORDS), self.idle, SVML)  # fmt: skip
        if not need <= _MAX_CHORDS:
            raise ValueError(f"tolerance: 0.001 m needs more than {_MAX_CHORDS} chords "
                             "for this step")
        rep = viol = cost  # placeholders, unread without obstacles (viol: without safety)
        if histories:
            pos, vel, cov, top, disc_c, disc_r = self._uncapped_regions(histories, hs, dt)
            rep = self._compiled_repulsion(sampled, hs, pos, vel, cov, top, dt, done)
            if self.safety:
                ts = np.arange(sweep.shape[1], dtype=np.float64) / (sweep.shape[1] - 1)
                viol = sweep_violation(sweep, np.ascontiguousarray(pos),
                                       np.ascontiguousarray(disc_c), ts,
                                       np.ascontiguousarray(disc_r), float(self._need()))
        best = field_choice(cost, rep, float(self.gain), viol, bool(self.safety), _VIOLATION,
                            x, delta, goal, float(self._best), float(self.ground_m),
                            float(self.ground_weight), float(self.smooth), self._prev_step,
                            reach, bool(histories))  # fmt: skip
        self.steps += 1
        self._prev_step = np.array(delta[best])
        return np.array(first[best])

    def _handed_off(
        self, x: FloatArray, goal: FloatArray, histories: list[FloatArray], dt: float
    ) -> bool:
        """Whether the sampled MPC plans this step (an erratic mover is tracked, or the
        watchdog's deadline is within its horizon: the module docstring), decided before
        the field is computed, so a step handed off costs the MPC's time alone. If not,
        the MPC's watchdog clock runs on. Sets ``mode`` and counts ``mpc_steps``."""
        if self._mpc is None:
            return False
        erratic = bool(histories) and self._hand_off(histories, dt)
        late = self.handoff_late and self._mpc.deadline_near(x, goal, dt)
        if histories and (erratic or late):
            self.mode = "mpc"
            self.mpc_steps += 1
            return True
        self._mpc.note_progress(x, goal)
        self.mode = "field"
        return False

    def _has_room(self, x: FloatArray, histories: list[FloatArray]) -> bool:
        """Room to commit to the far holds: every obstacle farther than ``far_m``."""
        return bool(self.far_holds) and all(
            np.hypot(*(h[-1] - x)) > self.far_m for h in histories
        )

    def _attraction(
        self, x: FloatArray, goal: FloatArray, cand: FloatArray, reach: float, dt: float
    ) -> FloatArray:
        """``1 -`` the progress of each candidate step towards the goal, in units of ``v dt``, plus
        ``idle`` times the speed not used: a full step at the goal costs 0, standing
        still ``1 + idle``, a sidestep about 1, so the robot detours rather than waits
        unless waiting is much safer."""
        to_goal = goal - x
        d0 = float(np.hypot(*to_goal))
        norms = np.hypot(*cand.T)
        idle = self.idle * (1.0 - np.minimum(norms / reach, 1.0))
        if d0 == 0:
            return np.asarray(norms / reach, dtype=np.float64)
        progress = (d0 - np.hypot(*(x + cand - goal).T)) / reach
        return np.asarray(1.0 - progress + idle, dtype=np.float64)

    def _model_attraction(
        self, togo: FloatArray, x: FloatArray, goal: FloatArray, reach: float
    ) -> FloatArray:
        """:meth:`_attraction` for a robot model: one step of the candidate plus the steps
        the tracking law then takes to the goal (``togo (C, K + 1, 2)``: the positions from
        the end of the first step on; :func:`~probavoid.planners.lookahead.arrival_steps`),
        less the ``d_0 / (v dt)`` steps of driving straight at the goal at full speed from
        here, plus ``idle`` times the first step's speed not used. For a holonomic robot
        this is ``1 - progress`` exactly (the tracking law drives straight at the goal); a
        robot that must turn before it can drive pays for the turning, so it turns
        towards the goal rather than away."""
        d0 = float(np.hypot(*(goal - x)))
        first = np.hypot(*(togo[:, 0] - x).T)
        idle = self.idle * (1.0 - np.minimum(first / reach, 1.0))
        return np.asarray(1.0 + arrival_steps(togo, goal, reach) - d0 / reach + idle)

    def hold_steps(self, dt: float, steps: int, hold_m: ArrayLike | None = None) -> FloatArray:
        """Steps of the rollout that keep the candidate velocity, at least 1 and at most
        ``steps``, for each hold (metres; default ``hold_m``), as floats of ``hold_m``'s
        shape."""
        h = np.asarray(self.hold_m if hold_m is None else hold_m, dtype=np.float64)
        per_step = np.ceil(h / (self.info.speed * dt) - 1e-9)
        return np.asarray(np.minimum(float(steps), np.maximum(1.0, per_step)), dtype=np.float64)

    def rollout(
        self, x: FloatArray, goal: FloatArray, cand: FloatArray, horizons: ArrayLike, dt: float
    ) -> FloatArray:
        """The robot's positions ``(C, H, 2)`` at the ``horizons (H,)`` (steps) for each
        candidate: ``x + h delta`` for the first ``hold_steps``, then straight at the goal
        at full speed (stopping on it)."""
        hs = np.asarray(horizons, dtype=np.float64).reshape(-1)
        cand_hold = self._cand_hold
        if cand_hold is None or cand_hold.shape[0] != cand.shape[0]:
            cand_hold = np.full(cand.shape[0], self.hold_m)
        hold = self.hold_steps(dt, int(hs[-1]), cand_hold)[:, None]
        first = x[None, None, :] + np.minimum(hs[None, :], hold)[..., None] * cand[:, None, :]
        if np.all(hold >= hs[-1]):
            return np.asarray(first, dtype=np.float64)
        x1 = x[None, :] + hold * cand  # (C, 2)
        to_goal = goal[None, :] - x1
        dist = np.hypot(*to_goal.T)
        unit = to_goal / np.where(dist > 0, dist, 1.0)[:, None]
        reach = self.info.speed * dt
        travel = np.minimum(np.maximum(hs[None, :] - hold, 0.0) * reach, dist[:, None])
        return np.asarray(first + travel[..., None] * unit[:, None, :], dtype=np.float64)

    def _repulsion(
        self,
        x: FloatArray,
        goal: FloatArray,
        cand: FloatArray,
        histories: list[FloatArray],
        dt: float,
    ) -> tuple[FloatArray, FloatArray]:
        """Summed bounded repulsion ``(C,)`` and first-step safety violation ``(C,)``."""
        hs = self.horizon_samples(self.horizon_steps(dt))
        pos, vel, cov, top, disc_c, disc_r = self._uncapped_regions(histories, hs, dt)
        # Look-ahead: the robot's rollout (the candidate velocity for hold steps, then
        # straight to the goal).
        path = self.rollout(x, goal, cand, hs, dt)  # (C, H, 2)
        rep = self._compiled_repulsion(np.ascontiguousarray(path), hs, pos, vel, cov, top, dt)
        # Safety, worst case over the first step: the obstacle may end anywhere in its
        # reach disc (centre p + c, radius r); the robot's swept distance must keep both
        # radii plus safe_margin: min_t |rel0 + t (delta - c)| - t r >= R, sampled.
        rel0 = x[None, :] - pos  # (N, 2)
        ts = np.arange(0, SAFETY_SAMPLES + 1, dtype=np.float64) / SAFETY_SAMPLES
        sweep = rel0[None, :, None, :] + ts[None, None, :, None] * (
            cand[:, None, None, :] - disc_c[None, :, None, :]
        )
        dist = np.hypot(sweep[..., 0], sweep[..., 1])
        return rep, self._violation(dist, ts, disc_r, self._need())

    def _need(self) -> float:
        """The first-step check's clearance: both radii (with ``inflate``) plus
        ``safe_margin``."""
        info = self.info
        r_sum = info.robot_radius + info.obstacle_radius if self.inflate else 0.0
        return r_sum + self.safe_margin

    def _region_repulsion(
        self,
        path: FloatArray,
        hs: FloatArray,
        pos: FloatArray,
        vel: FloatArray,
        cov: FloatArray,
        dt: float,
        done: NDArray[np.bool_] | None = None,
    ) -> FloatArray:
        """``(C,)``: ``sum_i max_h w_h phi(d_ih)`` for the robot at ``path (C, H, 2)`` at the
        horizons ``hs (H,)`` against the regions of :meth:`obstacle_regions` (``pos, vel
        (N, 2)``, ``cov (N, H, 2, 2)``), inflated by both radii plus ``margin`` and stretched
        forward into the capsule; the positions ``done (C, H)`` do not count."""
        from probavoid.planners._field_jit import region_repulsion

        info = self.info
        r_sum = info.robot_radius + info.obstacle_radius if self.inflate else 0.0
        radius = r_sum + self.margin
        # The obstacle region is centred on p + h v.
        q_inv = _inverse_2x2(inflated_shape(cov, self.k, radius))  # (N, H, 2, 2)
        centre = pos[:, None, :] + hs[None, :, None] * vel[:, None, :]  # (N, H, 2)
        # The clearance of a point at the centre: minus the region's major semi-axis.
        at_centre = -np.sqrt(1.0 / np.max(np.linalg.eigvalsh(q_inv), axis=-1))  # (N, H)
        # With pass_behind, the region at h is stretched forward along the predicted
        # motion into a capsule: where the obstacle will be while the robot drives ahead_m
        # metres. Crossing its path ahead of it costs more than crossing where it has been.
        capsule = bool(self.pass_behind and self.ahead_m > 0)
        v2 = np.square(vel).sum(-1)  # (N,)
        weighted = bool(self.time_weight)
        masked = done is not None
        return np.asarray(region_repulsion(
            np.ascontiguousarray(path, dtype=np.float64), np.ascontiguousarray(centre),
            np.ascontiguousarray(vel, dtype=np.float64), np.ascontiguousarray(q_inv),
            np.ascontiguousarray(at_centre), capsule, self.ahead_m / (info.speed * dt),
            np.where(v2 > 0, v2, 1.0), float(self.influence), max(float(radius), 1e-9),
            bool(self.bounded), self._weights(hs, dt) if weighted else hs,
            weighted, np.ascontiguousarray(done) if masked else np.zeros((1, 1), dtype=bool),
            masked,
        ), dtype=np.float64)  # (C,)  # fmt: skip

    def _compiled_repulsion(
        self, path: FloatArray, hs: FloatArray, pos: FloatArray, vel: FloatArray,
        cov: FloatArray, top: FloatArray, dt: float, done: NDArray[np.bool_] | None = None,
    ) -> FloatArray:  # fmt: skip
        """:meth:`_region_repulsion` of :meth:`_uncapped_regions`' regions (the reach cap
        applied here), what depends on the obstacles alone compiled too
        (:func:`probavoid.planners._field_jit.region_shapes`; the clearance at a centre
        from numpy's ``eigvalsh`` where the compiled eigenvalue is not LAPACK's)."""
        from probavoid.planners._field_jit import (
            EIGVALSH_EXACT,
            region_repulsion,
            region_shapes,
        )
        from probavoid.region import MINOR_AXIS_RATIO

        info = self.info
        r_sum = info.robot_radius + info.obstacle_radius if self.inflate else 0.0
        radius = r_sum + self.margin
        q_inv, centre, at_centre, v2_safe = region_shapes(
            np.ascontiguousarray(pos), np.ascontiguousarray(vel), np.ascontiguousarray(cov),
            hs, np.ascontiguousarray(top), float(self.k), bool(self.reach_cap), float(radius),
            _EPS_COV, MINOR_AXIS_RATIO)  # fmt: skip
        if not EIGVALSH_EXACT:
            at_centre = -np.sqrt(1.0 / np.max(np.linalg.eigvalsh(q_inv), axis=-1))
        weighted = bool(self.time_weight)
        return np.asarray(region_repulsion(
            path, centre, vel, q_inv, at_centre, bool(self.pass_behind and self.ahead_m > 0),
            self.ahead_m / (info.speed * dt), v2_safe, float(self.influence),
            max(float(radius), 1e-9), bool(self.bounded),
            self._weights(hs, dt) if weighted else hs, weighted,
            np.zeros((1, 1), dtype=bool) if done is None else done, done is not None,
        ), dtype=np.float64)  # (C,)  # fmt: skip

    def _weights(self, hs: FloatArray, dt: float) -> FloatArray:
        """``w_h = exp(-(h - 1) v dt / tau_m)`` at the horizons ``hs (H,)``."""
        return np.asarray(np.exp(-(hs - 1.0) * self.info.speed * dt / self.tau_m))

    # --- walls ---------------------------------------------------------------------------

    def _wall_costs(
        self,
        x: FloatArray,
        path: FloatArray,
        first_path: FloatArray,
        dt: float,
        done: NDArray[np.bool_] | None = None,
    ) -> tuple[FloatArray, FloatArray]:
        """The wall critic (module docstring): the bounded cost ``(C,)`` of each rollout
        ``path (C, H, 2)`` (every step from ``x``) and each first step's clearance ``(C,)``
        along ``first_path (C, S + 1, 2)`` less the robot's radius and ``safe_margin``
        (negative: it touches a wall)."""
        walls = self._walls
        assert walls is not None
        radius = self.info.robot_radius + self.margin
        # Where each step ends, or the swept clearance of a step that touches or crosses
        # a wall (a thin wall between two positions).
        swept = step_wall_clearance(walls, x, path)  # (C, H)
        clear = np.where(swept <= 0, swept, walls.distance(path)) - radius
        phi = bounded_repulsion(clear, self.influence, radius, self.bounded)
        if self.time_weight:
            phi = phi * self._weights(np.arange(1.0, path.shape[1] + 1.0), dt)
        if done is not None:
            phi = np.where(done, 0.0, phi)
        need = self.info.robot_radius + self.safe_margin
        return phi.max(axis=-1), first_step_wall_clearance(walls, first_path, need)

    @staticmethod
    def _violation(dist: FloatArray, ts: FloatArray, disc_r: FloatArray, need: float) -> FloatArray:
        """Shortfall ``(C,)`` of the clearance against reach discs growing as ``ts r``,
        per ``need`` and obstacle, summed over the obstacles."""
        gap = dist - ts[None, None, :] * disc_r[None, :, None]
        worst = gap.min(axis=-1)  # (C, N)
        return np.asarray(np.clip((need - worst) / max(need, 1e-9), 0.0, None).sum(axis=-1))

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
