"""The compiled kernel: eq (1)–(21) and the episode bookkeeping fused over (episodes, obstacles).

A line-by-line transcription, in scalar loops for numba, of the numpy path —
:func:`probavoid.prediction.masked_movement_statistics`, :func:`probavoid.region.principal_axes`,
``region._nearest_point``, ``field._repulsions``, ``field._step``,
:func:`probavoid.sim.collision.swept_min_distance` and the metrics of
:class:`probavoid.sim.engine.EpisodeStepper` — with the same operations in the same order,
so the two paths agree to the last bit or so (``tests/test_kernel.py``). It is imported
on first use only (:func:`probavoid._backend.jit`): importing numba costs ~0.2 s,
compiling a few seconds once (``cache=True`` keeps the machine code beside this file, or
in ``$NUMBA_CACHE_DIR``).

What is not in the numpy path: shortcuts that only skip exact zeros. An obstacle whose
prediction region cannot come within ``p0`` of the robot has no repulsion; the kernel
skips it, with margins far above rounding, (1) before its statistics, when it is farther
than ``p0 + k sqrt(h) v_max`` from its predicted position (``v_max`` its longest movement
so far), (2) before the eigen-decomposition, when farther than ``p0 + k sqrt(tr Σ)``,
(3) before the ellipse solve, when outside the region's bounding box grown by ``p0``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numpy as np
from numba import njit, prange
from numba.core.cpu import CPUTargetOptions

from probavoid.region import _NEWTON_MAX_ITER, MINOR_AXIS_RATIO, POINT_AXIS

#: The kernels allocate nothing and keep no array: without numba's reference counting
#: (``_nrt=False``) an episode step of the fused loop costs ~25 ns instead of ~200 ns of
#: atomic increments on the arrays handed to the inlined helpers.
_NO_NRT = {"_nrt": False} if hasattr(CPUTargetOptions, "_nrt") else {}
F = TypeVar("F", bound=Callable[..., Any])


def _kernel(**options: Any) -> Callable[[F], F]:
    """``numba.njit`` with the kernels' options: cached, no reference counting."""
    return cast(Callable[[F], F], njit(cache=True, **_NO_NRT, **options))  # type: ignore[call-overload]

# Planner modes and the layout of the parameter vector (probavoid.kernel.FieldKernel).
STRAIGHT, APF, PAPER = 0, 1, 2
C1, C2, P0, D_MIN, GRADIENT, K, WINDOW, HORIZON = range(8)
#: Relative and absolute (per metre of coordinate) margins of the far-obstacle skip.
_SKIP_REL = 1e-9
_SKIP_ABS = 1e-12

# Status codes of plan_histories (non-finite inputs).
OK, BAD_X, BAD_GOAL, BAD_HISTORY = 0, 1, 2, 3


@_kernel(inline="always")
def _unit(vx: float, vy: float) -> tuple[float, float, float]:
    """field._unit: scaled by the larger component, then hypot."""
    m = max(abs(vx), abs(vy))
    sm = m if m > 0 else 1.0
    sx = vx / sm
    sy = vy / sm
    ns = math.hypot(sx, sy)
    safe = ns if m > 0 else 1.0
    return sx / safe, sy / safe, m * ns


@_kernel(inline="always")
def _sign(v: float) -> float:
    if v > 0:
        return 1.0
    if v < 0:
        return -1.0
    return 0.0


@_kernel()
def principal(a: float, b: float, d: float) -> tuple[float, float, float, float]:
    """region.principal_axes: (lam1, lam2, major_x, major_y)."""
    half_tr = 0.5 * (a + d)
    half_diff = 0.5 * (a - d)
    rad = math.hypot(half_diff, b)
    lam1 = max(half_tr + rad, 0.0)
    det = a * d - b * b
    lam2 = max(det, 0.0) / lam1 if lam1 > 0 else 0.0
    lam2 = 0.0 if lam2 <= MINOR_AXIS_RATIO * lam1 else min(lam2, lam1)
    r = rad if rad > 0 else 1.0
    p = half_diff / r
    q = b / r
    if half_diff >= 0:
        vx, vy = 1.0 + p, q
    else:
        vx, vy = q, 1.0 - p
    sign = -1.0 if vx < 0 else 1.0
    norm = math.sqrt(vx * vx + vy * vy)
    return lam1, lam2, sign * vx / norm, sign * vy / norm


