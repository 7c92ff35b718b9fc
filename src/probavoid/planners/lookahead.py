"""What the look-ahead planners (``predictive``, ``sampled``) share when the robot has a
motion model and when there are walls — in the shape of Nav2's MPPI controller: a motion
model turns commands into trajectories under the robot's limits, a batch of candidates, and
critics that each score every candidate at once.

Motion model and candidates
---------------------------
- :func:`first_commands`: the candidates' first commands are the model's own: a lattice of
  commands reachable in one step under every limit
  (:meth:`probavoid.robot.RobotModel.control_set`: for a unicycle ``n_v`` speeds from its
  least to its greatest × ``n_w`` turn rates, for a holonomic robot ``n_v`` speeds × ``n_w``
  directions), the current command, braking as hard as allowed and going straight. Every
  row is admissible, so the command a planner picks is.
- :func:`command_rollouts`: each first command held for its hold (steps), then the
  tracking law straight at the goal (:meth:`~probavoid.robot.RobotModel.track` with the goal
  as the target: as fast as the limits allow, turning towards it, stopping on it), every
  command clipped at the state it is applied in and integrated exactly by the model
  (``rollout(clip=True)``, with the tracking law closing the loop after the hold). It is the
  model's counterpart of the holonomic rollouts ``x + h delta`` then straight at the goal.
- :func:`first_step_path`: the points of each candidate's first step, exact on its path
  (arcs in chords within 1 mm, at least ``samples`` of them), for the first-step checks.

Critics: the walls (the static map, :class:`probavoid.world.StaticMap`)
---------------------------------------------------------------------
- **first step, hard** (:func:`first_step_wall_clearance`, :func:`pick`): a candidate whose
  first step's path comes within the robot's radius plus a margin of a wall (swept, exact
  along the chords: :meth:`~probavoid.world.StaticMap.path_clearance`) loses to any that
  does not; when every candidate does, the one that keeps farthest from the walls is taken.
- **over the horizon** (:func:`step_wall_clearance`): the swept clearance of each step of
  each rollout, which ``predictive`` turns into a bounded cost and ``sampled`` into a
  certain hit (their module docstrings).

Shapes: candidates ``C`` first, then steps; a state is ``(5,) = [x, y, theta, v, omega]``.
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from probavoid._checks import as_float_array, as_points, positive
from probavoid.planners.base import Histories, _as_history_list
from probavoid.robot import STATE_SIZE, Unicycle, chord_samples

if TYPE_CHECKING:
    from probavoid.robot import RobotModel
    from probavoid.world import StaticMap

__all__ = [
    "arrival_steps",
    "arrived",
    "command_inputs",
    "command_rollouts",
    "first_commands",
    "first_step_path",
    "first_step_wall_clearance",
    "pick",
    "step_wall_clearance",
    "unicycle_limits",
    "walls_of",
]

FloatArray = NDArray[np.float64]
#: Metres: a step from within the walls' margin that keeps its distance passes the first-step
#: check despite rounding between the point and the swept distance.
_ROUNDING = 1e-9


def walls_of(static: StaticMap | None) -> StaticMap | None:
    """The map a planner must avoid: ``None`` for no map or an empty one."""
    return None if static is None or static.is_empty else static


def command_inputs(
    state: ArrayLike, goal: ArrayLike, histories: Histories, dt: float | None, default_dt: float
) -> tuple[FloatArray, FloatArray, list[FloatArray], float]:
    """The checked inputs of :meth:`probavoid.planners.Planner.command`: the state ``(5,)``,
    the goal ``(2,)``, the histories as a list of ``(T_i, 2)`` and the step (``dt``, or
    ``default_dt`` for ``None``); a bad one is a ``ValueError`` that names it."""
    s = as_float_array(state, "state")
    if s.shape != (STATE_SIZE,) or not np.isfinite(s).all():
        raise ValueError(f"state: expected 5 finite numbers [x, y, theta, v, omega], got {s.shape}")
    g = as_points(goal, "goal")
    if g.shape != (2,):
        raise ValueError(f"goal: expected shape (2,), got {g.shape}")
    step = default_dt if dt is None else positive(dt, "dt")
    return s, g, _as_history_list(histories), step


# --- motion model and candidates ---------------------------------------------------------


def first_commands(
    model: RobotModel, state: FloatArray, dt: float, n_v: int, n_w: int
) -> FloatArray:
    """``(n_v * n_w + 3, 2)`` admissible first commands at ``state (5,)``: the model's
    :meth:`~probavoid.robot.RobotModel.control_set`."""
    return np.asarray(model.control_set(state, dt, n_v, n_w), dtype=np.float64)


def command_rollouts(
    model: RobotModel,
    state: FloatArray,
    goal: FloatArray,
    first: FloatArray,
    hold: FloatArray,
    steps: int,
    dt: float,
) -> FloatArray:
    """``(C, steps + 1, 5)``: the states of each candidate from ``state`` (``(5,)``, or
    ``(C, 5)`` one each), the first being ``state``: ``first (C, 2)`` held for ``hold (C,)``
    steps (0: none), then the tracking law straight at ``goal (2,)``; every command clipped
    at the state it is applied in, so the states' ``v, omega`` are the commands applied."""
    c = first.shape[0]
    out = np.empty((c, steps + 1, state.shape[-1]))
    s = np.array(np.broadcast_to(state, (c, state.shape[-1])))
    out[:, 0] = s
    target = np.broadcast_to(goal, (c, 2))
    # Checked once here; inside the loop the model's own hooks (what track and advance call
    # after checking), on states the model itself made: finite for finite inputs.
    s, first, h = model._inputs(s, first, dt)
    model._inputs(s, target, h, name="goal")
    if type(model) is Unicycle:
        return _unicycle_rollouts(model, s, first, hold, target, steps, h, out)
    for k in range(steps):
        held = k < hold
        if np.all(held):
            u = first
        elif not np.any(held):
            u = model._track(s, target, h)
        else:
            u = first.copy()
            u[~held] = model._track(s[~held], target[~held], h)
        s = model._step(s, model._clip(s, u, h), h)
        out[:, k + 1] = s
    return out


