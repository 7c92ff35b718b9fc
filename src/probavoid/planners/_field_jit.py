"""The predictive planner's region repulsion over its candidates, compiled (numba).

:func:`region_repulsion` is the part of
:meth:`probavoid.planners.predictive.PredictivePlanner._region_repulsion` that runs over
every candidate × obstacle × horizon — the forward capsule, :func:`radial_clearance`,
:func:`bounded_repulsion`, the time weights, the positions past the goal, the most over the
horizons and the sum over the obstacles — with numpy's operations in numpy's order (the
sum over the obstacles as numpy sums a row: pairwise, in blocks of 8), so its numbers are
numpy's bit for bit (``tests/test_predictive.py`` checks it). What depends on the
obstacles alone (the regions' inverse shapes, their centres, the clearance at a centre) the
caller computes with numpy.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from probavoid._vecmath import argmin, clip, maximum, minimum, row_sum
from probavoid.robot._arc_jit import arc_points, chord_need, first_commands, rollouts_from

FloatArray = NDArray[np.float64]


@njit(cache=True)
def region_repulsion(
    path: FloatArray, centre: FloatArray, vel: FloatArray, q_inv: FloatArray,
    at_centre: FloatArray, capsule: bool, span: float, v2_safe: FloatArray,
    influence: float, radius: float, bounded: bool, weights: FloatArray, weighted: bool,
    done: NDArray[np.bool_], masked: bool,
) -> FloatArray:  # fmt: skip
    """``(C,)``: ``sum_n max_h w_h phi(d_cnh)`` for the robot at ``path (C, H, 2)``
    against the regions centred at ``centre (N, H, 2)`` with inverse shapes ``q_inv
    (N, H, 2, 2)``; ``at_centre (N, H)``: the clearance of a point at the centre;
    ``capsule``: stretch each region forward along ``vel (N, 2)`` by up to ``span`` steps
    (``v2_safe``: ``|v|^2``, 1 where 0); ``radius`` (at least 1e-9) and ``influence`` of
    :func:`bounded_repulsion`; ``weights (H,)`` if ``weighted``; ``done (C, H)`` if
    ``masked``: positions that do not count."""
    n_c, n_h = path.shape[0], path.shape[1]
    n_o = centre.shape[0]
    out = np.empty(n_c)
    best = np.empty(n_o)
    for c in range(n_c):
        for o in range(n_o):
            top = -np.inf
            v0, v1 = vel[o, 0], vel[o, 1]
            for h in range(n_h):
                p0 = path[c, h, 0] - centre[o, h, 0]
                p1 = path[c, h, 1] - centre[o, h, 1]
                if capsule:
                    dot = 0.0
                    dot += p0 * v0
                    dot += p1 * v1
                    s = clip(dot / v2_safe[o], 0.0, span)
                    p0 = p0 - s * v0
                    p1 = p1 - s * v1
                m2 = (q_inv[o, h, 0, 0] * (p0 * p0) + 2.0 * q_inv[o, h, 0, 1] * p0 * p1) \
                    + q_inv[o, h, 1, 1] * (p1 * p1)
                m = math.sqrt(maximum(m2, 0.0))
                if m > 0:
                    d = math.hypot(p0, p1) * (1.0 - 1.0 / m)
                else:
                    d = at_centre[o, h]
                if bounded:
                    if d >= 0:
                        x = clip(1.0 - d / influence, 0.0, 1.0)
                        phi = x * x
                    else:
                        nd = -d
                        phi = 1.0 + (nd if nd <= radius else radius) / radius
                else:
                    de = d if d >= 1e-3 else 1e-3
                    phi = (1.0 / de - 1.0 / influence) * influence if d < influence else 0.0
                if weighted:
                    phi = phi * weights[h]
                if masked and done[c, h]:
                    phi = 0.0
                if phi > top or h == 0:
                    top = phi
            best[o] = top
        out[c] = row_sum(best, 0, n_o)
    return out


@njit(cache=True)
def sweep_violation(
    sweep: FloatArray, pos: FloatArray, disc_c: FloatArray, ts: FloatArray,
    disc_r: FloatArray, need: float,
) -> FloatArray:  # fmt: skip
    """``(C,)``: the first-step safety violation of a robot model's candidates
    (``PredictivePlanner._violation`` of their swept distances): for each candidate's
    points ``sweep (C, S + 1, 2)`` at the fractions ``ts (S + 1,)`` of the step and each
    obstacle's reach disc (centre ``pos + ts disc_c``, radius ``ts disc_r``), the
    shortfall of the least clearance against ``need``, per ``need``, summed over the
    obstacles (as numpy sums a row)."""
    n_c, n_s = sweep.shape[0], sweep.shape[1]
    n_o = pos.shape[0]
    out = np.empty(n_c)
    short = np.empty(n_o)
    scale = need if need >= 1e-9 else 1e-9
    for c in range(n_c):
        for o in range(n_o):
            worst = np.inf
            for s in range(n_s):
                r0 = sweep[c, s, 0] - (pos[o, 0] + ts[s] * disc_c[o, 0])
                r1 = sweep[c, s, 1] - (pos[o, 1] + ts[s] * disc_c[o, 1])
                gap = np.hypot(r0, r1) - ts[s] * disc_r[o]
                if gap < worst or s == 0:
                    worst = gap
            v = (need - worst) / scale
            short[o] = maximum(v, 0.0)
        out[c] = row_sum(short, 0, n_o)
    return out


@njit(cache=True)
def unicycle_candidates(
    state: FloatArray, goal: FloatArray, lattice: FloatArray, block_holds: FloatArray,
    reach: float, dt: float, limits: FloatArray, steps: int, at: NDArray[np.intp],
    radius: float, samples: int, tol: float, max_chords: float, idle: float, svml: bool,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, NDArray[np.bool_],
           float]:  # fmt: skip
    """The candidates of ``PredictivePlanner._command`` for a unicycle, up to the regions:
    first commands ``(C, 2)`` (``model_candidates``: the model's raw ``lattice`` with its
    current command, braking and going straight, clipped, and the tracking law, in one
    block per hold of ``block_holds`` metres), first-step displacements ``(C, 2)``, the
    attraction ``(C,)`` (``_model_attraction`` of each block row's first step followed by
    the tracking law, ``reach``: ``v dt``), the first steps' arcs ``(C, S + 1, 2)`` (at
    least ``samples`` chords, within ``tol`` of the arc), the rollouts' positions at the
    steps ``at + 1`` ``(C, A, 2)`` and which of those come after the arrival within
    ``radius`` of the goal ``(C, A)``; last, the most chords a first step needs (more than
    ``max_chords``: no arcs, and the caller raises)."""
    x, y = state[0], state[1]
    n_blocks = block_holds.shape[0]
    block = first_commands(state, goal, lattice, dt, limits, svml)
    b = block.shape[0]
    c = b * n_blocks
    # the rollouts: every candidate, then each block row for one step and the law after
    first = np.empty((c + b, 2))
    hold = np.empty(c + b)
    for k in range(n_blocks):
        per_step = np.ceil(block_holds[k] / reach - 1e-9)
        held = minimum(float(steps), maximum(1.0, per_step))
        law = minimum(float(steps), maximum(1.0, np.ceil(0.0 / reach - 1e-9)))
        for i in range(b):
            first[k * b + i] = block[i]
            hold[k * b + i] = held if i < b - 1 else law
    for i in range(b):
        first[c + i] = block[i]
        hold[c + i] = 1.0
    out = rollouts_from(state, first, hold, goal, dt, limits, steps, svml)
    delta = np.empty((c, 2))
    for i in range(c):
        delta[i, 0], delta[i, 1] = out[i, 1, 0] - x, out[i, 1, 1] - y
    # the attraction of each block row: its first step, then the law to the goal
    d0 = np.hypot(goal[0] - x, goal[1] - y)
    attraction = np.empty(c)
    d = np.empty(steps)
    for i in range(b):
        r = c + i
        for k in range(steps):
            d[k] = np.hypot(out[r, k + 1, 0] - goal[0], out[r, k + 1, 1] - goal[1]) / reach
        arrival = d[steps - 1]
        for k in range(steps - 1):
            d[k] = minimum(d[k], 1.0)
        arrival = row_sum(d, 0, steps - 1) + arrival
        step1 = np.hypot(out[r, 1, 0] - x, out[r, 1, 1] - y)
        idle_cost = idle * (1.0 - minimum(step1 / reach, 1.0))
        a = 1.0 + arrival - d0 / reach + idle_cost
        for k in range(n_blocks):
            attraction[k * b + i] = a
    need = chord_need(block, dt, tol)
    sweep = np.empty((c, 1, 2))
    if need <= max_chords:
        arcs = arc_points(state, block, dt, max(samples, max(1, math.ceil(need))))
        sweep = np.empty((c, arcs.shape[1], 2))
        for k in range(n_blocks):
            sweep[k * b : (k + 1) * b] = arcs
    # the rollouts at the sampled horizons, and which come after the arrival there
    n_at = at.shape[0]
    sampled = np.empty((c, n_at, 2))
    done = np.zeros((c, n_at), dtype=np.bool_)
    for i in range(c):
        before = False
        for j in range(n_at):
            px, py = out[i, at[j] + 1, 0], out[i, at[j] + 1, 1]
            sampled[i, j, 0], sampled[i, j, 1] = px, py
            done[i, j] = before
            before = before or np.hypot(px - goal[0], py - goal[1]) <= radius
    return first[:c], delta, attraction, sweep, sampled, done, need


@njit(cache=True)
def field_choice(
    cost: FloatArray, rep: FloatArray, gain: float, viol: FloatArray, safety: bool,
    violation: float, x: FloatArray, delta: FloatArray, goal: FloatArray, best: float,
    ground_m: float, ground_weight: float, smooth: float, prev: FloatArray, reach: float,
    obstacles: bool,
) -> int:  # fmt: skip
    """The end of ``PredictivePlanner._command`` without walls: to the attraction ``cost``
    the repulsion ``gain rep`` and the safety check's ``violation (1 + viol)`` where
    ``viol > 0`` (with ``obstacles``; the latter with ``safety``), the ground lost
    (``ground_weight`` per ``v dt`` beyond ``best + ground_m``) and the change of step
    (``smooth`` per ``v dt`` from ``prev``); the cheapest candidate (numpy's argmin)."""
    n = cost.shape[0]
    out = np.empty(n)
    scale = reach if reach >= 1e-12 else 1e-12
    for i in range(n):
        v = cost[i]
        if obstacles:
            v = v + gain * rep[i]
            if safety:
                v = v + (violation * (1.0 + viol[i]) if viol[i] > 0 else 0.0)
        if ground_weight > 0:
            lost = maximum(np.hypot(x[0] + delta[i, 0] - goal[0], x[1] + delta[i, 1] - goal[1])
                           - best - ground_m, 0.0)  # fmt: skip
            v = v + ground_weight * lost / scale
        if smooth > 0:
            v = v + smooth * np.hypot(delta[i, 0] - prev[0], delta[i, 1] - prev[1]) / scale
        out[i] = v
    return argmin(out)


#: LAPACK's relative machine precision (``dlamch('E')``) and its square.
_EPS = 2.0**-53
_EPS2 = _EPS * _EPS


@njit(cache=True, inline="always")
def largest_eigenvalue(a: float, b: float, c: float) -> float:
    """The larger eigenvalue of the symmetric ``[[a, b], [b, c]]`` as
    ``numpy.linalg.eigvalsh`` computes it (LAPACK's ``dsyevd``: for ``n = 2``, ``dsterf``'s
    two tests for a negligible off-diagonal, then ``dlae2``)."""
    if b == 0.0 or abs(b) <= (math.sqrt(abs(a)) * math.sqrt(abs(c))) * _EPS:
        return a if a >= c else c
    e2 = b * b
    if abs(e2) <= _EPS2 * abs(a * c):
        return a if a >= c else c
    rte = math.sqrt(e2)
    sm = a + c
    adf = abs(a - c)
    ab = abs(rte + rte)
    if abs(a) > abs(c):
        acmx, acmn = a, c
    else:
        acmx, acmn = c, a
    if adf > ab:
        rt = adf * math.sqrt(1.0 + (ab / adf) ** 2)
    elif adf < ab:
        rt = ab * math.sqrt(1.0 + (adf / ab) ** 2)
    else:
        rt = ab * math.sqrt(2.0)
    if sm < 0:
        rt1 = 0.5 * (sm - rt)
    elif sm > 0:
        rt1 = 0.5 * (sm + rt)
    else:
        return 0.5 * rt
    rt2 = (acmx / rt1) * acmn - (rte / rt1) * rte
    return rt1 if rt1 >= rt2 else rt2


@njit(cache=True)
def largest_eigenvalues(q: FloatArray) -> FloatArray:
    """``(n,)`` :func:`largest_eigenvalue` of each symmetric ``q (n, 2, 2)`` (its lower
    triangle, as ``eigvalsh`` reads it)."""
    out = np.empty(q.shape[0])
    for i in range(q.shape[0]):
        out[i] = largest_eigenvalue(q[i, 0, 0], q[i, 1, 0], q[i, 1, 1])
    return out


@njit(cache=True)
def region_shapes(
    pos: FloatArray, vel: FloatArray, cov: FloatArray, hs: FloatArray, top: FloatArray,
    k: float, cap: bool, radius: float, eps_cov: float, minor_ratio: float,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:  # fmt: skip
    """What ``PredictivePlanner._region_repulsion`` hands :func:`region_repulsion`, from
    the regions of ``obstacle_regions`` before their cap (``pos, vel (N, 2)``, ``cov
    (N, H, 2, 2)`` at the horizons ``hs (H,)``, the fastest steps ``top (N,)``): with
    ``cap``, each principal standard deviation capped at ``h top / k``
    (``cap_covariance``, its axes by ``region.principal_axes``), then grown by ``radius``
    (``inflated_shape``, ``eps_cov`` on the diagonal) and inverted (``_inverse_2x2``): the
    inverse shapes ``(N, H, 2, 2)``, the centres ``pos + h vel (N, H, 2)``, the clearance
    of a point at a centre ``(N, H)`` (minus the major semi-axis, LAPACK's eigenvalue)
    and ``|v|^2`` (1 where 0) ``(N,)``."""
    n, n_h = cov.shape[0], cov.shape[1]
    q_inv = np.empty((n, n_h, 2, 2))
    centre = np.empty((n, n_h, 2))
    at_centre = np.empty((n, n_h))
    v2_safe = np.empty(n)
    kk = k * k
    for o in range(n):
        v2 = vel[o, 0] * vel[o, 0] + vel[o, 1] * vel[o, 1]
        v2_safe[o] = v2 if v2 > 0 else 1.0
        for j in range(n_h):
            a, b, d = cov[o, j, 0, 0], cov[o, j, 0, 1], cov[o, j, 1, 1]
            b10 = cov[o, j, 1, 0]
            if cap:  # cap_covariance
                half_tr = 0.5 * (a + d)
                half_diff = 0.5 * (a - d)
                rad = np.hypot(half_diff, b)
                lam1 = maximum(half_tr + rad, 0.0)
                det = a * d - b * b
                safe = lam1 if lam1 > 0 else 1.0
                lam2 = maximum(det, 0.0) / safe if lam1 > 0 else 0.0
                lam2 = 0.0 if lam2 <= minor_ratio * lam1 else minimum(lam2, lam1)
                r = rad if rad > 0 else 1.0
                p, q = half_diff / r, b / r
                vx = 1.0 + p if half_diff >= 0 else q
                vy = q if half_diff >= 0 else 1.0 - p
                sign = -1.0 if vx < 0 else 1.0
                norm = math.sqrt(vx * vx + vy * vy)
                m0, m1 = sign * vx / norm, sign * vy / norm
                std = hs[j] * top[o] / k
                limit = std * std
                l1, l2 = minimum(lam1, limit), minimum(lam2, limit)
                u00, u01, u10, u11 = m0 * m0, m0 * m1, m1 * m0, m1 * m1
                a = l1 * u00 + l2 * (1.0 - u00)
                b = l1 * u01 + l2 * (0.0 - u01)
                b10 = l1 * u10 + l2 * (0.0 - u10)
                d = l1 * u11 + l2 * (1.0 - u11)
            # inflated_shape
            c00, c01, c10, c11 = a * kk, b * kk, b10 * kk, d * kk
            s = math.sqrt(0.5 * maximum(c00 + c11, 0.0))
            f = radius / (s if s > 0 else 1.0) if s > 0 else 0.0
            rr, sr = radius * radius, s * radius
            q00 = (((c00 + rr * 1.0) + f * c00) + sr * 1.0) + eps_cov * 1.0
            q01 = (((c01 + rr * 0.0) + f * c01) + sr * 0.0) + eps_cov * 0.0
            q10 = (((c10 + rr * 0.0) + f * c10) + sr * 0.0) + eps_cov * 0.0
            q11 = (((c11 + rr * 1.0) + f * c11) + sr * 1.0) + eps_cov * 1.0
            # _inverse_2x2
            det = q00 * q11 - q01 * q10
            i00, i01, i10, i11 = q11 / det, -q01 / det, -q10 / det, q00 / det
            q_inv[o, j, 0, 0], q_inv[o, j, 0, 1] = i00, i01
            q_inv[o, j, 1, 0], q_inv[o, j, 1, 1] = i10, i11
            centre[o, j, 0] = pos[o, 0] + hs[j] * vel[o, 0]
            centre[o, j, 1] = pos[o, 1] + hs[j] * vel[o, 1]
            at_centre[o, j] = -math.sqrt(1.0 / largest_eigenvalue(i00, i10, i11))
    return q_inv, centre, at_centre, v2_safe


def _eigvalsh_probe() -> bool:
    """Whether :func:`largest_eigenvalue` is ``numpy.linalg.eigvalsh``'s on a probe set
    (this numpy's LAPACK): every scale, thin and round, diagonal and equal-diagonal."""
    rng = np.random.default_rng(20261225)
    n = 4096
    l1 = 10.0 ** rng.uniform(-4, 4, n)
    l2 = l1 * 10.0 ** rng.uniform(-10, 0, n)
    th = rng.uniform(0, np.pi, n)
    c, s = np.cos(th), np.sin(th)
    q = np.empty((n, 2, 2))
    q[:, 0, 0] = l1 * c * c + l2 * s * s
    q[:, 1, 1] = l1 * s * s + l2 * c * c
    q[:, 0, 1] = q[:, 1, 0] = (l1 - l2) * c * s
    q[: n // 8, 0, 1] = q[: n // 8, 1, 0] = 0.0
    q[n // 8 : n // 4, 1, 1] = q[n // 8 : n // 4, 0, 0]
    return bool(np.array_equal(largest_eigenvalues(q), np.linalg.eigvalsh(q).max(axis=-1)))


#: Whether the compiled largest eigenvalue reproduces this numpy's (its LAPACK's) on the
#: probe set; if not, the planner takes the clearance at a centre from numpy.
EIGVALSH_EXACT = _eigvalsh_probe()
