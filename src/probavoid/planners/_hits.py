"""The compiled hit test of the ``sampled`` planner (numba; loaded on its first plan, so
that importing the planners does not load numba)."""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


@njit(cache=True)
def _segments_hit(
    r0x: float, r0y: float, r1x: float, r1y: float,
    o0x: float, o0y: float, o1x: float, o1y: float, r2: float,
) -> bool:  # fmt: skip
    """Whether a robot going ``r0 -> r1`` and an obstacle going ``o0 -> o1`` over the same
    step come closer than ``sqrt(r2)`` (both moving straight)."""
    qx0, qy0 = o0x - r0x, o0y - r0y
    dx = o1x - r1x - qx0
    dy = o1y - r1y - qy0
    dd = dx * dx + dy * dy
    s = 0.0
    if dd > 1e-12:
        s = min(1.0, max(0.0, -(qx0 * dx + qy0 * dy) / dd))
    qx = qx0 + s * dx
    qy = qy0 + s * dy
    return qx * qx + qy * qy < r2


@njit(cache=True)
def plan_hits(plans: FloatArray, futures: FloatArray, reach: float, gamma: float) -> FloatArray:
    """:func:`probavoid.planners.sampled.plan_hits`, compiled.

    Exact, and faster than testing every pair: each obstacle's moves over a step, in all
    its futures, lie in a box; a plan's move is tested against an obstacle's futures only
    where its own box comes within ``reach`` of that one, and only against the futures it
    has not yet hit."""
    n_plans, h1, _ = plans.shape
    n_fut, _, n_obs, _ = futures.shape
    r2 = reach * reach
    out = np.zeros((n_plans, n_fut))
    box = np.empty((h1 - 1, n_obs, 4))  # per step and obstacle: min x, min y, max x, max y
    for t in range(h1 - 1):
        for n in range(n_obs):
            box[t, n, 0] = box[t, n, 1] = np.inf
            box[t, n, 2] = box[t, n, 3] = -np.inf
        for m in range(n_fut):
            for k in (t, t + 1):
                for n in range(n_obs):
                    x, y = futures[m, k, n, 0], futures[m, k, n, 1]
                    box[t, n, 0] = min(box[t, n, 0], x)
                    box[t, n, 1] = min(box[t, n, 1], y)
                    box[t, n, 2] = max(box[t, n, 2], x)
                    box[t, n, 3] = max(box[t, n, 3], y)
    pad = reach * (1.0 + 1e-9) + 1e-9  # a touch wider than needed: never cull a hit
    alive = np.empty(n_fut, dtype=np.int64)
    for p in range(n_plans):
        for m in range(n_fut):
            alive[m] = m
        left = n_fut
        w = 1.0
        for t in range(h1 - 1):
            r0x, r0y = plans[p, t, 0], plans[p, t, 1]
            r1x, r1y = plans[p, t + 1, 0], plans[p, t + 1, 1]
            lx, hx = min(r0x, r1x) - pad, max(r0x, r1x) + pad
            ly, hy = min(r0y, r1y) - pad, max(r0y, r1y) + pad
            for n in range(n_obs):
                if box[t, n, 0] > hx or box[t, n, 2] < lx or box[t, n, 1] > hy or box[t, n, 3] < ly:
                    continue
                j = 0
                while j < left:
                    m = alive[j]
                    if _segments_hit(r0x, r0y, r1x, r1y,
                                     futures[m, t, n, 0], futures[m, t, n, 1],
                                     futures[m, t + 1, n, 0], futures[m, t + 1, n, 1], r2):
                        out[p, m] = w
                        left -= 1
                        alive[j] = alive[left]  # the futures not yet hit, in any order
                    else:
                        j += 1
                if left == 0:
                    break
            if left == 0:
                break
            w *= gamma
    return out


@njit(cache=True)
def plan_hits_all_pairs(
    plans: FloatArray, futures: FloatArray, reach: float, gamma: float
) -> FloatArray:
    """:func:`plan_hits` testing every plan against every obstacle (the reference the
    tests hold it to)."""
    n_plans, h1, _ = plans.shape
    n_fut, _, n_obs, _ = futures.shape
    r2 = reach * reach
    out = np.zeros((n_plans, n_fut))
    for p in range(n_plans):
        for m in range(n_fut):
            w = 1.0
            for t in range(h1 - 1):
                hit = False
                for n in range(n_obs):
                    if _segments_hit(plans[p, t, 0], plans[p, t, 1],
                                     plans[p, t + 1, 0], plans[p, t + 1, 1],
                                     futures[m, t, n, 0], futures[m, t, n, 1],
                                     futures[m, t + 1, n, 0], futures[m, t + 1, n, 1], r2):
                        hit = True
                        break
                if hit:
                    out[p, m] = w
                    break
                w *= gamma
    return out


@njit(cache=True)
def plan_risk(plans: FloatArray, futures: FloatArray, reach: float, gamma: float) -> FloatArray:
    """:func:`probavoid.planners.sampled.plan_risk`, compiled."""
    hits = plan_hits(plans, futures, reach, gamma)
    n_plans, n_fut = hits.shape
    out = np.zeros(n_plans)
    for p in range(n_plans):
        acc = 0.0
        for m in range(n_fut):
            acc += hits[p, m]
        out[p] = acc / n_fut
    return out


