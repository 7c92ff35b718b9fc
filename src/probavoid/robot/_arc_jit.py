"""The unicycle's rollout step, compiled (numba; loaded on the first rollout of a
:class:`~probavoid.robot.models.Unicycle`).

One step of :func:`probavoid.planners.lookahead.command_rollouts` — the tracking law
(:mod:`probavoid.robot.tracking`), ``Unicycle._clip`` twice (the law's own clip, then
``advance``'s) and the exact arc (:func:`probavoid.robot.kinematics.arc_step`) — in scalar
loops with the same operations in the same order, and the bearing's ``arctan2`` numpy's
own (:func:`probavoid._vecmath.atan2_into`: numba's differs from it in the last bit for
some inputs), so the rollouts agree with numpy's bit for bit (the suites' ``bench --json``
is unchanged). :func:`unicycle_rollouts` runs every step in one call.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from probavoid._vecmath import atan2_into, clip

FloatArray = NDArray[np.float64]
_TWO_PI = 2.0 * np.pi


@njit(cache=True, inline="always")
def _wrap(a: float) -> float:
    w = np.pi - np.mod(np.pi - a, _TWO_PI)
    return w + _TWO_PI if w <= -np.pi else w


@njit(cache=True, inline="always")
def clip_command(
    v: float, w: float, v0: float, w0: float, dt: float, limits: FloatArray
) -> tuple[float, float]:
    """``Unicycle._clip`` of the command ``(v, w)`` at a state of speed ``v0`` and turn
    rate ``w0``. ``limits``: ``v_min, v_max, w_max, a_max, alpha_max`` (``nan``: no
    limit)."""
    a_max, alpha_max = limits[3], limits[4]
    if not math.isnan(a_max):
        dv = a_max * dt
        v = clip(v, v0 - dv, v0 + dv)
    if not math.isnan(alpha_max):
        dw = alpha_max * dt
        w = clip(w, w0 - dw, w0 + dw)
    return clip(v, limits[0], limits[1]), clip(w, -limits[2], limits[2])


@njit(cache=True, inline="always")
def track_command(
    x: float, y: float, theta: float, v0: float, w0: float, tx: float, ty: float,
    phi: float, dt: float, limits: FloatArray,
) -> tuple[float, float]:  # fmt: skip
    """``Unicycle._track``: the tracking law's command from ``(x, y, theta)`` (speed ``v0``,
    turn rate ``w0``) towards ``(tx, ty)``, ``phi`` being numpy's ``arctan2(ty - y,
    tx - x)``."""
    dx = tx - x
    dy = ty - y
    d = np.hypot(dx, dy)
    p = phi if d > 0 else theta
    e = _wrap(p - theta)
    ce = np.cos(e)
    c = ce if ce >= 0.0 else 0.0  # np.maximum(cos e, 0)
    v = (d * c) / dt if c > 0 else 0.0
    w = e / dt
    return clip_command(clip(v, -1e100, 1e100), clip(w, -1e100, 1e100), v0, w0, dt, limits)


@njit(cache=True)
def unicycle_step(
    out: FloatArray, k: int, first: FloatArray, hold: FloatArray, phi: FloatArray,
    target: FloatArray, dt: float, limits: FloatArray, dxy: FloatArray,
) -> None:  # fmt: skip
    """Step ``k`` of the rollouts ``out (C, K + 1, 5)``: the states ``out[:, k + 1]`` one
    step after ``out[:, k]``. Rows with ``k < hold`` apply ``first (C, 2)``, the others
    the tracking law towards ``target (2,)`` with ``phi = arctan2(dxy[1], dxy[0])``
    (numpy's, ``(C,)``), ``dxy (2, C)`` being ``target`` less the positions at step ``k``;
    it is overwritten with those at step ``k + 1``. ``limits``: ``v_min, v_max, w_max,
    a_max, alpha_max`` (``nan``: no limit)."""
    for i in range(out.shape[0]):
        x, y, theta, v0, w0 = out[i, k, 0], out[i, k, 1], out[i, k, 2], out[i, k, 3], \
            out[i, k, 4]
        if k < hold[i]:
            v, w = first[i, 0], first[i, 1]
        else:  # the law (and its clip)
            v, w = track_command(x, y, theta, v0, w0, target[0], target[1], phi[i], dt,
                                 limits)  # fmt: skip
        v, w = clip_command(v, w, v0, w0, dt, limits)  # advance's clip
        half = 0.5 * w * dt
        sc = np.sin(half) / half if half != 0 else 1.0
        chord = v * dt * sc
        heading = theta + half
        nx = x + chord * np.cos(heading)
        ny = y + chord * np.sin(heading)
        out[i, k + 1, 0] = nx
        out[i, k + 1, 1] = ny
        out[i, k + 1, 2] = _wrap(theta + w * dt)
        out[i, k + 1, 3] = v
        out[i, k + 1, 4] = w
        dxy[0, i] = target[0] - nx
        dxy[1, i] = target[1] - ny


@njit(cache=True)
def unicycle_rollouts(
    out: FloatArray, first: FloatArray, hold: FloatArray, target: FloatArray, dt: float,
    limits: FloatArray, steps: int, svml: bool,
) -> None:  # fmt: skip
    """Every step of the rollouts ``out (C, steps + 1, 5)`` from their first states
    ``out[:, 0]`` (:func:`unicycle_step` after step; ``svml``:
    :data:`probavoid._vecmath.SVML`)."""
    c = out.shape[0]
    dxy = np.empty((2, c))
    phi = np.empty(c)
    for i in range(c):
        dxy[0, i] = target[0] - out[i, 0, 0]
        dxy[1, i] = target[1] - out[i, 0, 1]
    for k in range(steps):
        atan2_into(phi, dxy[1], dxy[0], c, svml)
        unicycle_step(out, k, first, hold, phi, target, dt, limits, dxy)


@njit(cache=True)
def first_commands(
    state: FloatArray, goal: FloatArray, lattice: FloatArray, dt: float, limits: FloatArray,
    svml: bool,
) -> FloatArray:  # fmt: skip
    """``(L + 4, 2)``: a unicycle's ``control_set`` at ``state (5,)`` from its raw
    ``lattice (L, 2)`` (``Unicycle._lattice``) — the lattice, the current command, braking
    and going straight, each clipped — then the tracking law towards ``goal (2,)``
    (``Unicycle.track``; ``svml``: :data:`probavoid._vecmath.SVML`)."""
    x, y, theta, v0, w0 = state[0], state[1], state[2], state[3], state[4]
    n_raw = lattice.shape[0]
    out = np.empty((n_raw + 4, 2))
    for i in range(n_raw + 3):
        if i < n_raw:
            cv, cw = lattice[i, 0], lattice[i, 1]
        elif i == n_raw:  # the current command
            cv, cw = v0, w0
        elif i == n_raw + 1:  # braking
            cv, cw = 0.0, 0.0
        else:  # straight on
            cv, cw = v0, 0.0
        out[i, 0], out[i, 1] = clip_command(cv, cw, v0, w0, dt, limits)
    phi = np.empty(1)
    atan2_into(phi, np.array([goal[1] - y]), np.array([goal[0] - x]), 1, svml)
    out[n_raw + 3, 0], out[n_raw + 3, 1] = track_command(x, y, theta, v0, w0, goal[0],
                                                         goal[1], phi[0], dt, limits)
    return out


@njit(cache=True)
def rollouts_from(
    state: FloatArray, first: FloatArray, hold: FloatArray, goal: FloatArray, dt: float,
    limits: FloatArray, steps: int, svml: bool,
) -> FloatArray:  # fmt: skip
    """``(C, steps + 1, 5)``: :func:`unicycle_rollouts` of the commands ``first (C, 2)``
    held for ``hold (C,)`` steps, every one from ``state (5,)``."""
    out = np.empty((first.shape[0], steps + 1, 5))
    for i in range(first.shape[0]):
        out[i, 0] = state
    unicycle_rollouts(out, first, hold, goal, dt, limits, steps, svml)
    return out


@njit(cache=True)
def chord_need(first: FloatArray, dt: float, tol: float) -> float:
    """The most chords any command of ``first (C, 2)`` needs over a step, before
    rounding up (:func:`probavoid.robot.models.chord_samples_each` of a unicycle): 0 for
    none."""
    need = 0.0
    for i in range(first.shape[0]):
        speed, angle = abs(first[i, 0]), abs(first[i, 1]) * dt
        a = math.sqrt(speed * angle * dt / (8.0 * tol))
        b = angle / np.pi
        n = a if (a >= b or a != a) else b
        need = n if n > need else need
    return need


@njit(cache=True)
def arc_points(state: FloatArray, first: FloatArray, dt: float, samples: int) -> FloatArray:
    """``(C, samples + 1, 2)``: the positions along each arc of ``first (C, 2)`` from
    ``state (5,)`` at the fractions ``0, 1/samples, ..., 1`` of the step
    (:func:`probavoid.robot.kinematics.arc_positions`, the same operations in the same
    order)."""
    c = first.shape[0]
    out = np.empty((c, samples + 1, 2))
    x, y, theta = state[0], state[1], state[2]
    for j in range(samples + 1):
        t = (j / samples) * dt
        for i in range(c):
            v, w = first[i, 0], first[i, 1]
            half = 0.5 * w * t
            sc = np.sin(half) / half if half != 0 else 1.0
            chord = v * t * sc
            heading = theta + half
            out[i, j, 0] = x + chord * np.cos(heading)
            out[i, j, 1] = y + chord * np.sin(heading)
    return out