@_kernel()
def nearest(
    xx: float, xy: float, mux: float, muy: float, a: float, b: float, d: float, k: float
) -> tuple[float, float]:
    """region._nearest_point for one robot and one region (cov [[a, b], [b, d]])."""
    lam1, lam2, mx, my = principal(a, b, d)
    return nearest_on_axes(xx, xy, mux, muy, k * math.sqrt(lam1), k * math.sqrt(lam2), mx, my)


@_kernel(inline="always")
def _frame(
    xx: float, xy: float, mux: float, muy: float, mx: float, my: float
) -> tuple[float, float]:
    """The robot in the region's principal frame (region._local_frame)."""
    relx = xx - mux
    rely = xy - muy
    return relx * mx + rely * my, -relx * my + rely * mx


@_kernel()
def nearest_on_axes(
    xx: float, xy: float, mux: float, muy: float, e0: float, e1: float, mx: float, my: float
) -> tuple[float, float]:
    """:func:`nearest` given the semi-axes ``e0 >= e1`` and the major axis ``(mx, my)``."""
    if e0 <= POINT_AXIS:
        return mux, muy
    u, w = _frame(xx, xy, mux, muy, mx, my)
    y0 = abs(u)
    y1 = abs(w)
    if e1 <= 0:  # a segment along the major axis
        x0 = min(y0, e0)
        x1 = 0.0
    else:
        z0 = y0 / e0
        z1 = y1 / e1
        if not z0 * z0 + z1 * z1 > 1.0:
            return xx, xy  # inside: its own nearest point
        g = e0 / e1
        r0 = g * g
        aa = r0 * z0
        s = max(max(r0 * (z0 - 1.0), z1 - 1.0), 0.0)
        for _ in range(_NEWTON_MAX_ITER):
            inv0 = 1.0 / (s + r0)
            inv1 = 1.0 / (s + 1.0)
            q0 = aa * inv0
            q1 = z1 * inv1
            G = q0 * q0 + q1 * q1 - 1.0
            dG = -2.0 * (q0 * q0 * inv0 + q1 * q1 * inv1)
            step = -G / (dG if dG < 0 else -1.0)
            s_new = max(s + step, 0.0)
            converged = not abs(s_new - s) > 1e-15 * max(s_new, 1.0)
            s = s_new
            if converged:
                break
        x0 = r0 * y0 / (s + r0)
        x1 = y1 / (s + 1.0)
    pu = _sign(u) * x0
    pw = _sign(w) * x1
    return mux + (pu * mx - pw * my), muy + (pu * my + pw * mx)


@_kernel(inline="always")
def far(
    xx: float, xy: float, mux: float, muy: float, a: float, d: float, k: float, p0: float
) -> bool:
    """No point of the region (within ``k sqrt(tr Σ)`` of ``mu``) can be within ``p0`` of
    the robot, by a margin far above rounding: its repulsion is exactly zero."""
    cx = xx - mux
    cy = xy - muy
    reach = (p0 + k * math.sqrt(max(a + d, 0.0))) * (1.0 + _SKIP_REL) + _SKIP_ABS * (
        abs(xx) + abs(xy) + abs(mux) + abs(muy)
    )
    return cx * cx + cy * cy > reach * reach


