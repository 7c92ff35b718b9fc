"""The sampled MPC's step, compiled in one call (numba; loaded on the first such step).

Without walls, from the futures' draws on: :func:`unicycle_choice` is
:meth:`probavoid.planners.sampled.SampledPlanner.model_command` for a
:class:`~probavoid.robot.models.Unicycle` (the plans: the model's lattice of first commands,
each held, then the tracking law, by the rollout kernel of :mod:`probavoid.robot._arc_jit`),
:func:`holonomic_choice` its step without a robot model (the plans of
:func:`~probavoid.planners.sampled.robot_plans`); both then cost the plans (mean distance to
the goal, the risk over the sampled futures, the watchdog's deadline), check the first step
against the reach discs and choose. Every part is the kernel, or the transcription, of the
numpy code it stands for, with the same operations in the same order (numpy's pairwise sum of
a row, numpy's ``arctan2``: :mod:`probavoid._vecmath`), so the step is the numpy path's, bit
for bit (``tests/test_sampled.py`` holds the two to it). Done in one call because, at the node's
20 Hz, the interpreted code between the kernels cost more than the kernels.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from probavoid._vecmath import argmin, maximum, minimum, row_sum
from probavoid.planners import _hits
from probavoid.planners._obstacles_jit import future_laws, reach_discs
from probavoid.robot._arc_jit import arc_points, chord_need, first_commands, rollouts_from

FloatArray = NDArray[np.float64]


@njit(cache=True)
def unicycle_plans(
    state: FloatArray, goal: FloatArray, lattice: FloatArray, holds: FloatArray, dt: float,
    limits: FloatArray, steps: int, svml: bool,
) -> tuple[FloatArray, FloatArray]:  # fmt: skip
    """:func:`probavoid.planners.sampled.model_plans` of a unicycle: the first commands
    ``(P, 2)`` and positions ``(P, steps + 1, 2)``. ``lattice``: the model's raw lattice
    (``Unicycle._lattice``), to which ``control_set`` adds the current command, braking and
    going straight, every row clipped; each held for each of ``holds``, then the tracking
    law from the start, held one step."""
    block = first_commands(state, goal, lattice, dt, limits, svml)
    n_lat, n_hold = block.shape[0] - 1, holds.shape[0]
    n = n_lat * n_hold + 1
    first = np.empty((n, 2))
    hold = np.empty(n)
    for i in range(n_lat):
        for j in range(n_hold):
            first[i * n_hold + j] = block[i]
            hold[i * n_hold + j] = holds[j]
    first[n - 1] = block[n_lat]
    hold[n - 1] = 1.0
    out = rollouts_from(state, first, hold, goal, dt, limits, steps, svml)
    plans = np.empty((n, steps + 1, 2))
    for i in range(n):
        for k in range(steps + 1):
            plans[i, k, 0], plans[i, k, 1] = out[i, k, 0], out[i, k, 1]
    return first, plans


@njit(cache=True)
def plan_costs(
    plans: FloatArray, goal: FloatArray, step: float, deadline: bool, ahead_lo: int,
    ahead_hi: int, best: float, deadline_cost: float, points: FloatArray,
    starts: NDArray[np.intp], lengths: NDArray[np.intp], window: int, sigma: float,
    u: FloatArray, jitter: FloatArray, slot: NDArray[np.intp], unknown_step: float,
    reach: float, gamma: float, lam: float, svml: bool,
) -> FloatArray:  # fmt: skip
    """:meth:`~probavoid.planners.sampled.SampledPlanner.plan_cost` without walls, ``(P,)``
    for the plans ``(P, H + 1, 2)``: the mean distance to ``goal`` over the plan steps per
    ``step`` metres; with histories (``points, starts, lengths``), ``lam`` times the risk
    (:func:`probavoid.planners._hits.plan_risk`, hits within ``reach``, discount ``gamma``)
    over the futures drawn from ``u``, ``jitter`` and ``slot``
    (:func:`probavoid.planners._hits.futures`, laws from the last ``window`` moves less the
    noise ``sigma``, ``unknown_step`` for an obstacle seen once); with ``deadline``,
    ``deadline_cost`` more for a plan none of whose positions ``ahead_lo : ahead_hi`` comes
    nearer the goal than ``best``."""
    n_plans, h = plans.shape[0], plans.shape[1] - 1
    cost = np.empty(n_plans)
    row = np.empty(h)
    for p in range(n_plans):
        for k in range(h):
            row[k] = np.hypot(goal[0] - plans[p, k + 1, 0], goal[1] - plans[p, k + 1, 1])
        cost[p] = row_sum(row, 0, h) / h / step
    if starts.shape[0]:
        pos, kind, law = future_laws(points, starts, lengths, window, sigma, svml)
        fut = _hits.futures(pos, kind, law, u, jitter, slot, unknown_step)
        risk = _hits.plan_risk(plans, fut, reach, gamma)
        for p in range(n_plans):
            cost[p] = cost[p] + lam * risk[p]
    if deadline:
        for p in range(n_plans):
            miss = 1.0
            for k in range(ahead_lo, ahead_hi):
                if np.hypot(goal[0] - plans[p, k, 0], goal[1] - plans[p, k, 1]) < best:
                    miss = 0.0
                    break
            cost[p] = cost[p] + deadline_cost * miss
    return cost


@njit(cache=True)
def pick(cost: FloatArray, clear: FloatArray, clear_need: float) -> int:
    """``SampledPlanner._choose``'s choice without walls: the cheapest plan whose first step
    keeps ``clear_need`` from the reach discs (``clear (P,)``); failing that, the one of
    most clearance."""
    n = cost.shape[0]
    masked = np.empty(n)
    neg = np.empty(n)
    any_ok = False
    for p in range(n):
        ok = clear[p] >= clear_need
        any_ok = any_ok or ok
        masked[p] = cost[p] if ok else np.inf
        neg[p] = -clear[p]
    return argmin(masked) if any_ok else argmin(neg)


@njit(cache=True)
def holonomic_choice(
    x: FloatArray, goal: FloatArray, move: FloatArray, k: FloatArray, t: FloatArray,
    held_steps: FloatArray, step: float, deadline: bool, ahead_lo: int, ahead_hi: int,
    best: float, deadline_cost: float, points: FloatArray, starts: NDArray[np.intp],
    lengths: NDArray[np.intp], window: int, sigma: float, u: FloatArray, jitter: FloatArray,
    slot: NDArray[np.intp], unknown_step: float, reach: float, gamma: float, lam: float,
    disc_window: int, disc_args: FloatArray, clear_need: float, taus: FloatArray,
    svml: bool,
) -> tuple[int, FloatArray]:  # fmt: skip
    """``SampledPlanner._plan`` without walls, for the robot at ``x``: the plan taken and
    the plans ``(P, H + 1, 2)`` (:func:`probavoid.planners.sampled.robot_plans` from its
    cached moves ``move, k, t, held_steps`` and ``step``), costed by :func:`plan_costs`,
    their straight first steps checked against the reach discs at the fractions ``taus``
    (:func:`probavoid.planners._hits.first_step_clearance`) and chosen by :func:`pick`."""
    n_plans, h = move.shape[0], t.shape[1]
    plans = np.empty((n_plans, h + 1, 2))
    for p in range(n_plans):
        plans[p, 0, 0], plans[p, 0, 1] = x[0], x[1]
        g0 = goal[0] - (x[0] + k[p] * move[p, 0])
        g1 = goal[1] - (x[1] + k[p] * move[p, 1])
        dist = np.hypot(g0, g1)
        scale = maximum(dist, 1e-12)
        unit0, unit1 = g0 / scale, g1 / scale
        for j in range(h):
            go = minimum(maximum(t[0, j] - k[p], 0.0) * step, dist)
            plans[p, j + 1, 0] = (x[0] + held_steps[p, j] * move[p, 0]) + go * unit0
            plans[p, j + 1, 1] = (x[1] + held_steps[p, j] * move[p, 1]) + go * unit1
    cost = plan_costs(plans, goal, step, deadline, ahead_lo, ahead_hi, best, deadline_cost,
                      points, starts, lengths, window, sigma, u, jitter, slot, unknown_step,
                      reach, gamma, lam, svml)  # fmt: skip
    if not starts.shape[0]:
        return argmin(cost), plans
    pos, _, disc_c, disc_r = reach_discs(points, starts, lengths, disc_window, disc_args[0],
                                         disc_args[1], disc_args[2], disc_args[3])
    first = np.empty((n_plans, 2))
    for p in range(n_plans):
        first[p, 0], first[p, 1] = plans[p, 1, 0], plans[p, 1, 1]
    clear = _hits.first_step_clearance(x, first, pos, disc_c, disc_r, taus)
    return pick(cost, clear, clear_need), plans


@njit(cache=True)
def unicycle_choice(
    state: FloatArray, goal: FloatArray, lattice: FloatArray, holds: FloatArray, dt: float,
    limits: FloatArray, steps: int, step: float, deadline: bool, ahead_lo: int,
    ahead_hi: int, best: float, deadline_cost: float, points: FloatArray,
    starts: NDArray[np.intp], lengths: NDArray[np.intp], window: int, sigma: float,
    u: FloatArray, jitter: FloatArray, slot: NDArray[np.intp], unknown_step: float,
    reach: float, gamma: float, lam: float, disc_window: int, disc_args: FloatArray,
    clear_need: float,
    samples: int, tol: float, max_chords: float, svml: bool,
) -> tuple[int, FloatArray, FloatArray]:  # fmt: skip
    """The plan :meth:`~probavoid.planners.sampled.SampledPlanner.model_command` takes,
    the first commands and the plans' positions: an index into :func:`unicycle_plans`'
    rows (-1 if a first step would need more than ``max_chords`` chords) and those rows
    ``(P, 2)`` and ``(P, steps + 1, 2)``: the plans costed by :func:`plan_costs`, each
    distinct first step's arc (at least ``samples`` chords, within ``tol`` of it) checked
    against the reach discs (:func:`probavoid.planners._obstacles_jit.reach_discs` with
    ``disc_window`` and ``disc_args``: ``floor, unknown_step, min_step, grow``) and chosen
    by :func:`pick`."""
    first, plans = unicycle_plans(state, goal, lattice, holds, dt, limits, steps, svml)
    n_plans, n_hold = first.shape[0], holds.shape[0]
    cost = plan_costs(plans, goal, step, deadline, ahead_lo, ahead_hi, best, deadline_cost,
                      points, starts, lengths, window, sigma, u, jitter, slot, unknown_step,
                      reach, gamma, lam, svml)  # fmt: skip
    n_obs = starts.shape[0]
    if not n_obs:
        return argmin(cost), first, plans
    # the distinct first steps: each lattice command's (held for every hold), the law's
    n_lat = (n_plans - 1) // n_hold
    distinct = np.empty((n_lat + 1, 2))
    for i in range(n_lat):
        distinct[i] = first[i * n_hold]
    distinct[n_lat] = first[n_plans - 1]
    need = chord_need(distinct, dt, tol)
    if not need <= max_chords:
        return -1, first, plans
    path = arc_points(state, distinct, dt, max(samples, max(1, math.ceil(need))))
    pos, _, disc_c, disc_r = reach_discs(points, starts, lengths, disc_window, disc_args[0],
                                         disc_args[1], disc_args[2], disc_args[3])
    clear_distinct = _hits.path_disc_clearance(path, pos, disc_c, disc_r)
    clear = np.empty(n_plans)
    for p in range(n_plans):
        clear[p] = clear_distinct[min(p // n_hold, n_lat)]
    return pick(cost, clear, clear_need), first, plans
