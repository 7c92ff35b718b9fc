"""The compiled unicycle rollouts against the models' numpy path: bit for bit on this machine."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from probavoid.planners.lookahead import command_rollouts
from probavoid.robot import Unicycle


@dataclass(frozen=True)
class _NumpyUnicycle(Unicycle):
    """The same model; command_rollouts takes its generic numpy loop for a subclass."""


@settings(max_examples=150, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    c=st.integers(1, 40),
    steps=st.integers(1, 16),
    a_max=st.one_of(st.none(), st.floats(0.2, 3.0)),
    alpha_max=st.one_of(st.none(), st.floats(0.2, 5.0)),
    v_min=st.sampled_from([0.0, -0.5]),
    dt=st.sampled_from([0.1, 0.25, 1.0]),
)
def test_unicycle_rollouts_equal_the_numpy_path(seed, c, steps, a_max, alpha_max, v_min, dt):
    rng = np.random.default_rng(seed)
    limits = {"v_max": 1.0, "w_max": 1.05, "a_max": a_max, "alpha_max": alpha_max,
              "v_min": v_min}
    fast, plain = Unicycle(**limits), _NumpyUnicycle(**limits)
    state = np.array([*rng.uniform(-3, 3, 2), rng.uniform(-np.pi, np.pi),
                      rng.uniform(0, 1), rng.uniform(-1, 1)])
    goal = rng.uniform(-5, 5, 2)
    if rng.random() < 0.1:
        goal = state[:2].copy()  # the target on the robot
    first = np.column_stack([rng.uniform(v_min, 1.0, c), rng.uniform(-1.05, 1.05, c)])
    first[0] = 0.0
    hold = rng.integers(0, steps + 1, c).astype(np.float64)
    a = command_rollouts(fast, state, goal, first, hold, steps, dt)
    b = command_rollouts(plain, state, goal, first, hold, steps, dt)
    assert a.shape == b.shape == (c, steps + 1, 5)
    if np.array_equal(a, b):  # bit for bit where numba's sin and cos are numpy's (here)
        return
    # Elsewhere numpy may take other SIMD sin / cos: the same within rounding, headings
    # compared on the circle.
    turn = (a[..., 2] - b[..., 2] + np.pi) % (2 * np.pi) - np.pi
    np.testing.assert_allclose(turn, 0.0, atol=1e-9)
    np.testing.assert_allclose(a[..., [0, 1, 3, 4]], b[..., [0, 1, 3, 4]], rtol=0, atol=1e-9)


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), c=st.integers(1, 40), samples=st.integers(1, 20),
       dt=st.sampled_from([0.1, 0.25, 1.0]))
def test_first_step_paths_equal_the_numpy_path(seed, c, samples, dt):
    """A unicycle's first-step points, compiled, against the models' numpy arcs."""
    from probavoid.planners.lookahead import first_step_path

    rng = np.random.default_rng(seed)
    fast, plain = Unicycle(v_max=1.0, w_max=1.05), _NumpyUnicycle(v_max=1.0, w_max=1.05)
    state = np.array([*rng.uniform(-3, 3, 2), rng.uniform(-np.pi, np.pi), 0.5, 0.1])
    first = np.column_stack([rng.uniform(-0.5, 1.0, c), rng.uniform(-1.05, 1.05, c)])
    first[0] = (0.7, 0.0)  # straight
    a = first_step_path(fast, state, first, dt, samples)
    b = first_step_path(plain, state, first, dt, samples)
    assert a.shape == b.shape
    if not np.array_equal(a, b):  # bit for bit where numba's sin and cos are numpy's (here)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)