@njit(cache=True)
def futures(
    pos: FloatArray,
    kind: NDArray[np.int8],
    law: FloatArray,
    u: FloatArray,
    jitter: FloatArray,
    slot: NDArray[np.intp],
    reach: float,
) -> FloatArray:
    """:meth:`probavoid.planners.sampled.SampledPlanner.futures` from its draws: ``(M, H +
    1, N, 2)`` positions, the present first, then the running sums of the moves. An
    obstacle's move law is ``kind`` 0 (seen once: uniform over the disc of radius
    ``reach``), 1 (one move seen, ``law[:2]``, plus ``law[2]`` times its Gaussian
    ``jitter[slot]``) or 2 (speed and heading uniform in ``law``'s ranges, from the
    uniforms ``u``)."""
    n, _, m, h = u.shape
    out = np.empty((m, h + 1, n, 2))
    two_pi = 2 * np.pi
    for f in range(m):
        for i in range(n):
            x, y = pos[i, 0], pos[i, 1]
            out[f, 0, i, 0], out[f, 0, i, 1] = x, y
            cx, cy = 0.0, 0.0
            for t in range(h):
                if kind[i] == 1:
                    j = slot[i]
                    dx = law[i, 0] + law[i, 2] * jitter[j, f, t, 0]
                    dy = law[i, 1] + law[i, 2] * jitter[j, f, t, 1]
                else:
                    if kind[i] == 0:
                        r = reach * np.sqrt(u[i, 0, f, t])
                        a = two_pi * u[i, 1, f, t]
                    else:
                        r = law[i, 1] + (law[i, 2] - law[i, 1]) * u[i, 0, f, t]
                        a = law[i, 0] + (law[i, 3] + (law[i, 4] - law[i, 3]) * u[i, 1, f, t])
                    dx, dy = r * np.cos(a), r * np.sin(a)
                cx += dx
                cy += dy
                out[f, t + 1, i, 0] = x + cx
                out[f, t + 1, i, 1] = y + cy
    return out


@njit(cache=True)
def first_step_clearance(
    x: FloatArray,
    first: FloatArray,
    pos: FloatArray,
    disc_c: FloatArray,
    disc_r: FloatArray,
    taus: FloatArray,
) -> FloatArray:
    """:func:`probavoid.planners.sampled.first_step_clearance`, compiled, at the fractions
    ``taus`` of the step. Obstacles are visited nearest first; once an obstacle's lower
    bound (its distance less its disc's reach and the longest step) is no less than the
    least clearance found, neither it nor any farther can lower it."""
    n_plans, n_obs = first.shape[0], pos.shape[0]
    out = np.full(n_plans, np.inf)
    longest = 0.0
    for p in range(n_plans):
        longest = max(longest, np.hypot(first[p, 0] - x[0], first[p, 1] - x[1]))
    bound = np.empty(n_obs)
    for n in range(n_obs):
        reach = np.hypot(disc_c[n, 0], disc_c[n, 1]) + disc_r[n] + longest
        bound[n] = np.hypot(pos[n, 0] - x[0], pos[n, 1] - x[1]) - reach * (1.0 + 1e-9) - 1e-9
    near = np.argsort(bound)
    for p in range(n_plans):
        mx, my = first[p, 0] - x[0], first[p, 1] - x[1]
        best = np.inf
        for n in near:
            if bound[n] >= best:
                break
            rx, ry = pos[n, 0] - x[0], pos[n, 1] - x[1]
            vx, vy = disc_c[n, 0] - mx, disc_c[n, 1] - my
            for tau in taus:
                d = np.hypot(rx + tau * vx, ry + tau * vy) - tau * disc_r[n]
                best = min(best, d)
        out[p] = best
    return out


@njit(cache=True)
def path_disc_clearance(
    path: FloatArray, pos: FloatArray, disc_c: FloatArray, disc_r: FloatArray
) -> FloatArray:
    """:func:`probavoid.planners.sampled.path_disc_clearance`, compiled. Obstacles are
    visited nearest first, as in :func:`first_step_clearance`: an obstacle whose lower bound
    (its distance from the first position less its disc's reach and the farthest any path
    gets from there) is no less than the least clearance found cannot lower it."""
    n_plans, s1, _ = path.shape
    n_obs = pos.shape[0]
    out = np.full(n_plans, np.inf)
    if n_plans == 0:
        return out
    x0, y0 = path[0, 0, 0], path[0, 0, 1]
    longest = 0.0
    for p in range(n_plans):
        for k in range(s1):
            longest = max(longest, np.hypot(path[p, k, 0] - x0, path[p, k, 1] - y0))
    bound = np.empty(n_obs)
    for n in range(n_obs):
        reach = np.hypot(disc_c[n, 0], disc_c[n, 1]) + disc_r[n] + longest
        bound[n] = np.hypot(pos[n, 0] - x0, pos[n, 1] - y0) - reach * (1.0 + 1e-9) - 1e-9
    near = np.argsort(bound)
    for p in range(n_plans):
        best = np.inf
        for n in near:
            if bound[n] >= best:
                break
            for k in range(s1):
                tau = k / (s1 - 1)
                qx = pos[n, 0] + tau * disc_c[n, 0] - path[p, k, 0]
                qy = pos[n, 1] + tau * disc_c[n, 1] - path[p, k, 1]
                best = min(best, np.hypot(qx, qy) - tau * disc_r[n])
        out[p] = best
    return out
