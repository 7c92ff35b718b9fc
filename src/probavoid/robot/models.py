"""Robot motion models — holonomic, unicycle, differential drive, CrowdNav's unicycle — with
one interface, vectorised over any leading batch dimensions (episodes x candidates x ...).

State ``(..., 5) = [x, y, theta, v, omega]``: metres, radians (wrapped to ``(-pi, pi]``), and
the command applied over the last step as a speed (m/s) and a turn rate (rad/s) — what the
acceleration limits are relative to and what :func:`limits_report` reads. A command is
``(..., 2)`` in the model's own terms (``(vx, vy)``, ``(v, omega)`` or CrowdNav's ``(v, r)``).
State and command batches broadcast against each other.

Every model (:class:`RobotModel`):

- ``clip(state, command, dt)`` — the nearest command within every limit (speed, turn rate,
  per-step acceleration relative to the state's ``v, omega``, the wheel diamond);
- ``step(state, command, dt)`` — the exact motion under a command it takes as admissible (it
  does not clip: a native planner's command is applied as given); ``advance`` = ``step`` of
  ``clip``; ``rollout`` = repeated ``step`` (or ``advance`` with ``clip=True``);
- ``positions(state, command, dt, samples)`` — points along the step, exact on the arc, for
  swept collision checks; :func:`chord_samples` says how many keep the chords within a
  tolerance of the arc;
- ``control_set(state, dt, n_v, n_w)`` — a lattice of admissible commands for samplers;
- ``track(state, target, dt)`` — the one tracking law (:mod:`probavoid.robot.tracking`).

Limits are checked where the model is built: an error names the field
(``w_max: must be finite and > 0, got -1``). A coupled limit (the holonomic speed disc, the
wheel diamond) holds to within a relative ``1e-12`` of rounding; the interval limits (speed,
turn rate, per-step changes) hold exactly as floating-point comparisons.

When the state's own ``v, omega`` lie outside the speed limits by more than one step's
acceleration allows (an inadmissible initial state: the limits cannot all hold), the speed
limits win: ``clip`` returns the command within them nearest to the state's current one.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from probavoid._checks import as_float_array, as_points, positive, positive_int
from probavoid.robot import kinematics as kin
from probavoid.robot.tracking import bearing, forward_speed, target_velocity

__all__ = [
    "ROBOT_MODELS",
    "STATE_SIZE",
    "CrowdNavUnicycle",
    "DiffDrive",
    "Holonomic",
    "LimitsReport",
    "RobotModel",
    "Unicycle",
    "DEFAULT_TRACK_WIDTH",
    "DEFAULT_W_MAX",
    "chord_samples",
    "chord_samples_each",
    "default_limits",
    "limits_report",
    "make_robot_model",
    "robot_model_limits",
    "robot_state",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

STATE_SIZE = 5
#: A command within this relative distance of a coupled limit (disc, diamond) counts as on it,
#: so that ``clip`` is idempotent despite rounding.
_COUPLED_RTOL = 1e-12
#: Commands are capped at this magnitude per component before a projection, so that its
#: arithmetic stays finite; anything this large is far outside every limit anyway.
_HUGE = 1e100
#: The most chords :func:`chord_samples` hands out.
_MAX_CHORDS = 1_000_000


# ---------------------------------------------------------------------------------------------
# inputs


def _as_state(state: ArrayLike, name: str = "state") -> FloatArray:
    arr = as_float_array(state, name)
    if arr.ndim < 1 or arr.shape[-1] != STATE_SIZE:
        raise ValueError(
            f"{name}: expected shape (..., 5) = [x, y, theta, v, omega], got {arr.shape}"
        )
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}: contains NaN or infinite values")
    return arr


def _as_dt(dt: float) -> float:
    return positive(dt, "dt")


def _check_broadcast(state: FloatArray, other: FloatArray, name: str, tail: int) -> None:
    try:
        np.broadcast_shapes(state.shape[:-1], other.shape[: other.ndim - tail])
    except ValueError:
        raise ValueError(
            f"{name}: shape {other.shape} does not broadcast against state {state.shape}"
        ) from None


def _batch(s: FloatArray, u: FloatArray) -> tuple[int, ...]:
    """The broadcast batch shape of a state ``(..., 5)`` and a command ``(..., 2)``."""
    a, b = s.shape[:-1], u.shape[:-1]
    return a if a == b else np.broadcast_shapes(a, b)


def _pair(a: ArrayLike, b: ArrayLike, batch: tuple[int, ...] = ()) -> FloatArray:
    """``(..., 2)`` from two arrays that broadcast against each other and ``batch``."""
    a, b = np.asarray(a), np.asarray(b)
    shape = a.shape if a.shape == b.shape and (not batch or batch == a.shape) else \
        np.broadcast_shapes(a.shape, b.shape, batch)
    out = np.empty(shape + (2,))
    out[..., 0] = a
    out[..., 1] = b
    return out


def _optional_positive(obj: object, name: str) -> None:
    value = getattr(obj, name)
    if value is not None:
        object.__setattr__(obj, name, positive(value, name))


def _set_positive(obj: object, name: str) -> None:
    object.__setattr__(obj, name, positive(getattr(obj, name), name))


def robot_state(
    position: ArrayLike, theta: ArrayLike = 0.0, v: ArrayLike = 0.0, omega: ArrayLike = 0.0
) -> FloatArray:
    """A state ``(..., 5)`` from ``position (..., 2)`` and the heading (rad), speed (m/s) and
    turn rate (rad/s), which broadcast against the position's batch. The heading is wrapped
    to ``(-pi, pi]``."""
    p = as_points(position, "position")
    cols = []
    for name, value in (("theta", theta), ("v", v), ("omega", omega)):
        arr = as_float_array(value, name)
        if not np.isfinite(arr).all():
            raise ValueError(f"{name}: contains NaN or infinite values")
        cols.append(arr)
    cols[0] = kin.wrap_angle(cols[0])
    try:
        out = np.broadcast_arrays(p[..., 0], p[..., 1], *cols)
    except ValueError:
        raise ValueError(f"theta, v, omega: do not broadcast against position {p.shape}") from None
    return np.stack(out, axis=-1)


# ---------------------------------------------------------------------------------------------
# the interface


class RobotModel(ABC):
    """One robot model: its limits as dataclass fields, every method vectorised.

    Public methods check their inputs (shapes, finite values, ``dt > 0``) and broadcast the
    state's batch ``(...)`` against the command's; the private hooks below them do not check,
    for the engine's inner loops.
    """

    name: ClassVar[str]

    # -- the public interface ------------------------------------------------------------

    def clip(self, state: ArrayLike, command: ArrayLike, dt: float) -> FloatArray:
        """The nearest command within every limit, ``(..., 2)``; an admissible command comes
        back unchanged, and ``clip`` of a clipped command is itself.

        Parameters
        ----------
        state : (..., 5) the state the command is applied at (its ``v, omega`` anchor the
            acceleration limits).
        command : (..., 2) the model's command.
        dt : s, the step the command is held for (> 0).
        """
        s, u, h = self._inputs(state, command, dt)
        return self._clip(s, u, h)

    def admissible(
        self, state: ArrayLike, command: ArrayLike, dt: float, rtol: float = 1e-9
    ) -> BoolArray:
        """Whether each command ``(..., 2)`` is within every limit at ``state (..., 5)``, to a
        relative tolerance ``rtol`` of each limit; ``(...)`` bool. Checks the limits directly
        (not through :meth:`clip`)."""
        s, u, h = self._inputs(state, command, dt)
        return self._admissible(s, u, h, positive(rtol, "rtol", allow_zero=True))

    def step(self, state: ArrayLike, command: ArrayLike, dt: float) -> FloatArray:
        """The state ``(..., 5)`` after holding ``command (..., 2)`` for ``dt`` seconds, exact.

        The command is taken as admissible and not clipped (see :meth:`advance`); the new
        state's ``v, omega`` are the command (as a speed and a turn rate).
        """
        s, u, h = self._inputs(state, command, dt)
        return self._step(s, u, h)

    def advance(self, state: ArrayLike, command: ArrayLike, dt: float) -> FloatArray:
        """``step(state, clip(state, command, dt), dt)``: ``(..., 5)``."""
        s, u, h = self._inputs(state, command, dt)
        return self._step(s, self._clip(s, u, h), h)

    def positions(
        self, state: ArrayLike, command: ArrayLike, dt: float, samples: int
    ) -> FloatArray:
        """The robot's positions along the step at the fractions ``0, 1/samples, ..., 1`` of
        it, exact on the path: ``(..., samples + 1, 2)``. The first is the state's position
        and the last is :meth:`step`'s, bit for bit."""
        s, u, h = self._inputs(state, command, dt)
        n = positive_int(samples, "samples")
        fractions = np.arange(n + 1, dtype=np.float64) / n
        return self._positions(s, u, h, fractions)

    def rollout(
        self, state: ArrayLike, commands: ArrayLike, dt: float, *, clip: bool = False
    ) -> FloatArray:
        """The states over ``H`` steps: ``state (..., 5)``, ``commands (..., H, 2)`` ->
        ``(..., H + 1, 5)``, the first being ``state``.

        Repeated :meth:`step`; with ``clip=True`` repeated :meth:`advance` (each command
        clipped at the state it is applied in), and the clipped commands are the states'
        ``v, omega`` (the states hold the command that was applied).
        """
        s = _as_state(state)
        u = as_float_array(commands, "commands")
        if u.ndim < 2 or u.shape[-1] != 2:
            raise ValueError(f"commands: expected shape (..., H, 2), got {u.shape}")
        if not np.isfinite(u).all():
            raise ValueError("commands: contains NaN or infinite values")
        _check_broadcast(s, u, "commands", 2)
        h = _as_dt(dt)
        batch = np.broadcast_shapes(s.shape[:-1], u.shape[:-2])
        horizon = u.shape[-2]
        out = np.empty(batch + (horizon + 1, STATE_SIZE))
        out[..., 0, :] = s
        for k in range(horizon):
            c = u[..., k, :]
            if clip:
                c = self._clip(out[..., k, :], c, h)
            out[..., k + 1, :] = self._step(out[..., k, :], c, h)
        return out

    def control_set(self, state: ArrayLike, dt: float, n_v: int, n_w: int) -> FloatArray:
        """Admissible commands reachable from ``state (..., 5)`` in one step: ``(..., C, 2)``
        with ``C = n_v * n_w + 3``.

        First a lattice of ``n_v`` speeds by ``n_w`` turns over the commands reachable under
        the acceleration limits (a single value is the middle of its range; see each model
        for its lattice), then three commands: the current one (the state's ``v, omega``),
        the nearest to standing still (braking as hard as allowed) and the nearest to going
        straight at the current speed — each passed through :meth:`clip`, so every row is
        admissible (rows may repeat).
        """
        s = _as_state(state)
        h = _as_dt(dt)
        nv = positive_int(n_v, "n_v")
        nw = positive_int(n_w, "n_w")
        grid = self._lattice(s, h, nv, nw)  # (..., n_v n_w, 2)
        extras = np.stack(
            np.broadcast_arrays(self._current(s, h), np.zeros(2), self._straight(s, h)), axis=-2
        )  # (..., 3, 2)
        batch = s.shape[:-1]
        cands = np.concatenate(
            [
                np.broadcast_to(grid, batch + grid.shape[-2:]),
                np.broadcast_to(extras, batch + extras.shape[-2:]),
            ],
            axis=-2,
        )
        return self._clip(s[..., None, :], cands, h)

    def track(self, state: ArrayLike, target: ArrayLike, dt: float) -> FloatArray:
        """The tracking law (:mod:`probavoid.robot.tracking`): the command ``(..., 2)`` that
        takes the robot at ``state (..., 5)`` towards the desired next position
        ``target (..., 2)``, within every limit and finite."""
        s, t, h = self._inputs(state, target, dt, name="target")
        return self._track(s, t, h)

    def limits(self) -> dict[str, float | None]:
        """The model's limits by field name (as given to :func:`make_robot_model`)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}  # type: ignore[arg-type]

    @property
    @abstractmethod
    def max_speed(self) -> float:
        """m/s, the largest |speed| any admissible command has."""

    # -- hooks: no checks ----------------------------------------------------------------

    @abstractmethod
    def _clip(self, s: FloatArray, u: FloatArray, dt: float) -> FloatArray: ...

    @abstractmethod
    def _admissible(self, s: FloatArray, u: FloatArray, dt: float, rtol: float) -> BoolArray: ...

    @abstractmethod
    def _step(self, s: FloatArray, u: FloatArray, dt: float) -> FloatArray: ...

    @abstractmethod
    def _positions(
        self, s: FloatArray, u: FloatArray, dt: float, fractions: FloatArray
    ) -> FloatArray: ...

    @abstractmethod
    def _track(self, s: FloatArray, target: FloatArray, dt: float) -> FloatArray: ...

    @abstractmethod
    def _turning(self, u: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Path speed (m/s) and turn rate along the path (rad/s), ``(...)`` each."""

    @abstractmethod
    def _lattice(self, s: FloatArray, dt: float, n_v: int, n_w: int) -> FloatArray:
        """``(..., n_v * n_w, 2)`` raw lattice (clipped by :meth:`control_set`)."""

    @abstractmethod
    def _current(self, s: FloatArray, dt: float) -> FloatArray:
        """The state's last command in this model's terms, ``(..., 2)``."""

    def _straight(self, s: FloatArray, dt: float) -> FloatArray:
        """The current speed without turning, ``(..., 2)``."""
        return _pair(s[..., 3], 0.0)

    def _inputs(
        self, state: ArrayLike, command: ArrayLike, dt: float, name: str = "command"
    ) -> tuple[FloatArray, FloatArray, float]:
        s = _as_state(state)
        u = as_points(command, name)
        _check_broadcast(s, u, name, 1)
        return s, u, _as_dt(dt)