def _unicycle_rollouts(
    model: Unicycle, s: FloatArray, first: FloatArray, hold: FloatArray, target: FloatArray,
    steps: int, dt: float, out: FloatArray,
) -> FloatArray:  # fmt: skip
    """:func:`command_rollouts` for a unicycle, compiled
    (:func:`probavoid.robot._arc_jit.unicycle_rollouts`: numpy's arithmetic, bit for bit)."""
    from probavoid._vecmath import SVML
    from probavoid.robot._arc_jit import unicycle_rollouts

    limits = unicycle_limits(model)
    first = np.ascontiguousarray(first, dtype=np.float64)
    goal = np.ascontiguousarray(target[0], dtype=np.float64)
    c = s.shape[0]
    hold = np.ascontiguousarray(np.broadcast_to(np.asarray(hold, dtype=np.float64), (c,)))
    unicycle_rollouts(out, first, hold, goal, dt, limits, steps, SVML)
    return out


@functools.lru_cache(maxsize=64)
def unicycle_limits(model: Unicycle) -> FloatArray:
    """The compiled kernels' limits of a unicycle (:mod:`probavoid.robot._arc_jit`):
    ``v_min, v_max, w_max, a_max, alpha_max``, ``nan`` for no limit (read-only)."""
    nan = float("nan")
    out = np.array([model.v_min, model.v_max, model.w_max,
                    nan if model.a_max is None else model.a_max,
                    nan if model.alpha_max is None else model.alpha_max])  # fmt: skip
    out.flags.writeable = False
    return out


