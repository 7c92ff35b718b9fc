"""The ``risk`` planner's closed-form hit probability against Monte Carlo."""

from __future__ import annotations

import numpy as np
import pytest

from probavoid.planners.risk import moment_risk

R = 0.65


@pytest.mark.parametrize(
    ("sd", "d"),
    [(0.05, 0.7), (0.1, 0.6), (0.3, 0.8), (0.3, 0.0), (0.6, 1.0), (1.0, 2.0), (0.22, 0.9)],
)
def test_the_hit_probability_is_the_gaussians_mass_in_the_disc(sd: float, d: float) -> None:
    plans = np.array([[[d, 0.0], [d, 0.0]]])  # the robot stands d from the person's mean
    p = moment_risk(plans, np.zeros((1, 2)), np.zeros((1, 2)), np.eye(2)[None] * sd**2, R, 1.0)
    z = np.random.default_rng(0).normal(0.0, sd, (200_000, 2))
    mc = float(np.mean(np.hypot(z[:, 0] - d, z[:, 1]) < R))
    assert p[0] == pytest.approx(mc, abs=0.07)


def test_people_combine_as_independent_risks_and_far_ones_do_not_count() -> None:
    plans = np.array([[[0.7, 0.0], [0.7, 0.0]]])
    one = moment_risk(plans, np.zeros((1, 2)), np.zeros((1, 2)), np.eye(2)[None] * 0.09, R, 1.0)
    two = moment_risk(plans, np.array([[0.0, 0.0], [1.4, 0.0]]), np.zeros((2, 2)),
                      np.stack([np.eye(2) * 0.09] * 2), R, 1.0)  # fmt: skip
    far = moment_risk(plans, np.array([[0.0, 0.0], [50.0, 0.0]]), np.zeros((2, 2)),
                      np.stack([np.eye(2) * 0.09] * 2), R, 1.0)  # fmt: skip
    assert two[0] == pytest.approx(1 - (1 - one[0]) ** 2)
    assert far[0] == pytest.approx(one[0])


def test_a_later_step_is_discounted() -> None:
    # the person walks onto where the robot stands; first contact at step 3 of 3
    plans = np.zeros((1, 4, 2))
    mean = np.array([[0.5, 0.0]])
    tiny = np.eye(2)[None] * 1e-6
    full = moment_risk(plans, np.array([[-1.5, 0.0]]), mean, tiny, 0.2, 1.0)
    half = moment_risk(plans, np.array([[-1.5, 0.0]]), mean, tiny, 0.2, 0.5)
    assert full[0] == pytest.approx(1.0)
    assert half[0] == pytest.approx(0.25, abs=1e-6)  # gamma ** (3 - 1)