def _box_lattice(lo: FloatArray, hi: FloatArray, n_v: int, n_w: int) -> FloatArray:
    """``n_v x n_w`` evenly spaced commands over the box ``[lo, hi]`` (each ``(..., 2)``):
    ``(..., n_v * n_w, 2)``; one value is the middle of its range."""
    tv = np.linspace(0.0, 1.0, n_v) if n_v > 1 else np.array([0.5])
    tw = np.linspace(0.0, 1.0, n_w) if n_w > 1 else np.array([0.5])
    span = hi - lo
    v = lo[..., 0, None] + span[..., 0, None] * tv  # (..., n_v)
    w = lo[..., 1, None] + span[..., 1, None] * tw  # (..., n_w)
    grid = np.stack(np.broadcast_arrays(v[..., :, None], w[..., None, :]), axis=-1)
    return grid.reshape(grid.shape[:-3] + (n_v * n_w, 2))


# ---------------------------------------------------------------------------------------------
# holonomic


@dataclass(frozen=True)
class Holonomic(RobotModel):
    """The paper's robot: any direction, speed at most ``v_max``.

    Command: the velocity ``(vx, vy)`` in m/s, admissible when ``|(vx, vy)| <= v_max``;
    ``clip`` scales a faster one down (the nearest point of the disc). The position moves
    straight; the heading becomes the direction of motion (kept when the command is zero),
    ``v`` the speed and ``omega`` the heading change divided by ``dt``. No acceleration limit.

    Lattice: ``n_v`` speeds ``v_max k / n_v`` (``k = 1..n_v``) times ``n_w`` directions evenly
    spaced around the circle, starting at the current heading.

    Attributes
    ----------
    v_max : m/s, the largest speed (> 0).
    """

    v_max: float
    name: ClassVar[str] = "holonomic"

    def __post_init__(self) -> None:
        _set_positive(self, "v_max")

    @property
    def max_speed(self) -> float:
        return self.v_max

    def _clip(self, s: FloatArray, u: FloatArray, dt: float) -> FloatArray:
        u = np.broadcast_to(u, _batch(s, u) + (2,))
        speed = np.hypot(u[..., 0], u[..., 1])
        fast = speed > self.v_max * (1.0 + _COUPLED_RTOL)
        scale = self.v_max / np.where(fast, speed, 1.0)
        return np.where(fast[..., None], u * scale[..., None], u)

    def _admissible(self, s: FloatArray, u: FloatArray, dt: float, rtol: float) -> BoolArray:
        ok = np.hypot(u[..., 0], u[..., 1]) <= self.v_max * (1.0 + rtol)
        return np.broadcast_to(ok, _batch(s, u))

    def _step(self, s: FloatArray, u: FloatArray, dt: float) -> FloatArray:
        return kin.straight_step(s, u, dt)

    def _positions(
        self, s: FloatArray, u: FloatArray, dt: float, fractions: FloatArray
    ) -> FloatArray:
        s, u = _broadcast_su(s, u)
        return kin.straight_positions(s, u, dt, fractions)

    def _track(self, s: FloatArray, target: FloatArray, dt: float) -> FloatArray:
        return self._clip(s, target_velocity(s, target, dt, self.v_max), dt)

    def _turning(self, u: FloatArray) -> tuple[FloatArray, FloatArray]:
        speed = np.hypot(u[..., 0], u[..., 1])
        return speed, np.zeros_like(speed)

    def _lattice(self, s: FloatArray, dt: float, n_v: int, n_w: int) -> FloatArray:
        speeds = self.v_max * np.arange(1, n_v + 1) / n_v  # (n_v,)
        angles = s[..., 2, None] + 2.0 * np.pi * np.arange(n_w) / n_w  # (..., n_w)
        unit = np.stack([np.cos(angles), np.sin(angles)], axis=-1)  # (..., n_w, 2)
        grid = speeds[:, None, None] * unit[..., None, :, :]  # (..., n_v, n_w, 2)
        return grid.reshape(grid.shape[:-3] + (n_v * n_w, 2))

    def _current(self, s: FloatArray, dt: float) -> FloatArray:
        return s[..., 3, None] * np.stack([np.cos(s[..., 2]), np.sin(s[..., 2])], axis=-1)

    def _straight(self, s: FloatArray, dt: float) -> FloatArray:
        return self._current(s, dt)