@_kernel()
def repel(
    xx: float, xy: float, gx: float, gy: float,
    mux: float, muy: float, a: float, b: float, d: float, vx: float, vy: float,
    k: float, c2: float, p0: float, d_min: float, gradient: bool,
) -> tuple[float, float]:
    """field._repulsions for one robot and one region: eq (18) with SPEC's degenerate cases.

    The directions the numpy path computes for every obstacle (from the centre, the
    fallback normal) are computed here only where they are used: the same results.
    """
    lam1, lam2, mx, my = principal(a, b, d)
    e0 = k * math.sqrt(lam1)
    e1 = k * math.sqrt(lam2)
    # Outside the region's bounding box grown by p0: no point of it within p0 (exact zero).
    u, w = _frame(xx, xy, mux, muy, mx, my)
    margin = _SKIP_ABS * (abs(xx) + abs(xy) + abs(mux) + abs(muy))
    if (abs(u) > (e0 + p0) * (1.0 + _SKIP_REL) + margin
            or abs(w) > (e1 + p0) * (1.0 + _SKIP_REL) + margin):
        return 0.0, 0.0
    xdx, xdy = nearest_on_axes(xx, xy, mux, muy, e0, e1, mx, my)
    dirx, diry, dist = _unit(xx - xdx, xy - xdy)
    if not dist <= p0:
        return 0.0, 0.0
    if not dist > 0:  # inside the region: push from its centre
        dirx, diry, dc = _unit(xx - mux, xy - muy)
        if not dc > 0:  # on the centre: the normal of the velocity, of the goal, or +x
            fbx, fby = -vy, vx
            if not math.sqrt(fbx * fbx + fby * fby) > 0:
                fbx, fby = -(gy - xy), gx - xx
            dirx, diry, _ = _unit(fbx, fby)
            if not math.sqrt(dirx * dirx + diry * diry) > 0:
                dirx, diry = 1.0, 0.0
    de = max(dist, d_min)
    dep = de * de if gradient else de
    mag = c2 * (1.0 / de - 1.0 / p0) / dep
    return mag * dirx, mag * diry


@_kernel(inline="always")
def region_of(
    pos: np.ndarray, e: int, t: int, j: int, n: int, mode: int, window: int, h: float
) -> tuple[float, float, float, float, float, float, float]:
    """The region of obstacle ``j`` of episode ``e`` from its last ``n >= 1`` positions
    ``pos[e, t - n + 1 : t + 1, j]``: (mu_x, mu_y, sigma_x^2, sigma_xy, sigma_y^2, v_x, v_y).

    ``apf``: the current position, no spread. ``paper``: eq (1) and eq (7)–(14) over the
    last ``window`` movements, covariance scaled by the horizon (``predict_region``).
    """
    lx = pos[e, t, j, 0]
    ly = pos[e, t, j, 1]
    if n < 2:
        return lx, ly, 0.0, 0.0, 0.0, 0.0, 0.0
    vx = lx - pos[e, t - 1, j, 0]
    vy = ly - pos[e, t - 1, j, 1]
    if mode == APF:
        return lx, ly, 0.0, 0.0, 0.0, vx, vy
    nm = min(n, window + 1) - 1
    first = t - nm
    sx = 0.0
    sy = 0.0
    for i in range(first + 1, t + 1):  # eq (9)-(12)
        sx += pos[e, i, j, 0] - pos[e, i - 1, j, 0]
        sy += pos[e, i, j, 1] - pos[e, i - 1, j, 1]
    mx = sx / nm
    my = sy / nm
    cxx = 0.0
    cxy = 0.0
    cyy = 0.0
    for i in range(first + 1, t + 1):  # eq (7), (8), (14)
        dx = (pos[e, i, j, 0] - pos[e, i - 1, j, 0]) - mx
        dy = (pos[e, i, j, 1] - pos[e, i - 1, j, 1]) - my
        cxx += dx * dx
        cxy += dx * dy
        cyy += dy * dy
    return (
        lx + h * vx, ly + h * vy, h * (cxx / nm), h * (cxy / nm), h * (cyy / nm), vx, vy,
    )


@_kernel(inline="always")
def _step(
    xx: float, xy: float, gx: float, gy: float, fx: float, fy: float, reach: float
) -> tuple[float, float]:
    """field._step: eq (20)-(21)."""
    ux, uy, norm = _unit(fx, fy)
    nx, ny = (xx + reach * ux, xy + reach * uy) if norm > 0 else (xx, xy)
    dx = gx - xx
    dy = gy - xy
    if math.sqrt(dx * dx + dy * dy) <= reach:
        return gx, gy
    return nx, ny


@_kernel(inline="always")
def _towards(
    xx: float, xy: float, gx: float, gy: float, reach: float
) -> tuple[float, float]:
    """planners.potential._step_towards: the straight planner."""
    dx = gx - xx
    dy = gy - xy
    dist = math.hypot(dx, dy)
    if dist <= reach:
        return gx, gy
    return xx + reach * dx / dist, xy + reach * dy / dist


