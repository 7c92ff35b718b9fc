"""X_d: the closest point of the k-sigma ellipse, against brute force on random ellipses."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from probavoid.region import PredictionRegion, mahalanobis_sq, nearest_point_on_ellipse

finite = st.floats(-20, 20, allow_nan=False)


def _cov(a: float, b: float, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    r = np.array([[c, -s], [s, c]])
    return r @ np.diag([a * a, b * b]) @ r.T


def _brute_force(x, mu, a, b, angle, k, n=4000):
    """Dense sampling of the boundary, then a bisection on the sign of the derivative of
    the squared distance around the best sample: an implementation independent of the
    Newton solve. (Bisecting on the derivative, not comparing distances, keeps the
    reference accurate where the distance is flat: comparing distances resolves the
    position only to ~sqrt(eps).)"""
    c, s = np.cos(angle), np.sin(angle)

    def point(t):
        px, py = k * a * np.cos(t), k * b * np.sin(t)
        return mu + np.stack([c * px - s * py, s * px + c * py], axis=-1)

    def slope(t):  # d/dt |point(t) - x|^2 / 2
        dx, dy = -k * a * np.sin(t), k * b * np.cos(t)
        tangent = np.array([c * dx - s * dy, s * dx + c * dy])
        return float(np.dot(point(t) - x, tangent))

    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    d = np.linalg.norm(point(t) - x, axis=-1)
    i = int(np.argmin(d))
    lo, hi = t[i] - 2 * np.pi / n, t[i] + 2 * np.pi / n
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if slope(mid) > 0:
            hi = mid
        else:
            lo = mid
    return point(0.5 * (lo + hi))


@settings(max_examples=300, deadline=None)
@given(
    x=st.tuples(finite, finite),
    mu=st.tuples(finite, finite),
    a=st.floats(0.05, 5.0),
    ratio=st.floats(0.05, 1.0),
    angle=st.floats(0, np.pi),
    k=st.floats(0.5, 3.0),
)
def test_nearest_point_matches_brute_force_on_random_ellipses(x, mu, a, ratio, angle, k):
    x, mu = np.array(x), np.array(mu)
    cov = _cov(a, a * ratio, angle)
    got = nearest_point_on_ellipse(x, mu, cov, k)
    if mahalanobis_sq(x, mu, cov) <= k * k:
        np.testing.assert_allclose(got, x)
        return
    ref = _brute_force(x, mu, a, a * ratio, angle, k)
    assert np.linalg.norm(got - x) <= np.linalg.norm(ref - x) + 1e-9
    np.testing.assert_allclose(got, ref, atol=1e-7 * max(1.0, a))
    # On the boundary: Mahalanobis radius k.
    assert abs(np.sqrt(mahalanobis_sq(got, mu, cov)) - k) < 1e-7


@settings(max_examples=200, deadline=None)
@given(
    x=st.tuples(finite, finite),
    a=st.floats(0.1, 5.0),
    ratio=st.floats(1e-5, 1e-2),
    angle=st.floats(0, np.pi),
)
def test_nearest_point_on_thin_ellipses_is_never_worse_than_sampling(x, a, ratio, angle):
    x, mu = np.array(x), np.zeros(2)
    cov = _cov(a, a * ratio, angle)
    got = nearest_point_on_ellipse(x, mu, cov, 2.0)
    assert np.all(np.isfinite(got))
    ref = _brute_force(x, mu, a, a * ratio, angle, 2.0, n=20000)
    if mahalanobis_sq(x, mu, cov) > 4.0:
        assert np.linalg.norm(got - x) <= np.linalg.norm(ref - x) + 1e-9
        assert np.linalg.norm(got - x) >= np.linalg.norm(ref - x) - 1e-6 * a


@settings(max_examples=200, deadline=None)
@given(x=st.tuples(finite, finite), a=st.floats(0.0, 5.0), angle=st.floats(0, np.pi))
def test_nearest_point_on_degenerate_regions_is_the_nearest_point_of_the_segment(x, a, angle):
    x = np.array(x)
    cov = _cov(a, 0.0, angle)  # rank one (|rho| = 1) or zero
    got = nearest_point_on_ellipse(x, np.zeros(2), cov, 2.0)
    u = np.array([np.cos(angle), np.sin(angle)])
    t = np.clip(x @ u, -2 * a, 2 * a)
    np.testing.assert_allclose(got, t * u, atol=1e-9 * (1 + a))


def test_nearest_point_is_vectorised_over_batches():
    rng = np.random.default_rng(3)
    mu = rng.normal(size=(7, 5, 2))
    cov = np.stack([[_cov(*rng.uniform(0.1, 2, 2), rng.uniform(0, 3)) for _ in range(5)]
                    for _ in range(7)])
    x = rng.normal(size=(7, 1, 2)) * 5
    batched = PredictionRegion(mu, cov, 2.0).nearest_point(x)
    assert batched.shape == (7, 5, 2)
    for i in range(7):
        for j in range(5):
            np.testing.assert_allclose(
                batched[i, j], nearest_point_on_ellipse(x[i, 0], mu[i, j], cov[i, j], 2.0),
                rtol=0, atol=1e-12,
            )