def _broadcast_su(s: FloatArray, u: FloatArray) -> tuple[FloatArray, FloatArray]:
    batch = _batch(s, u)
    return np.broadcast_to(s, batch + (STATE_SIZE,)), np.broadcast_to(u, batch + (2,))


# ---------------------------------------------------------------------------------------------
# unicycle and differential drive


class _ArcModel(RobotModel):
    """Command ``(v, omega)`` held over the step: the exact arc."""

    def _step(self, s: FloatArray, u: FloatArray, dt: float) -> FloatArray:
        return kin.arc_step(s, u, dt)

    def _positions(
        self, s: FloatArray, u: FloatArray, dt: float, fractions: FloatArray
    ) -> FloatArray:
        s, u = _broadcast_su(s, u)
        return kin.arc_positions(s, u, dt, fractions)

    def _track(self, s: FloatArray, target: FloatArray, dt: float) -> FloatArray:
        d, e = bearing(s, target)
        raw = _pair(forward_speed(d, e, dt), e / dt)
        return self._clip(s, np.clip(raw, -_HUGE, _HUGE), dt)

    def _turning(self, u: FloatArray) -> tuple[FloatArray, FloatArray]:
        return np.abs(u[..., 0]), np.abs(u[..., 1])

    def _current(self, s: FloatArray, dt: float) -> FloatArray:
        return s[..., 3:5]

    def _lattice(self, s: FloatArray, dt: float, n_v: int, n_w: int) -> FloatArray:
        lo, hi = self._reachable_box(s, dt)
        return _box_lattice(lo, hi, n_v, n_w)

    @abstractmethod
    def _reachable_box(self, s: FloatArray, dt: float) -> tuple[FloatArray, FloatArray]:
        """The bounding box ``lo, hi (..., 2)`` of the commands reachable in one step."""


