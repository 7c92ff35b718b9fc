"""Random crowds and robot states for the tests that hold a compiled planner step to the
numpy path it replaced."""

from __future__ import annotations

import numpy as np

from probavoid.robot.models import Unicycle


class NumpyUnicycle(Unicycle):
    """A unicycle the planners do not recognise as ``Unicycle`` itself: they take the numpy
    path with it (the compiled one is for ``type(model) is Unicycle``)."""


def random_histories(rng: np.random.Generator, n: int, spread: float) -> list[np.ndarray]:
    """``n`` histories of 1-24 positions: still or drifting (0.3 m a step), with 5 cm
    jitter, around a point within ``spread`` metres of the origin on each axis."""
    return [np.cumsum(rng.normal(size=2) * 0.3 * rng.integers(0, 2)
                      + rng.normal(size=(int(rng.integers(1, 25)), 2)) * 0.05, axis=0)
            + rng.uniform(-spread, spread, 2) for _ in range(n)]  # fmt: skip


def random_state(rng: np.random.Generator) -> np.ndarray:
    """A unicycle's state ``[x, y, theta, v, omega]`` near the origin, any heading."""
    return np.array([*rng.uniform(-1, 1, 2), rng.uniform(-4, 4), rng.uniform(0, 1),
                     rng.uniform(-1, 1)])  # fmt: skip


def assert_same_mpc_step(fast, slow, got: np.ndarray, want: np.ndarray) -> None:
    """Two sampled planners took the same step (bit for bit where the kernels reproduce
    numpy, :data:`probavoid._vecmath.EXACT`), with the same watchdog clock and the same
    draws from their generators."""
    from probavoid._vecmath import EXACT

    if EXACT:
        assert np.array_equal(got, want)
    else:
        np.testing.assert_allclose(got, want, atol=1e-9)
    assert (fast._step, fast._best, fast._best_step) == (slow._step, slow._best, slow._best_step)
    assert fast.rng.bit_generator.state == slow.rng.bit_generator.state
