"""Exact motion over one step: pure, vectorised functions behind the robot models.

A robot state is ``(..., 5) = [x, y, theta, v, omega]`` (metres, radians, m/s, rad/s), where
``v`` and ``omega`` are the command applied over the last step. Every function here takes
arrays with any leading batch dimensions, broadcasts them against each other and checks
nothing (the models in :mod:`probavoid.robot.models` check their inputs once and call these).

Three ways of moving over a step of ``dt`` seconds:

- **straight** (holonomic): the position moves by ``u dt`` for a velocity ``u = (vx, vy)``;
- **arc** (unicycle, differential drive): constant ``v`` and ``omega``, integrated exactly. The
  textbook form ``x' = x + v/omega (sin(theta + omega dt) - sin theta)``,
  ``y' = y - v/omega (cos(theta + omega dt) - cos theta)`` is written as its chord: length
  ``v dt sinc(omega dt / 2)`` along the heading ``theta + omega dt / 2``, which is the same
  number and has no division by ``omega`` (``omega = 0`` is the straight move, and
  ``omega -> 0`` tends to it smoothly);
- **rotate, then move** (CrowdNav's unicycle): the heading changes by ``r`` at the start of the
  step, then the position moves straight by ``v dt`` along the new heading.

Headings are wrapped to ``(-pi, pi]``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "arc_displacement",
    "arc_positions",
    "arc_step",
    "rotate_move_positions",
    "rotate_move_step",
    "sinc",
    "straight_positions",
    "straight_step",
    "wrap_angle",
]

FloatArray = NDArray[np.float64]
TWO_PI = 2.0 * np.pi


def wrap_angle(angle: ArrayLike) -> FloatArray:
    """``angle`` wrapped to ``(-pi, pi]``, same shape (``pi`` stays ``pi``, ``-pi`` becomes
    ``pi``)."""
    a = np.pi - np.mod(np.pi - np.asarray(angle, dtype=np.float64), TWO_PI)
    # np.mod can round a tiny negative remainder up to 2 pi, which would give -pi.
    return np.where(a <= -np.pi, a + TWO_PI, a)


def sinc(x: ArrayLike) -> FloatArray:
    """The unnormalised ``sin(x) / x``, 1 at ``x = 0``; same shape as ``x``.

    ``sin(x) / x`` is accurate to rounding for every non-zero float (``sin(x)`` rounds to
    ``x`` below ~1e-8), so only ``x = 0`` needs its own value.
    """
    x = np.asarray(x, dtype=np.float64)
    out = np.ones_like(x)
    np.divide(np.sin(x), x, out=out, where=x != 0)
    return out


def arc_displacement(
    theta: ArrayLike, v: ArrayLike, omega: ArrayLike, t: float | FloatArray
) -> tuple[FloatArray, FloatArray]:
    """The displacement ``(dx, dy)`` after ``t`` seconds on the arc of constant ``v`` and
    ``omega`` starting at heading ``theta``: the chord ``v t sinc(omega t / 2)`` along
    ``theta + omega t / 2``. All arguments broadcast; ``(...)`` each."""
    half = 0.5 * np.asarray(omega, dtype=np.float64) * t
    chord = np.asarray(v, dtype=np.float64) * t * sinc(half)
    heading = np.asarray(theta, dtype=np.float64) + half
    return chord * np.cos(heading), chord * np.sin(heading)


def _stack(*columns: ArrayLike) -> FloatArray:
    cols = [np.asarray(c) for c in columns]
    shapes = {c.shape for c in cols}
    shape = shapes.pop() if len(shapes) == 1 else np.broadcast_shapes(*(c.shape for c in cols))
    out = np.empty(shape + (len(cols),))
    for i, c in enumerate(cols):
        out[..., i] = c
    return out


def arc_step(state: FloatArray, command: FloatArray, dt: float) -> FloatArray:
    """One exact arc step: ``state (..., 5)``, ``command (..., 2) = (v, omega)`` ->
    ``(..., 5)`` with the command stored as the new ``v, omega``."""
    theta = state[..., 2]
    v, omega = command[..., 0], command[..., 1]
    dx, dy = arc_displacement(theta, v, omega, dt)
    return _stack(state[..., 0] + dx, state[..., 1] + dy, wrap_angle(theta + omega * dt), v, omega)


def arc_positions(
    state: FloatArray, command: FloatArray, dt: float, fractions: FloatArray
) -> FloatArray:
    """Positions on the arc at times ``fractions (S,) * dt``: ``(..., S, 2)``. A fraction of
    exactly 1 gives :func:`arc_step`'s position bit for bit (the same arithmetic)."""
    t = fractions * dt
    theta = state[..., 2, None]
    dx, dy = arc_displacement(theta, command[..., 0, None], command[..., 1, None], t)
    return _stack(state[..., 0, None] + dx, state[..., 1, None] + dy)


def straight_step(state: FloatArray, velocity: FloatArray, dt: float) -> FloatArray:
    """One holonomic step: ``velocity (..., 2) = (vx, vy)`` m/s. The new heading is the
    direction of motion (kept when the velocity is zero), ``v`` the speed and ``omega`` the
    heading change divided by ``dt``."""
    dx, dy = velocity[..., 0] * dt, velocity[..., 1] * dt
    speed = np.hypot(velocity[..., 0], velocity[..., 1])
    theta = state[..., 2]
    moving = speed > 0
    new_theta = np.where(moving, np.arctan2(velocity[..., 1], velocity[..., 0]), theta)
    new_theta = wrap_angle(new_theta)
    omega = wrap_angle(new_theta - theta) / dt
    return _stack(state[..., 0] + dx, state[..., 1] + dy, new_theta, speed, omega)


def straight_positions(
    state: FloatArray, velocity: FloatArray, dt: float, fractions: FloatArray
) -> FloatArray:
    """Positions along a holonomic step at ``fractions (S,)`` of it: ``(..., S, 2)``."""
    disp = velocity * dt
    return state[..., None, :2] + fractions[:, None] * disp[..., None, :]


def rotate_move_step(state: FloatArray, command: FloatArray, dt: float) -> FloatArray:
    """One step of CrowdNav's unicycle: ``command (..., 2) = (v, r)``, ``r`` radians. The
    heading becomes ``theta + r`` first, then the position moves ``v dt`` along it; the new
    ``omega`` is ``r / dt``."""
    v, r = command[..., 0], command[..., 1]
    theta = wrap_angle(state[..., 2] + r)
    step = v * dt
    return _stack(
        state[..., 0] + step * np.cos(theta), state[..., 1] + step * np.sin(theta), theta, v, r / dt
    )


def rotate_move_positions(
    state: FloatArray, command: FloatArray, dt: float, fractions: FloatArray
) -> FloatArray:
    """Positions along a CrowdNav step at ``fractions (S,)``: ``(..., S, 2)``. The turn is
    instantaneous at the start, so the path is the straight segment to the end point."""
    v, r = command[..., 0], command[..., 1]
    theta = wrap_angle(state[..., 2] + r)
    step = v * dt
    disp = _stack(step * np.cos(theta), step * np.sin(theta))
    return state[..., None, :2] + fractions[:, None] * disp[..., None, :]
