"""The library against a scalar, loop-by-loop transcription of the paper's equations.

Written with the ``math`` module only, one equation per line, so that a vectorisation
slip in the library (an axis, a normalisation, a sign) shows up as a mismatch.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import probavoid as pa


def ref_region(hist: list[tuple[float, float]], n: int) -> tuple[tuple[float, float], list]:
    xs = [p[0] for p in hist][-(n + 1):]
    ys = [p[1] for p in hist][-(n + 1):]
    mu = (2 * xs[-1] - xs[-2], 2 * ys[-1] - ys[-2])  # eq (1)
    drx = [xs[i] - xs[i - 1] for i in range(1, len(xs))]  # eq (9)
    dry = [ys[i] - ys[i - 1] for i in range(1, len(ys))]  # eq (10)
    m = len(drx)
    mx, my = sum(drx) / m, sum(dry) / m  # eq (11), (12)
    sx2 = sum((d - mx) ** 2 for d in drx) / m  # eq (7)
    sy2 = sum((d - my) ** 2 for d in dry) / m  # eq (8)
    sxy = sum((a - mx) * (b - my) for a, b in zip(drx, dry, strict=True)) / m  # eq (14)
    return mu, [[sx2, sxy], [sxy, sy2]]


def ref_pdf(x: float, y: float, mu, cov) -> float:
    sx, sy = math.sqrt(cov[0][0]), math.sqrt(cov[1][1])
    rho = cov[0][1] / (sx * sy)  # eq (13)
    P = 1 - rho**2  # eq (3)
    X, Y = x - mu[0], y - mu[1]  # eq (5), (6)
    D = (X**2 / sx**2 + Y**2 / sy**2 - 2 * rho * X * Y / (sx * sy)) / (2 * P)  # eq (4)
    return math.exp(-D) / (2 * math.pi * sx * sy * math.sqrt(P))  # eq (2)


coord = st.floats(-10, 10, allow_nan=False)
history = st.lists(st.tuples(coord, coord), min_size=3, max_size=12)


@settings(max_examples=300, deadline=None)
@given(hist=history, n=st.integers(2, 8), px=coord, py=coord)
def test_region_and_pdf_match_the_scalar_transcription(hist, n, px, py):
    mu, cov = ref_region(hist, n)
    region = pa.predict_region(np.array(hist), window=n, k=2.0)
    np.testing.assert_allclose(region.mean, mu, rtol=0, atol=1e-9)
    np.testing.assert_allclose(region.cov, cov, rtol=1e-9, atol=1e-9)
    sx2, sy2, sxy = cov[0][0], cov[1][1], cov[0][1]
    if sx2 > 1e-6 and sy2 > 1e-6 and 1 - sxy**2 / (sx2 * sy2) > 1e-6:
        got = float(region.pdf([px, py]))
        want = ref_pdf(px, py, mu, cov)
        assert abs(got - want) <= 1e-9 * max(1.0, want)


@settings(max_examples=200, deadline=None)
@given(
    x=st.tuples(coord, coord),
    goal=st.tuples(coord, coord),
    obs=st.lists(st.tuples(coord, coord), min_size=1, max_size=4),
    repulsion=st.sampled_from(["paper", "gradient"]),
)
def test_step_matches_the_scalar_transcription_for_point_obstacles(x, goal, obs, repulsion):
    # Point regions (zero variance) make X_d the obstacle itself: eq (15)-(21) by hand.
    c1, c2, p0, v = 0.010, 3.5e-3, 1.0, 0.5
    fx, fy = -c1 * (x[0] - goal[0]), -c1 * (x[1] - goal[1])  # eq (17)
    for ox, oy in obs:
        d = math.hypot(x[0] - ox, x[1] - oy)
        if 1e-3 < d <= p0:
            power = 2 if repulsion == "paper" else 3
            fx += c2 * (1 / d - 1 / p0) * (x[0] - ox) / d**power  # eq (18)
            fy += c2 * (1 / d - 1 / p0) * (x[1] - oy) / d**power
    hist = np.array([[o, o] for o in obs])  # static: two equal observations
    if any(math.hypot(x[0] - ox, x[1] - oy) <= 1e-3 for ox, oy in obs):
        return  # inside d_min: SPEC's clamp, tested separately
    field = pa.PotentialField(c1, c2, p0, v, repulsion)
    got = field.step(np.array(x), np.array(goal), pa.predict_region(hist))
    if math.hypot(goal[0] - x[0], goal[1] - x[1]) <= v:
        want = goal
    else:
        norm = math.hypot(fx, fy)  # eq (20)
        want = (x[0] + v * fx / norm, x[1] + v * fy / norm) if norm > 0 else x  # eq (21)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