@dataclass(frozen=True)
class Unicycle(_ArcModel):
    """A unicycle: command ``(v, omega)`` held over the step, integrated exactly on the arc.

    Admissible: ``v_min <= v <= v_max``, ``|omega| <= w_max`` and, when given,
    ``|v - v_prev| <= a_max dt`` and ``|omega - omega_prev| <= alpha_max dt`` relative to the
    state's ``v, omega``. The limits are intervals per component, so ``clip`` clips each
    (the nearest command in any per-axis scaling). Lattice: the reachable box, evenly.

    Attributes
    ----------
    v_max : m/s, the largest forward speed (> 0).
    w_max : rad/s, the largest turn rate |omega| (> 0).
    a_max : m/s^2, the largest |change of v| per second, or None for no limit.
    alpha_max : rad/s^2, the largest |change of omega| per second, or None for no limit.
    v_min : m/s, the lowest speed (<= 0): 0 drives forward only (SPEC's unicycle); a negative
        value lets it reverse (SICNav's MPC: -0.95). Standing still is always admissible.
    """

    v_max: float
    w_max: float
    a_max: float | None = None
    alpha_max: float | None = None
    v_min: float = 0.0
    name: ClassVar[str] = "unicycle"

    def __post_init__(self) -> None:
        _set_positive(self, "v_max")
        _set_positive(self, "w_max")
        _optional_positive(self, "a_max")
        _optional_positive(self, "alpha_max")
        value = self.v_min
        ok = not isinstance(value, bool | str | bytes) and value is not None
        try:
            v = float(value) if ok else math.nan
        except (TypeError, ValueError, OverflowError):
            v = math.nan
        if not (math.isfinite(v) and v <= 0):
            raise ValueError(f"v_min: must be finite and <= 0, got {value!r}")
        object.__setattr__(self, "v_min", v)

    @property
    def max_speed(self) -> float:
        return max(self.v_max, -self.v_min)

    def _clip(self, s: FloatArray, u: FloatArray, dt: float) -> FloatArray:
        v, w = u[..., 0], u[..., 1]
        if self.a_max is not None:
            dv = self.a_max * dt
            v = np.clip(v, s[..., 3] - dv, s[..., 3] + dv)
        if self.alpha_max is not None:
            dw = self.alpha_max * dt
            w = np.clip(w, s[..., 4] - dw, s[..., 4] + dw)
        v = np.clip(v, self.v_min, self.v_max)
        w = np.clip(w, -self.w_max, self.w_max)
        return _pair(v, w, _batch(s, u))

    def _admissible(self, s: FloatArray, u: FloatArray, dt: float, rtol: float) -> BoolArray:
        v, w = u[..., 0], u[..., 1]
        vs = self.max_speed
        ok = (v >= self.v_min - rtol * vs) & (v <= self.v_max + rtol * vs)
        ok = ok & (np.abs(w) <= self.w_max * (1.0 + rtol))
        if self.a_max is not None:
            dv = self.a_max * dt
            ok = ok & (np.abs(v - s[..., 3]) <= dv + rtol * max(vs, dv))
        if self.alpha_max is not None:
            dw = self.alpha_max * dt
            ok = ok & (np.abs(w - s[..., 4]) <= dw + rtol * max(self.w_max, dw))
        return _with_batch(ok, s, u)

    def _reachable_box(self, s: FloatArray, dt: float) -> tuple[FloatArray, FloatArray]:
        return self._clip(s, np.full(2, -np.inf), dt), self._clip(s, np.full(2, np.inf), dt)

    def _lattice(self, s: FloatArray, dt: float, n_v: int, n_w: int) -> FloatArray:
        if self.a_max is None and self.alpha_max is None and s.ndim == 1:
            return _fixed_lattice(self, n_v, n_w)  # no limit depends on the state
        return super()._lattice(s, dt, n_v, n_w)


