"""Each equation of the paper against a worked example computed by hand in the test."""

from __future__ import annotations

import math

import numpy as np
import pytest

import probavoid as pa
from probavoid.field import attraction, repulsion
from probavoid.region import DegenerateRegionError, mahalanobis_sq, pdf


def test_eq1_tangential_prediction_continues_the_last_movement():
    # r_{i-1} = (0, 0), r_i = (1, 2): r_{i+1} = r_i + (r_i - r_{i-1}) = (2, 4).
    hist = np.array([[5.0, 5.0], [0.0, 0.0], [1.0, 2.0]])
    np.testing.assert_allclose(pa.predict_mean(hist), [2.0, 4.0])
    # h = 3 steps ahead: (1, 2) + 3 (1, 2) = (4, 8).
    np.testing.assert_allclose(pa.predict_mean(hist, horizon=3), [4.0, 8.0])


def test_eq1_single_observation_is_a_static_obstacle():
    np.testing.assert_allclose(pa.predict_mean([[3.0, -1.0]]), [3.0, -1.0])


def test_eq1_broadcasts_over_batch_dimensions():
    hist = np.zeros((4, 3, 6, 2))
    hist[..., -1, :] = 1.0
    assert pa.predict_mean(hist).shape == (4, 3, 2)
    np.testing.assert_allclose(pa.predict_mean(hist), 2.0)


def test_eq7_to_14_population_statistics_of_the_movements():
    # Positions (0,0), (1,0), (3,1), (6,4): movements (eq 9-10) (1,0), (2,1), (3,3).
    # Means (eq 11-12): (2, 4/3). Deviations x: -1, 0, 1; y: -4/3, -1/3, 5/3.
    # sigma_x^2 = (1 + 0 + 1)/3 = 2/3                       (eq 7)
    # sigma_y^2 = (16/9 + 1/9 + 25/9)/3 = 14/9               (eq 8)
    # sigma_xy  = ((-1)(-4/3) + 0 + (1)(5/3))/3 = 1          (eq 14)
    hist = np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 1.0], [6.0, 4.0]])
    mean, cov = pa.movement_statistics(hist, window=5)
    np.testing.assert_allclose(mean, [2.0, 4.0 / 3.0])
    np.testing.assert_allclose(cov, [[2.0 / 3.0, 1.0], [1.0, 14.0 / 9.0]])
    # eq (13): rho = sigma_xy / (sigma_x sigma_y) = 1 / sqrt(28/27)
    rho = cov[0, 1] / math.sqrt(cov[0, 0] * cov[1, 1])
    assert rho == pytest.approx(math.sqrt(27.0 / 28.0))


def test_eq7_window_uses_only_the_last_n_movements():
    # With window = 2 only the movements (2,1), (3,3) count: mean (2.5, 2),
    # sigma_x^2 = 0.25, sigma_y^2 = 1, sigma_xy = ((-0.5)(-1) + (0.5)(1))/2 = 0.5.
    hist = np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 1.0], [6.0, 4.0]])
    mean, cov = pa.movement_statistics(hist, window=2)
    np.testing.assert_allclose(mean, [2.5, 2.0])
    np.testing.assert_allclose(cov, [[0.25, 0.5], [0.5, 1.0]])


def test_eq7_one_movement_has_zero_variance():
    _, cov = pa.movement_statistics([[0.0, 0.0], [0.5, 0.5]])
    np.testing.assert_array_equal(cov, np.zeros((2, 2)))


def test_eq2_to_6_density_worked_example():
    # sigma_x = 1, sigma_y = 2, sigma_xy = 1 -> rho = 0.5, P = 0.75 (eq 3).
    # At X = 1, Y = 2 (eq 5-6): D = (1 + 1 - 2*0.5*1*2/2) / 1.5 = 2/3 (eq 4).
    # f = exp(-2/3) / (2 pi * 1 * 2 * sqrt(0.75)) (eq 2).
    mu = np.array([3.0, -1.0])
    cov = np.array([[1.0, 1.0], [1.0, 4.0]])
    expected = math.exp(-2.0 / 3.0) / (2 * math.pi * 2.0 * math.sqrt(0.75))
    assert pdf(mu + [1.0, 2.0], mu, cov) == pytest.approx(expected, rel=1e-12)
    # D is half the squared Mahalanobis distance.
    assert mahalanobis_sq(mu + [1.0, 2.0], mu, cov) == pytest.approx(4.0 / 3.0)