@_kernel(inline="always")
def _plan_one(
    mode: int, P: np.ndarray, pos: np.ndarray, runs: np.ndarray, e: int, t: int, tr: int,
    H: int, xx: float, xy: float, gx: float, gy: float, reach: float,
    vmax: np.ndarray, track: bool,
) -> tuple[float, float]:
    """The next position of robot ``e`` at ``(xx, xy)``: obstacles ``pos[e, :t+1, j]`` of
    which the last ``min(runs[e, tr, j], H)`` are the obstacle's observed history.

    With ``track`` (an episode stepped from its start), ``vmax[e, j]`` keeps the longest
    movement of obstacle ``j`` so far: its region lies within ``k sqrt(h) vmax`` of its
    predicted position ``mu`` (``λ_max <= tr Σ <= h max |Δr|²``), so an obstacle farther
    than ``p0`` beyond that is skipped before its statistics.
    """
    if mode == STRAIGHT:
        return _towards(xx, xy, gx, gy, reach)
    c2, p0, d_min = P[C2], P[P0], P[D_MIN]
    gradient = P[GRADIENT] > 0
    window, h = int(P[WINDOW]), P[HORIZON]
    k = P[K] if mode == PAPER else 0.0
    spread = k * math.sqrt(h)
    sx = 0.0
    sy = 0.0
    for j in range(pos.shape[2]):
        n = min(int(runs[e, tr, j]), H)
        if n <= 0:
            continue
        if track and mode == PAPER:
            lx = pos[e, t, j, 0]
            ly = pos[e, t, j, 1]
            vx = vy = 0.0
            if n >= 2:
                vx = lx - pos[e, t - 1, j, 0]
                vy = ly - pos[e, t - 1, j, 1]
                vmax[e, j] = max(vmax[e, j], math.sqrt(vx * vx + vy * vy))
            # mu = r_i + h (r_i - r_(i-1)) exactly as region_of; its ellipse within
            # k sqrt(h) vmax of it.
            if far(xx, xy, lx + h * vx, ly + h * vy, 0.0, 0.0, 0.0, p0 + spread * vmax[e, j]):
                continue
        mux, muy, a, b, d, vx, vy = region_of(pos, e, t, j, n, mode, window, h)
        if far(xx, xy, mux, muy, a, d, k, p0):
            continue
        fx, fy = repel(xx, xy, gx, gy, mux, muy, a, b, d, vx, vy, k, c2, p0, d_min, gradient)
        sx += fx
        sy += fy
    fx = -P[C1] * (xx - gx) + sx  # eq (17), (19)
    fy = -P[C1] * (xy - gy) + sy
    return _step(xx, xy, gx, gy, fx, fy, reach)


@_kernel()
def plan_tracks(
    mode: int, P: np.ndarray, x: np.ndarray, goal: np.ndarray, pos: np.ndarray,
    runs: np.ndarray, t: int, tr: int, H: int, reach: np.ndarray, idx: np.ndarray,
    out: np.ndarray,
) -> None:
    """Plan episodes ``idx`` at sample ``t`` (:func:`_plan_one`); ``pos (E, T, N, 2)``,
    ``runs (E, T', N)`` read at ``tr``; writes ``out (len(idx), 2)``."""
    for i in range(idx.shape[0]):
        e = idx[i]
        out[i, 0], out[i, 1] = _plan_one(
            mode, P, pos, runs, e, t, tr, H, x[e, 0], x[e, 1], goal[e, 0], goal[e, 1],
            reach[e], reach[:1].reshape(1, 1), False,
        )