def first_step_path(
    model: RobotModel, state: FloatArray, first: FloatArray, dt: float, samples: int
) -> FloatArray:
    """``(C, S + 1, 2)``: points along each first step, at equal fractions of it, exact on the
    path; ``S`` is at least ``samples`` and keeps the chords within 1 mm of an arc
    (:func:`probavoid.robot.chord_samples`)."""
    if type(model) is Unicycle and state.shape == (STATE_SIZE,):  # compiled, the same numbers
        from probavoid.robot._arc_jit import arc_points, chord_need
        from probavoid.robot.models import _MAX_CHORDS

        u = np.ascontiguousarray(first, dtype=np.float64)
        need = chord_need(u, float(dt), 1e-3)
        if not need <= _MAX_CHORDS:
            raise ValueError(f"tolerance: 0.001 m needs more than {_MAX_CHORDS} chords "
                             "for this step")
        s = max(int(samples), max(1, math.ceil(need)) if u.shape[0] else 1)
        x = np.ascontiguousarray(state, dtype=np.float64)
        return np.asarray(arc_points(x, u, float(dt), s))
    s = max(int(samples), chord_samples(model, first, dt))
    return np.asarray(model.positions(state, first, dt, s), dtype=np.float64)


def arrival_steps(path: FloatArray, goal: FloatArray, reach: float) -> FloatArray:
    """``(C,)``: how many steps of ``reach`` metres each rollout ``path (C, K + 1, 2)``
    (its first position its start) takes to the goal, ``sum_{k < K} min(d_k / reach, 1) +
    d_K / reach`` with ``d_k`` its distance to ``goal`` after ``k`` steps: a step counts
    whole while the goal is a step or more away, the part it needs of one when it is
    nearer, and what is left at the end as if driven straight at full speed. Straight at
    the goal at full speed from ``d_0`` this is ``d_0 / reach``; a step spent turning on the
    spot costs one more."""
    d = np.hypot(path[..., 0] - goal[0], path[..., 1] - goal[1]) / reach  # (C, K + 1)
    return np.asarray(np.minimum(d[:, :-1], 1.0).sum(axis=1) + d[:, -1], dtype=np.float64)


def arrived(path: FloatArray, goal: FloatArray, radius: float) -> NDArray[np.bool_]:
    """``(C, H)``: the positions of each rollout ``path (C, H, 2)`` after it has come within
    ``radius`` of ``goal (2,)`` (the suites end an episode there: the robot's radius,
    CrowdSim's rule), which its critics no longer score; the arrival itself still counts."""
    near = np.hypot(path[..., 0] - goal[0], path[..., 1] - goal[1]) <= radius
    before = np.logical_or.accumulate(near, axis=1)
    return np.concatenate([np.zeros((path.shape[0], 1), dtype=bool), before[:, :-1]], axis=1)


# --- critics: the walls -------------------------------------------------------------------


def first_step_wall_clearance(walls: StaticMap, path: FloatArray, need: float) -> FloatArray:
    """``(C,)``: the least clearance from the walls along each first step's ``path
    (C, S + 1, 2)`` (swept, exact along its chords, all starting at the same point) less
    ``need`` (the robot's radius plus a margin): negative for a step that touches a wall.
    A robot already nearer than ``need`` needs only not to come nearer (to rounding)."""
    start = float(walls.distance(path[0, 0]))
    need = min(need, start - _ROUNDING)
    return np.asarray(walls.path_clearance(path) - need, dtype=np.float64)


def step_wall_clearance(walls: StaticMap, start: FloatArray, path: FloatArray) -> FloatArray:
    """``(C, H)``: the least clearance from the walls over each step of each rollout — the
    straight motion from ``start`` (``(2,)`` or ``(C, 2)``) to ``path[:, 0]``, then from each
    position of ``path (C, H, 2)`` to the next (swept, exact: a rollout that crosses a thin
    wall between two positions gets 0)."""
    c = path.shape[0]
    first = np.broadcast_to(np.reshape(start, (-1, 1, 2)), (c, 1, 2))
    prev = np.concatenate([first, path[:, :-1]], axis=1)
    return np.asarray(walls.swept_clearance(prev, path), dtype=np.float64)


def pick(cost: FloatArray, wall_clear: FloatArray | None) -> int:
    """The index of the cheapest candidate ``cost (C,)`` among those whose first step keeps
    off the walls (``wall_clear (C,) >= 0``; ``None``: no walls); when none does, the one of
    most clearance."""
    if wall_clear is None:
        return int(np.argmin(cost))
    ok = wall_clear >= 0
    if not ok.any():
        return int(np.argmax(wall_clear))
    return int(np.argmin(np.where(ok, cost, np.inf)))