@functools.lru_cache(maxsize=64)
def _fixed_lattice(model: Unicycle, n_v: int, n_w: int) -> FloatArray:
    """The lattice of a unicycle without acceleration limits (the same at every state),
    read-only."""
    lo, hi = model._reachable_box(np.zeros(STATE_SIZE), 1.0)
    out = _box_lattice(lo, hi, n_v, n_w)
    out.flags.writeable = False
    return out


def _with_batch(x: NDArray[Any], *arrays: FloatArray) -> NDArray[Any]:
    """``x`` broadcast to the batch ``(...)`` of ``arrays`` (each ``(..., k)``) and itself."""
    shape = np.broadcast_shapes(x.shape, *(a.shape[:-1] for a in arrays))
    return np.broadcast_to(x, shape)


@dataclass(frozen=True)
class DiffDrive(_ArcModel):
    """A differential drive: a unicycle whose wheel speeds ``v -/+ omega b / 2`` are each at
    most ``v_wheel_max`` in magnitude.

    So ``|v| + |omega| b / 2 <= v_wheel_max``: in the ``(v, omega)`` plane a diamond with
    corners ``v = +-v_wheel_max`` and ``omega = +-2 v_wheel_max / b`` (spinning on the
    spot). It drives backwards as well as forwards — the wheels are symmetric (the tracking
    law itself never reverses). Optional per-step changes ``|v - v_prev| <= a_max dt``,
    ``|omega - omega_prev| <= alpha_max dt``. ``clip`` is the nearest admissible command in
    wheel speeds (Euclidean in ``(v, omega b / 2)``, a rotation of the wheel-speed plane),
    exact (:func:`_project_diamond_box`). Lattice: the bounding box of the reachable polygon,
    evenly, each point then clipped onto the polygon (points outside land on its edges).

    Attributes
    ----------
    v_wheel_max : m/s, the largest |wheel speed| (> 0), also the largest |v|.
    track_width : m, the distance ``b`` between the wheels (> 0).
    a_max : m/s^2, the largest |change of v| per second, or None for no limit.
    alpha_max : rad/s^2, the largest |change of omega| per second, or None for no limit.
    """

    v_wheel_max: float
    track_width: float
    a_max: float | None = None
    alpha_max: float | None = None
    name: ClassVar[str] = "diff-drive"

    def __post_init__(self) -> None:
        _set_positive(self, "v_wheel_max")
        _set_positive(self, "track_width")
        _optional_positive(self, "a_max")
        _optional_positive(self, "alpha_max")

    @property
    def max_speed(self) -> float:
        return self.v_wheel_max

    @property
    def v_max(self) -> float:
        """m/s, the largest |v|: ``v_wheel_max`` (both wheels at full speed)."""
        return self.v_wheel_max

    @property
    def w_max(self) -> float:
        """rad/s, the largest |omega|: ``2 v_wheel_max / track_width`` (spinning on the spot)."""
        return 2.0 * self.v_wheel_max / self.track_width

    def _window(self, s: FloatArray, dt: float) -> tuple[FloatArray, ...]:
        """``v`` in ``[vl, vh]`` and ``omega`` in ``[wl, wh]``: the acceleration window
        intersected with the diamond's bounding box, ``(...)`` each (empty: ``lo > hi``)."""
        big_v, big_w = self.v_wheel_max, self.w_max
        v0, w0 = s[..., 3], s[..., 4]
        if self.a_max is None:
            vl, vh = np.full_like(v0, -big_v), np.full_like(v0, big_v)
        else:
            dv = self.a_max * dt
            vl, vh = np.maximum(v0 - dv, -big_v), np.minimum(v0 + dv, big_v)
        if self.alpha_max is None:
            wl, wh = np.full_like(w0, -big_w), np.full_like(w0, big_w)
        else:
            dw = self.alpha_max * dt
            wl, wh = np.maximum(w0 - dw, -big_w), np.minimum(w0 + dw, big_w)
        return vl, vh, wl, wh

    def _clip(self, s: FloatArray, u: FloatArray, dt: float) -> FloatArray:
        big_v, big_w = self.v_wheel_max, self.w_max
        s, u = _broadcast_su(s, u)
        v, w = u[..., 0], u[..., 1]
        vl, vh, wl, wh = self._window(s, dt)
        inside = (v >= vl) & (v <= vh) & (w >= wl) & (w <= wh)
        inside &= np.abs(v) / big_v + np.abs(w) / big_w <= 1.0 + _COUPLED_RTOL
        if np.all(inside):
            return np.array(u)
        # In units of the diamond's corners, where it is |x| + |y| <= 1.
        x = np.clip(v / big_v, -_HUGE, _HUGE)
        y = np.clip(w / big_w, -_HUGE, _HUGE)
        qx, qy, found = _project_diamond_box(x, y, vl / big_v, vh / big_v, wl / big_w, wh / big_w)
        # No command meets every limit (only from a state beyond the speed limits): the
        # speed limits win, nearest to the state's current command.
        x0 = np.clip(s[..., 3] / big_v, -_HUGE, _HUGE)
        y0 = np.clip(s[..., 4] / big_w, -_HUGE, _HUGE)
        one = np.ones_like(x0)
        fx, fy, _ = _project_diamond_box(x0, y0, -one, one, -one, one)
        rv = np.where(found, qx, fx) * big_v
        rw = np.where(found, qy, fy) * big_w
        # Exactly within the intervals (the projection is exact only to rounding).
        rv = np.clip(rv, np.where(found, vl, -big_v), np.where(found, vh, big_v))
        rw = np.clip(rw, np.where(found, wl, -big_w), np.where(found, wh, big_w))
        return np.where(inside[..., None], u, np.stack([rv, rw], axis=-1))

    def _admissible(self, s: FloatArray, u: FloatArray, dt: float, rtol: float) -> BoolArray:
        s, u = _broadcast_su(s, u)
        v, w = u[..., 0], u[..., 1]
        ok = np.abs(v) / self.v_wheel_max + np.abs(w) / self.w_max <= 1.0 + rtol
        if self.a_max is not None:
            dv = self.a_max * dt
            ok &= np.abs(v - s[..., 3]) <= dv + rtol * max(self.v_wheel_max, dv)
        if self.alpha_max is not None:
            dw = self.alpha_max * dt
            ok &= np.abs(w - s[..., 4]) <= dw + rtol * max(self.w_max, dw)
        return ok

    def _reachable_box(self, s: FloatArray, dt: float) -> tuple[FloatArray, FloatArray]:
        big_v, big_w = self.v_wheel_max, self.w_max
        vl, vh, wl, wh = self._window(s, dt)
        # On the diamond, |v| <= V (1 - min|omega| / W) and |omega| <= W (1 - min|v| / V).
        min_w = np.where((wl <= 0) & (wh >= 0), 0.0, np.minimum(np.abs(wl), np.abs(wh)))
        min_v = np.where((vl <= 0) & (vh >= 0), 0.0, np.minimum(np.abs(vl), np.abs(vh)))
        v_room = big_v * np.maximum(1.0 - min_w / big_w, 0.0)
        w_room = big_w * np.maximum(1.0 - min_v / big_v, 0.0)
        lo = _pair(np.maximum(vl, -v_room), np.maximum(wl, -w_room))
        hi = _pair(np.minimum(vh, v_room), np.minimum(wh, w_room))
        return lo, np.maximum(hi, lo)