@_kernel()
def plan_histories(
    mode: int, P: np.ndarray, x: np.ndarray, goal: np.ndarray, hist: np.ndarray,
    lengths: np.ndarray, H: int, reach: float, out: np.ndarray,
) -> int:
    """One robot: ``hist (1, T, N, 2)`` (time before obstacle, the layout of
    :func:`plan_tracks`) whose obstacle ``j`` is observed in its last ``lengths[j]``
    samples. Checks every observed position, ``x`` and ``goal`` for finiteness first
    (returns BAD_X, BAD_GOAL or BAD_HISTORY, nothing planned); writes ``out (2,)``."""
    xx = x[0]
    xy = x[1]
    gx = goal[0]
    gy = goal[1]
    if not (math.isfinite(xx) and math.isfinite(xy)):
        return BAD_X
    if not (math.isfinite(gx) and math.isfinite(gy)):
        return BAD_GOAL
    T, n_obs = hist.shape[1], hist.shape[2]
    for j in range(n_obs):
        for h in range(T - lengths[j], T):
            if not (math.isfinite(hist[0, h, j, 0]) and math.isfinite(hist[0, h, j, 1])):
                return BAD_HISTORY
    if mode == STRAIGHT:
        out[0], out[1] = _towards(xx, xy, gx, gy, reach)
        return OK
    c2, p0, d_min = P[C2], P[P0], P[D_MIN]
    gradient = P[GRADIENT] > 0
    window, h = int(P[WINDOW]), P[HORIZON]
    k = P[K] if mode == PAPER else 0.0
    sx = 0.0
    sy = 0.0
    for j in range(n_obs):
        n = min(int(lengths[j]), H)
        if n <= 0:
            continue
        mux, muy, a, b, d, vx, vy = region_of(hist, 0, T - 1, j, n, mode, window, h)
        if far(xx, xy, mux, muy, a, d, k, p0):
            continue
        fx, fy = repel(xx, xy, gx, gy, mux, muy, a, b, d, vx, vy, k, c2, p0, d_min, gradient)
        sx += fx
        sy += fy
    fx = -P[C1] * (xx - gx) + sx
    fy = -P[C1] * (xy - gy) + sy
    out[0], out[1] = _step(xx, xy, gx, gy, fx, fy, reach)
    return OK


@_kernel(inline="always")
def _swept(
    ax0: float, ay0: float, ax1: float, ay1: float,
    bx0: float, by0: float, bx1: float, by1: float,
) -> float:
    """sim.collision.swept_min_distance for one pair."""
    p0x = ax0 - bx0
    p0y = ay0 - by0
    dpx = (ax1 - bx1) - p0x
    dpy = (ay1 - by1) - p0y
    den = dpx * dpx + dpy * dpy
    num = -(p0x * dpx + p0y * dpy)
    s = num / den if den > 0 else 0.0
    s = min(max(s, 0.0), 1.0)
    cx = p0x + s * dpx
    cy = p0y + s * dpy
    return math.sqrt(cx * cx + cy * cy)


@_kernel(inline="always")
def _advance_one(
    e: int, t: int, ax1: float, ay1: float, pos: np.ndarray, present: np.ndarray,
    radii: np.ndarray, x: np.ndarray, goal: np.ndarray, tol: np.ndarray,
    progress: np.ndarray, stuck_steps: np.ndarray, robot: np.ndarray, clear: np.ndarray,
    min_dist: np.ndarray, min_clear: np.ndarray, first_coll: np.ndarray,
    best_d: np.ndarray, best_at: np.ndarray, reached: np.ndarray, stuck: np.ndarray,
) -> None:
    """EpisodeStepper.advance of episode ``e`` from step ``t`` to ``(ax1, ay1)``: the swept
    clearance to every obstacle present at ``t + 1``, the metrics, the goal and stuck
    rules."""
    steps = t + 1
    ax0 = x[e, 0]
    ay0 = x[e, 1]
    sc = np.inf
    md = np.inf
    seen = False
    for j in range(pos.shape[2]):
        if not present[e, steps, j]:
            continue
        bx1 = pos[e, steps, j, 0]
        by1 = pos[e, steps, j, 1]
        if present[e, t, j]:
            dist = _swept(ax0, ay0, ax1, ay1, pos[e, t, j, 0], pos[e, t, j, 1], bx1, by1)
        else:  # appears at the end of the step
            dx = bx1 - ax1
            dy = by1 - ay1
            dist = math.sqrt(dx * dx + dy * dy)
        sc = min(sc, dist - radii[e, j])
        md = min(md, dist)
        seen = True
    if seen:
        min_dist[e] = min(min_dist[e], md)
        min_clear[e] = min(min_clear[e], sc)
        if sc < 0 and first_coll[e] < 0:
            first_coll[e] = steps
    clear[e, t] = sc
    x[e, 0] = ax1
    x[e, 1] = ay1
    robot[e, steps, 0] = ax1
    robot[e, steps, 1] = ay1
    gx = goal[e, 0] - ax1
    gy = goal[e, 1] - ay1
    gd = math.sqrt(gx * gx + gy * gy)
    if gd <= tol[e]:
        reached[e] = True
    if gd < best_d[e] - progress[e]:
        best_d[e] = gd
        best_at[e] = steps
    elif steps - best_at[e] >= stuck_steps[e] and not reached[e]:
        stuck[e] = True