def test_eq2_density_of_a_degenerate_region_is_an_error_not_nan():
    with pytest.raises(DegenerateRegionError, match="singular"):
        pdf([0.0, 0.0], [0.0, 0.0], np.zeros((2, 2)))
    with pytest.raises(DegenerateRegionError, match="rho"):
        pdf([0.0, 0.0], [0.0, 0.0], [[1.0, 2.0], [2.0, 4.0]])


def test_region_is_the_k_sigma_ellipse_around_the_prediction():
    hist = np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 1.0], [6.0, 4.0]])
    region = pa.predict_region(hist, window=5, k=2.0)
    np.testing.assert_allclose(region.mean, [9.0, 7.0])  # eq (1)
    a, b, _ = region.semi_axes()
    lam = np.linalg.eigvalsh(region.cov)
    np.testing.assert_allclose([b, a], 2.0 * np.sqrt(lam))


def test_nearest_point_worked_examples():
    # Axis-aligned ellipse diag(4, 1), k = 1: semi-axes 2 and 1.
    cov = np.diag([4.0, 1.0])
    mu = np.zeros(2)
    near = pa.nearest_point_on_ellipse
    np.testing.assert_allclose(near([3.0, 0.0], mu, cov, 1.0), [2.0, 0.0])
    np.testing.assert_allclose(near([0.0, 5.0], mu, cov, 1.0), [0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(near([0.5, 0.5], mu, cov, 1.0), [0.5, 0.5])  # inside
    # Circle of radius k = 2 (cov = I): (3, 4) is 5 away, nearest (1.2, 1.6).
    np.testing.assert_allclose(near([3.0, 4.0], mu, np.eye(2), 2.0), [1.2, 1.6])
    # Zero variance: the region is the point mu.
    np.testing.assert_allclose(near([3.0, 4.0], [1.0, 1.0], np.zeros((2, 2))), [1.0, 1.0])
    # |rho| = 1: a segment from -(2,2) to (2,2) for cov [[1,1],[1,1]], k = 2.
    seg = np.array([[1.0, 1.0], [1.0, 1.0]])
    np.testing.assert_allclose(near([5.0, 0.0], mu, seg, 2.0), [2.0, 2.0], atol=1e-12)
    np.testing.assert_allclose(near([1.0, -1.0], mu, seg, 2.0), [0.0, 0.0], atol=1e-12)


def test_eq17_attraction():
    # -C1 (X - X_goal) with C1 = 0.01, X = (0, 0), goal (10, 10): (0.1, 0.1).
    np.testing.assert_allclose(attraction([0.0, 0.0], [10.0, 10.0], 0.01), [0.1, 0.1])


def test_eq18_repulsion_as_printed_and_exact_gradient():
    # X = (0, 0), X_d = (0.5, 0): d = 0.5, (1/d - 1/p0) = 1.
    # As printed: C2 * 1 * (X - X_d)/d^2 = 3.5e-3 * (-0.5, 0)/0.25 = (-0.007, 0).
    # Gradient:   C2 * 1 * (X - X_d)/d^3 = 3.5e-3 * (-0.5, 0)/0.125 = (-0.014, 0).
    f = repulsion([0.0, 0.0], [0.5, 0.0], 3.5e-3, 1.0, mode="paper")
    np.testing.assert_allclose(f, [-0.007, 0.0])
    g = repulsion([0.0, 0.0], [0.5, 0.0], 3.5e-3, 1.0, mode="gradient")
    np.testing.assert_allclose(g, [-0.014, 0.0])
    # Beyond p0 there is no repulsion.
    np.testing.assert_array_equal(repulsion([0.0, 0.0], [1.5, 0.0], 3.5e-3, 1.0), [0.0, 0.0])


def test_eq18_gradient_option_is_the_numerical_gradient_of_eq16():
    c2, p0 = 3.5e-3, 1.0
    xd = np.array([0.3, -0.2])

    def u_rep(x: np.ndarray) -> float:
        d = float(np.linalg.norm(x - xd))
        return 0.5 * c2 * (1.0 / d - 1.0 / p0) ** 2 if d <= p0 else 0.0

    x = np.array([-0.1, 0.25])
    eps = 1e-7
    num = -np.array([(u_rep(x + e) - u_rep(x - e)) / (2 * eps) for e in np.eye(2) * eps])
    np.testing.assert_allclose(repulsion(x, xd, c2, p0, mode="gradient"), num, rtol=1e-6)


def test_eq19_to_21_step_worked_example():
    # One static obstacle at (0.5, 0) (its region is the point), robot at the origin.
    # F = (0.1, 0.1) + (-0.007, 0) = (0.093, 0.1)            (eq 19)
    # F0 = F / |F|, |F| = sqrt(0.093^2 + 0.1^2)              (eq 20)
    # X_1 = X_0 + 0.5 F0                                     (eq 21)
    field = pa.PotentialField()
    assert (field.c1, field.c2, field.p0, field.v) == (0.010, 3.5e-3, 1.0, 0.50)  # Table I
    region = pa.predict_region(np.array([[[0.5, 0.0]]]))
    f = field.force([0.0, 0.0], [10.0, 10.0], region)
    np.testing.assert_allclose(f, [0.093, 0.1])
    norm = math.sqrt(0.093**2 + 0.1**2)
    step = field.step([0.0, 0.0], [10.0, 10.0], region)
    np.testing.assert_allclose(step, [0.5 * 0.093 / norm, 0.5 * 0.1 / norm])


def test_eq21_snaps_onto_a_goal_within_one_step():
    field = pa.PotentialField()
    np.testing.assert_allclose(field.step([9.8, 9.8], [10.0, 10.0], None), [10.0, 10.0])


def test_zero_force_means_no_step():
    # Attraction exactly cancelled by the repulsion: the robot stays put.
    # Robot at (0,0), goal at (1, 0): F_att = (0.01, 0). Obstacle point at (d, 0) with
    # C2 (1/d - 1) / d = 0.01 -> choose C2 so that d = 0.5: C2 * 1 / 0.5 = 0.01, C2 = 0.005.
    field = pa.PotentialField(c2=0.005)
    region = pa.predict_region(np.array([[[0.5, 0.0]]]))
    np.testing.assert_allclose(field.force([0.0, 0.0], [1.0, 0.0], region), [0.0, 0.0], atol=1e-15)
    np.testing.assert_array_equal(field.step([0.0, 0.0], [1.0, 0.0], region), [0.0, 0.0])


def test_robot_inside_region_is_pushed_away_from_the_centre_with_d_min():
    field = pa.PotentialField()
    region = pa.PredictionRegion(np.array([[0.0, 0.0]]), np.eye(2)[None] * 1.0, 2.0)
    # Robot at (0.1, 0) is inside (radius 2): push along +x with d = d_min = 1e-3.
    f = field.repulsions([0.1, 0.0], [10.0, 0.0], region)[0]
    expected = 3.5e-3 * (1 / 1e-3 - 1.0) / 1e-3
    np.testing.assert_allclose(f, [expected, 0.0])


def test_robot_exactly_on_the_centre_is_pushed_across_the_obstacle_velocity():
    field = pa.PotentialField()
    region = pa.PredictionRegion(
        np.array([[0.0, 0.0]]), np.zeros((1, 2, 2)), 2.0, velocity=np.array([[1.0, 0.0]])
    )
    f = field.repulsions([0.0, 0.0], [10.0, 0.0], region)[0]
    assert np.all(np.isfinite(f))
    assert f[0] == pytest.approx(0.0) and f[1] > 0  # +90 degrees from the velocity