def _project_diamond_box(
    px: FloatArray,
    py: FloatArray,
    xl: FloatArray,
    xh: FloatArray,
    yl: FloatArray,
    yh: FloatArray,
) -> tuple[FloatArray, FloatArray, BoolArray]:
    """The nearest point to ``(px, py)`` of the diamond ``{|x| + |y| <= 1}`` intersected with
    the box ``[xl, xh] x [yl, yh]`` (finite bounds, ``|p| <= 1e100``; all ``(...)``):
    ``qx, qy`` and whether that set is non-empty.

    Exact, in two cases. If the nearest point of the box lies in the diamond, it is the
    answer (it is nearest over a larger set). Otherwise the diamond's boundary is active at
    the answer (were it not, the answer would be the box's nearest point), so the answer is
    the nearest point over the four edges clipped to the box: each edge ``(sx u, sy (1 - u))``,
    ``u`` in ``[0, 1]``, is cut by the box to an interval of ``u``, and the projection onto
    its line, ``u = (1 + sx px - sy py) / 2``, is clamped to it. Each candidate lies on its
    edge by construction, however far the point is.
    """
    bx = np.clip(px, xl, xh)
    by = np.clip(py, yl, yh)
    in_box = (np.abs(bx) + np.abs(by) <= 1.0 + _COUPLED_RTOL) & (xl <= xh) & (yl <= yh)
    best_x, best_y = bx, by
    best_d = np.where(in_box, 0.0, np.inf)
    for sx in (1.0, -1.0):
        # x = sx u in [xl, xh]
        ux_lo, ux_hi = (xl, xh) if sx > 0 else (-xh, -xl)
        for sy in (1.0, -1.0):
            # y = sy (1 - u) in [yl, yh]
            uy_lo, uy_hi = (1.0 - yh, 1.0 - yl) if sy > 0 else (1.0 + yl, 1.0 + yh)
            lo = np.maximum(np.maximum(ux_lo, uy_lo), 0.0)
            hi = np.minimum(np.minimum(ux_hi, uy_hi), 1.0)
            u = np.clip(0.5 * (1.0 + sx * px - sy * py), lo, hi)
            cx, cy = sx * u, sy * (1.0 - u)
            dx, dy = cx - px, cy - py
            d = np.where(lo <= hi, dx * dx + dy * dy, np.inf)  # |p| <= _HUGE: no overflow
            better = ~in_box & (d < best_d)
            best_x = np.where(better, cx, best_x)
            best_y = np.where(better, cy, best_y)
            best_d = np.where(better, d, best_d)
    return best_x, best_y, np.isfinite(best_d)