@_kernel()
def advance(
    t: int, pos: np.ndarray, present: np.ndarray, radii: np.ndarray, idx: np.ndarray,
    x: np.ndarray, x_next: np.ndarray, goal: np.ndarray, tol: np.ndarray,
    progress: np.ndarray, stuck_steps: np.ndarray, robot: np.ndarray, clear: np.ndarray,
    min_dist: np.ndarray, min_clear: np.ndarray, first_coll: np.ndarray,
    best_d: np.ndarray, best_at: np.ndarray, reached: np.ndarray, stuck: np.ndarray,
) -> None:
    """One step of episodes ``idx`` (all at step ``t``) to ``x_next (len(idx), 2)``."""
    for i in range(idx.shape[0]):
        _advance_one(
            idx[i], t, x_next[i, 0], x_next[i, 1], pos, present, radii, x, goal, tol,
            progress, stuck_steps, robot, clear, min_dist, min_clear, first_coll, best_d,
            best_at, reached, stuck,
        )


@_kernel(inline="always")
def _episode(
    e: int, mode: int, P: np.ndarray, H: int, pos: np.ndarray, runs: np.ndarray,
    present: np.ndarray, radii: np.ndarray, reach: np.ndarray, max_steps: np.ndarray,
    stop: np.ndarray, steps: np.ndarray, x: np.ndarray, goal: np.ndarray, tol: np.ndarray,
    progress: np.ndarray, stuck_steps: np.ndarray, robot: np.ndarray, clear: np.ndarray,
    min_dist: np.ndarray, min_clear: np.ndarray, first_coll: np.ndarray,
    best_d: np.ndarray, best_at: np.ndarray, reached: np.ndarray, stuck: np.ndarray,
    vmax: np.ndarray,
) -> None:
    """Episode ``e`` from its start to its end (the lockstep loop's rules).

    ``runs (E, 1, N)`` and ``vmax (E, N)`` are scratch, zero at the start: the obstacles'
    run lengths (capped at ``H``, all the planner reads) and longest movements so far,
    kept up to date step by step instead of precomputed for every sample.
    """
    while not (
        reached[e] or (first_coll[e] >= 0 and stop[e]) or stuck[e] or steps[e] >= max_steps[e]
    ):
        t = steps[e]
        for j in range(pos.shape[2]):
            runs[e, 0, j] = min(runs[e, 0, j] + 1, H) if present[e, t, j] else 0
        nx, ny = _plan_one(
            mode, P, pos, runs, e, t, 0, H, x[e, 0], x[e, 1], goal[e, 0], goal[e, 1], reach[e],
            vmax, True,
        )
        _advance_one(
            e, t, nx, ny, pos, present, radii, x, goal, tol, progress, stuck_steps, robot,
            clear, min_dist, min_clear, first_coll, best_d, best_at, reached, stuck,
        )
        steps[e] = t + 1


