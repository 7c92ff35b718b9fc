"""A pure-Python (``math`` only) planning-and-checking step: the speed reference.

One robot step of the paper's planner, written the way one would without numpy: per
obstacle the prediction region (eq 1, 7–14), its nearest point ``X_d`` (closest point on
the k-sigma ellipse, Newton as in :mod:`probavoid.region`), the repulsion (eq 18), then the
field's step (eq 19–21), and the swept collision check of the step against each obstacle.
``benchmarks/run.py`` checks it against the library before timing it.
"""

from __future__ import annotations

import math

C1, C2, P0, V, D_MIN, WINDOW, K = 0.010, 3.5e-3, 1.0, 0.5, 1e-3, 5, 2.0

Point = tuple[float, float]


def _region(hist: list[Point]) -> tuple[float, float, float, float, float, float, float]:
    lx, ly = hist[-1]
    if len(hist) < 2:
        return lx, ly, 0.0, 0.0, 0.0, 0.0, 0.0
    vx, vy = lx - hist[-2][0], ly - hist[-2][1]
    recent = hist[-(WINDOW + 1):]
    moves = [(recent[i][0] - recent[i - 1][0], recent[i][1] - recent[i - 1][1])
             for i in range(1, len(recent))]
    n = len(moves)
    mx = sum(m[0] for m in moves) / n
    my = sum(m[1] for m in moves) / n
    a = sum((m[0] - mx) ** 2 for m in moves) / n
    b = sum((m[0] - mx) * (m[1] - my) for m in moves) / n
    d = sum((m[1] - my) ** 2 for m in moves) / n
    return lx + vx, ly + vy, a, b, d, vx, vy


def _nearest(x: Point, mu: Point, a: float, b: float, d: float) -> Point:
    half_diff, rad = 0.5 * (a - d), math.hypot(0.5 * (a - d), b)
    lam1 = max(0.5 * (a + d) + rad, 0.0)
    lam2 = max(a * d - b * b, 0.0) / lam1 if lam1 > 0 else 0.0
    if lam2 <= 1e-12 * lam1:
        lam2 = 0.0
    r = rad if rad > 0 else 1.0
    vx, vy = (1 + half_diff / r, b / r) if half_diff >= 0 else (b / r, 1 - half_diff / r)
    norm = math.hypot(vx, vy)
    ux, uy = vx / norm, vy / norm
    e0, e1 = K * math.sqrt(lam1), K * math.sqrt(lam2)
    if e0 <= 1e-12:
        return mu
    rx, ry = x[0] - mu[0], x[1] - mu[1]
    u, w = rx * ux + ry * uy, -rx * uy + ry * ux
    y0, y1 = abs(u), abs(w)
    if e1 <= 0:
        p, q = min(y0, e0), 0.0
    else:
        z0, z1 = y0 / e0, y1 / e1
        if z0 * z0 + z1 * z1 <= 1:
            return x
        r0 = (e0 / e1) ** 2
        s = max(r0 * (z0 - 1), z1 - 1, 0.0)
        for _ in range(200):
            q0, q1 = r0 * z0 / (s + r0), z1 / (s + 1)
            g = q0 * q0 + q1 * q1 - 1
            dg = -2 * (q0 * q0 / (s + r0) + q1 * q1 / (s + 1))
            s_new = max(s - g / dg, 0.0)
            done = abs(s_new - s) <= 1e-15 * max(s_new, 1.0)
            s = s_new
            if done:
                break
        p, q = r0 * y0 / (s + r0), y1 / (s + 1)
    p, q = math.copysign(p, u), math.copysign(q, w)
    return mu[0] + p * ux - q * uy, mu[1] + p * uy + q * ux


def _swept(a0: Point, a1: Point, b0: Point, b1: Point) -> float:
    p0x, p0y = a0[0] - b0[0], a0[1] - b0[1]
    dx, dy = (a1[0] - b1[0]) - p0x, (a1[1] - b1[1]) - p0y
    den = dx * dx + dy * dy
    t = min(max(-(p0x * dx + p0y * dy) / den, 0.0), 1.0) if den > 0 else 0.0
    return math.hypot(p0x + t * dx, p0y + t * dy)


def step(
    x: Point, goal: Point, histories: list[list[Point]], nxt: list[Point], dt: float = 1.0
) -> tuple[Point, float]:
    """The robot's next position and the step's clearance (centre distance, swept) to
    obstacles that move from their last position to ``nxt``."""
    fx, fy = -C1 * (x[0] - goal[0]), -C1 * (x[1] - goal[1])
    for hist in histories:
        mux, muy, a, b, d, vx, vy = _region(hist)
        xd = _nearest(x, (mux, muy), a, b, d)
        ddx, ddy = x[0] - xd[0], x[1] - xd[1]
        dist = math.hypot(ddx, ddy)
        if dist > P0:
            continue
        if dist > 0:
            ux, uy = ddx / dist, ddy / dist
        else:
            cx, cy = x[0] - mux, x[1] - muy
            dc = math.hypot(cx, cy)
            if dc > 0:
                ux, uy = cx / dc, cy / dc
            else:
                nx, ny = -vy, vx
                if nx == 0 and ny == 0:
                    nx, ny = -(goal[1] - x[1]), goal[0] - x[0]
                n = math.hypot(nx, ny)
                ux, uy = (nx / n, ny / n) if n > 0 else (1.0, 0.0)
        de = max(dist, D_MIN)
        mag = C2 * (1 / de - 1 / P0) / de
        fx, fy = fx + mag * ux, fy + mag * uy
    reach = V * dt
    if math.hypot(goal[0] - x[0], goal[1] - x[1]) <= reach:
        x_next = goal
    else:
        norm = math.hypot(fx, fy)
        x_next = (x[0] + reach * fx / norm, x[1] + reach * fy / norm) if norm > 0 else x
    clear = min((_swept(x, x_next, h[-1], b) for h, b in zip(histories, nxt, strict=True)),
                default=math.inf)
    return x_next, clear