# ---------------------------------------------------------------------------------------------
# CrowdNav's unicycle


@dataclass(frozen=True)
class CrowdNavUnicycle(RobotModel):
    """CrowdNav's unicycle (``ActionRot``): command ``(v, r)`` with ``r`` a heading change in
    radians per step, applied before a straight move of ``v dt`` along the new heading.

    Admissible: ``0 <= v <= v_max``, ``|r| <= rotation_max`` (per step, whatever ``dt``); no
    acceleration limit (CrowdNav has none). The state's ``omega`` is ``r / dt``. The path of
    a step is a straight segment (the turn is instantaneous at its start). Lattice:
    ``[0, v_max] x [-rotation_max, rotation_max]`` evenly — an odd ``n_w`` includes
    ``r = 0``, which CrowdNav's own 16 rotations do not.

    Attributes
    ----------
    v_max : m/s, the largest speed (> 0).
    rotation_max : rad per step, the largest |r| (0 < rotation_max <= pi; CrowdNav: pi / 4).
    """

    v_max: float
    rotation_max: float = math.pi / 4
    name: ClassVar[str] = "crowdnav-unicycle"

    def __post_init__(self) -> None:
        _set_positive(self, "v_max")
        _set_positive(self, "rotation_max")
        if self.rotation_max > math.pi:
            raise ValueError(
                f"rotation_max: must be <= pi (a larger turn is a turn the other way), "
                f"got {self.rotation_max!r}"
            )

    @property
    def max_speed(self) -> float:
        return self.v_max

    def _clip(self, s: FloatArray, u: FloatArray, dt: float) -> FloatArray:
        v = np.clip(u[..., 0], 0.0, self.v_max)
        r = np.clip(u[..., 1], -self.rotation_max, self.rotation_max)
        return _pair(v, r, _batch(s, u))

    def _admissible(self, s: FloatArray, u: FloatArray, dt: float, rtol: float) -> BoolArray:
        v, r = u[..., 0], u[..., 1]
        ok = (v >= -rtol * self.v_max) & (v <= self.v_max * (1.0 + rtol))
        ok &= np.abs(r) <= self.rotation_max * (1.0 + rtol)
        return _with_batch(ok, s, u)

    def _step(self, s: FloatArray, u: FloatArray, dt: float) -> FloatArray:
        return kin.rotate_move_step(s, u, dt)

    def _positions(
        self, s: FloatArray, u: FloatArray, dt: float, fractions: FloatArray
    ) -> FloatArray:
        s, u = _broadcast_su(s, u)
        return kin.rotate_move_positions(s, u, dt, fractions)

    def _track(self, s: FloatArray, target: FloatArray, dt: float) -> FloatArray:
        d, e = bearing(s, target)
        r = np.clip(e, -self.rotation_max, self.rotation_max)
        v = forward_speed(d, e - r, dt)
        return self._clip(s, _pair(np.minimum(v, _HUGE), r), dt)

    def _turning(self, u: FloatArray) -> tuple[FloatArray, FloatArray]:
        v = np.abs(u[..., 0])
        return v, np.zeros_like(v)

    def _lattice(self, s: FloatArray, dt: float, n_v: int, n_w: int) -> FloatArray:
        lo = np.array([0.0, -self.rotation_max])
        hi = np.array([self.v_max, self.rotation_max])
        grid = _box_lattice(lo, hi, n_v, n_w)
        return np.broadcast_to(grid, s.shape[:-1] + grid.shape)

    def _current(self, s: FloatArray, dt: float) -> FloatArray:
        return _pair(s[..., 3], s[..., 4] * dt)


# ---------------------------------------------------------------------------------------------
# helpers over models


def chord_samples(model: RobotModel, command: ArrayLike, dt: float, tolerance: float = 1e-3) -> int:
    """How many equal chords of a step keep every point of its path within ``tolerance``
    metres of the chords (and back): the ``samples`` to give :meth:`RobotModel.positions`.
    One number for the whole batch of ``command (..., 2)`` (the largest needed); 1 for the
    straight paths of the holonomic and CrowdNav models.

    A chord of a sub-arc of angle ``phi`` and radius ``R`` is off the arc by at most its
    sagitta ``R (1 - cos(phi / 2)) <= R phi^2 / 8``; with ``n`` chords over a step of speed
    ``|v|`` and turn rate ``|omega|`` that is ``|v| |omega| dt^2 / (8 n^2)``, so
    ``n = ceil(sqrt(|v| |omega| dt^2 / (8 tolerance)))``, and at least ``|omega| dt / pi``
    so that no sub-arc turns by more than half a circle (where the bound holds).
    """
    each = chord_samples_each(model, command, dt, tolerance)
    return int(each.max()) if each.size else 1