@_kernel()
def run_episodes(
    idx: np.ndarray, mode: int, P: np.ndarray, H: int, pos: np.ndarray, runs: np.ndarray,
    present: np.ndarray, radii: np.ndarray, reach: np.ndarray, max_steps: np.ndarray,
    stop: np.ndarray, steps: np.ndarray, x: np.ndarray, goal: np.ndarray, tol: np.ndarray,
    progress: np.ndarray, stuck_steps: np.ndarray, robot: np.ndarray, clear: np.ndarray,
    min_dist: np.ndarray, min_clear: np.ndarray, first_coll: np.ndarray,
    best_d: np.ndarray, best_at: np.ndarray, reached: np.ndarray, stuck: np.ndarray,
    vmax: np.ndarray,
) -> None:
    """Episodes ``idx`` run to the end, one after the other (episode-major: an episode's
    tracks stay in cache for its whole life; the same arithmetic as the lockstep loop)."""
    for i in range(idx.shape[0]):
        _episode(
            idx[i], mode, P, H, pos, runs, present, radii, reach, max_steps, stop, steps, x,
            goal, tol, progress, stuck_steps, robot, clear, min_dist, min_clear, first_coll,
            best_d, best_at, reached, stuck, vmax,
        )


@_kernel(parallel=True)
def run_episodes_parallel(
    idx: np.ndarray, mode: int, P: np.ndarray, H: int, pos: np.ndarray, runs: np.ndarray,
    present: np.ndarray, radii: np.ndarray, reach: np.ndarray, max_steps: np.ndarray,
    stop: np.ndarray, steps: np.ndarray, x: np.ndarray, goal: np.ndarray, tol: np.ndarray,
    progress: np.ndarray, stuck_steps: np.ndarray, robot: np.ndarray, clear: np.ndarray,
    min_dist: np.ndarray, min_clear: np.ndarray, first_coll: np.ndarray,
    best_d: np.ndarray, best_at: np.ndarray, reached: np.ndarray, stuck: np.ndarray,
    vmax: np.ndarray,
) -> None:
    """:func:`run_episodes` with the episodes spread over threads (each episode is written
    by one thread only: the same results)."""
    for i in prange(idx.shape[0]):
        _episode(
            idx[i], mode, P, H, pos, runs, present, radii, reach, max_steps, stop, steps, x,
            goal, tol, progress, stuck_steps, robot, clear, min_dist, min_clear, first_coll,
            best_d, best_at, reached, stuck, vmax,
        )


@_kernel()
def field_force(
    x: np.ndarray, goal: np.ndarray, mean: np.ndarray, cov: np.ndarray, vel: np.ndarray,
    mask: np.ndarray, k: float, P: np.ndarray, out: np.ndarray,
) -> None:
    """PotentialField.force, eq (17)–(19), for robots ``x, goal (B, 2)`` and given regions
    ``mean (B, N, 2)``, ``cov (B, N, 2, 2)``, ``vel (B, N, 2)``, ``mask (B, N)``; writes
    ``out (B, 2)``."""
    c1, c2, p0, d_min = P[C1], P[C2], P[P0], P[D_MIN]
    gradient = P[GRADIENT] > 0
    for i in range(x.shape[0]):
        xx = x[i, 0]
        xy = x[i, 1]
        gx = goal[i, 0]
        gy = goal[i, 1]
        sx = 0.0
        sy = 0.0
        for j in range(mean.shape[1]):
            if not mask[i, j]:
                continue
            mux = mean[i, j, 0]
            muy = mean[i, j, 1]
            a = cov[i, j, 0, 0]
            b = cov[i, j, 0, 1]
            d = cov[i, j, 1, 1]
            if far(xx, xy, mux, muy, a, d, k, p0):
                continue
            fx, fy = repel(xx, xy, gx, gy, mux, muy, a, b, d, vel[i, j, 0], vel[i, j, 1], k,
                           c2, p0, d_min, gradient)
            sx += fx
            sy += fy
        out[i, 0] = -c1 * (xx - gx) + sx
        out[i, 1] = -c1 * (xy - gy) + sy


@_kernel()
def step_rows(
    x: np.ndarray, goal: np.ndarray, force: np.ndarray, reach: np.ndarray, out: np.ndarray
) -> None:
    """field._step, eq (20)–(21), row by row: ``(B, 2)`` arrays, ``reach (B,)``."""
    for i in range(x.shape[0]):
        out[i, 0], out[i, 1] = _step(
            x[i, 0], x[i, 1], goal[i, 0], goal[i, 1], force[i, 0], force[i, 1], reach[i]
        )