def chord_samples_each(
    model: RobotModel, command: ArrayLike, dt: float, tolerance: float = 1e-3
) -> NDArray[np.intp]:
    """:func:`chord_samples` of each command of ``command (..., 2)`` on its own: ``(...)``
    (a batch of episodes sampled so is sampled as each episode alone would be)."""
    u = as_points(command, "command")
    h = _as_dt(dt)
    tol = positive(tolerance, "tolerance")
    if u.size == 0:
        return np.ones(u.shape[:-1], dtype=np.intp)
    speed, rate = model._turning(u)
    angle = rate * h
    need = np.maximum(np.sqrt(speed * angle * h / (8.0 * tol)), angle / np.pi)
    if not np.all(need <= _MAX_CHORDS):
        raise ValueError(f"tolerance: {tol!r} m needs more than {_MAX_CHORDS} chords for this step")
    return np.maximum(1, np.ceil(need)).astype(np.intp)


@dataclass(frozen=True)
class LimitsReport:
    """The largest magnitudes over trajectories, ``(...)`` each (one per trajectory).

    Attributes
    ----------
    max_speed : m/s, the largest |v| applied.
    max_turn_rate : rad/s, the largest |omega| applied.
    max_acceleration : m/s^2, the largest |change of v| per step divided by ``dt``.
    max_angular_acceleration : rad/s^2, the largest |change of omega| divided by ``dt``.
    """

    max_speed: FloatArray
    max_turn_rate: FloatArray
    max_acceleration: FloatArray
    max_angular_acceleration: FloatArray

    def to_dict(self) -> dict[str, float]:
        """The largest value of each over every trajectory, as floats (for ``--json``)."""
        return {
            f.name: float(np.max(getattr(self, f.name), initial=0.0))
            for f in dataclasses.fields(self)
        }


def limits_report(states: ArrayLike, dt: float) -> LimitsReport:
    """The largest |v|, |omega|, |dv|/dt and |domega|/dt over trajectories
    ``states (..., T, 5)``.

    The speeds are the commands applied over the ``T - 1`` steps (``states[..., 1:, 3:5]``);
    the changes run from the initial state's command on. NaN entries (padding after an
    episode ended) are ignored; a trajectory with no step reports zeros.
    """
    arr = as_float_array(states, "states")
    if arr.ndim < 2 or arr.shape[-1] != STATE_SIZE or arr.shape[-2] < 1:
        raise ValueError(f"states: expected shape (..., T, 5) with T >= 1, got {arr.shape}")
    h = _as_dt(dt)
    cmd = arr[..., 3:5]  # (..., T, 2)
    applied = np.abs(cmd[..., 1:, :])
    change = np.abs(np.diff(cmd, axis=-2)) / h

    def peak(x: FloatArray) -> FloatArray:  # (..., T', 2) -> (..., 2)
        return np.max(np.where(np.isnan(x), 0.0, x), axis=-2, initial=0.0)

    speeds, changes = peak(applied), peak(change)
    return LimitsReport(speeds[..., 0], speeds[..., 1], changes[..., 0], changes[..., 1])


# ---------------------------------------------------------------------------------------------
# registry

_MODELS: dict[str, type[RobotModel]] = {
    cls.name: cls for cls in (Holonomic, Unicycle, DiffDrive, CrowdNavUnicycle)
}
#: The model names, as ``--kinematics`` and ``robot.kinematics`` take them.
ROBOT_MODELS: tuple[str, ...] = tuple(_MODELS)


#: A unicycle's turn-rate limit where none is given, rad/s: 60 deg/s, SICNav's unicycle.
DEFAULT_W_MAX = math.radians(60.0)
#: A differential drive's track width where none is given, metres.
DEFAULT_TRACK_WIDTH = 0.5
#: The limit of each model that is the robot's top speed.
_SPEED_LIMIT = {"unicycle": "v_max", "diff-drive": "v_wheel_max", "crowdnav-unicycle": "v_max"}


def default_limits(name: str, speed: float) -> dict[str, float]:
    """The limits of model ``name`` where none are given, for a robot whose top speed is
    ``speed``: that speed (``v_max``, a differential drive's ``v_wheel_max``), a unicycle's
    :data:`DEFAULT_W_MAX`, a differential drive's :data:`DEFAULT_TRACK_WIDTH`; ``{}`` for
    a holonomic robot."""
    _model_class(name)
    out: dict[str, float] = {}
    if name in _SPEED_LIMIT:
        out[_SPEED_LIMIT[name]] = speed
    if name == "unicycle":
        out["w_max"] = DEFAULT_W_MAX
    elif name == "diff-drive":
        out["track_width"] = DEFAULT_TRACK_WIDTH
    return out


def robot_model_limits(name: str) -> list[str]:
    """The limit names ``make_robot_model(name, ...)`` accepts."""
    return [f.name for f in dataclasses.fields(_model_class(name))]  # type: ignore[arg-type]


def _model_class(name: str) -> type[RobotModel]:
    if not isinstance(name, str) or name not in _MODELS:
        raise ValueError(
            f"kinematics: unknown robot model {name!r} (known: {', '.join(ROBOT_MODELS)})"
        )
    return _MODELS[name]


def make_robot_model(name: str, **limits: Any) -> RobotModel:
    """The robot model ``name`` (one of :data:`ROBOT_MODELS`) with its ``limits`` as keyword
    arguments (``make_robot_model("unicycle", v_max=0.8, w_max=1.0)``). An unknown model or
    limit, a missing required limit, or a bad value is a ``ValueError`` that names it."""
    cls = _model_class(name)
    fields = dataclasses.fields(cls)  # type: ignore[arg-type]
    known = [f.name for f in fields]
    for key in limits:
        if key not in known:
            raise ValueError(
                f"robot model {name!r}: unknown limit {key!r} (known: {', '.join(known)})"
            )
    for f in fields:
        required = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        if required and f.name not in limits:
            raise ValueError(f"{f.name}: required by the {name} robot model")
    return cls(**limits)
