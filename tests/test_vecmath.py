"""The compiled kernels' arctan2 and power: numpy's, bit for bit (SVML where numpy uses it)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from probavoid import _vecmath as vm

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
exact = pytest.mark.skipif(not vm.EXACT, reason="this numpy's arctan2 / power are neither "
                           "SVML's nor the C library's")


@exact
@settings(max_examples=200, deadline=None)
@given(arrays(np.float64, st.integers(0, 40), elements=finite),
       arrays(np.float64, st.integers(0, 40), elements=finite))
def test_atan2_is_numpys(y, x):
    n = min(y.size, x.size)
    out = np.full(n, np.nan)
    vm.atan2_into(out, y, x, n, vm.SVML)
    assert np.array_equal(out, np.arctan2(y[:n], x[:n]))


@exact
@settings(max_examples=200, deadline=None)
@given(arrays(np.float64, st.integers(0, 40), elements=st.floats(0.0, 1e6)),
       arrays(np.float64, st.integers(0, 40), elements=st.floats(-6.0, 6.0)))
def test_power_is_numpys(x, p):
    n = min(x.size, p.size)
    out = np.full(n, np.nan)
    vm.power_into(out, x, p, n, vm.SVML)
    with np.errstate(divide="ignore", over="ignore"):
        assert np.array_equal(out, np.power(x[:n], p[:n]))


@exact
def test_many_values_and_the_chosen_routine():
    """A million values across magnitudes, every quadrant; and the routine chosen is the
    one numpy's dispatch table names, on this machine."""
    rng = np.random.default_rng(7)
    n = 1_000_003
    y = rng.normal(size=n) * 10.0 ** rng.uniform(-6, 6, n)
    x = rng.normal(size=n) * 10.0 ** rng.uniform(-6, 6, n)
    out = np.empty(n)
    vm.atan2_into(out, y, x, n, vm.SVML)
    assert np.array_equal(out, np.arctan2(y, x))
    base, expo = np.abs(y), rng.uniform(-4, 4, n)
    vm.power_into(out, base, expo, n, vm.SVML)
    assert np.array_equal(out, np.power(base, expo))
    assert vm.SVML == (vm._HAVE_SVML and vm._numpy_dispatch_svml())


@settings(max_examples=200, deadline=None)
@given(arrays(np.float64, st.integers(0, 600), elements=st.floats(-1e6, 1e6)))
def test_row_sum_is_numpys_pairwise_sum(a):
    """numpy's sum of a row, bit for bit, below and above its 8- and 128-element blocks."""
    assert vm.row_sum(a, 0, a.size) == a.sum()
    if a.size > 3:
        assert vm.row_sum(a, 2, a.size - 3) == a[2:-1].sum()


@given(finite, finite)
def test_scalar_maximum_minimum_clip_are_numpys(a, b):
    assert vm.maximum(a, b) == np.maximum(a, b) and vm.minimum(a, b) == np.minimum(a, b)
    lo, hi = min(a, b), max(a, b)
    assert vm.clip(a * 0.5, lo, hi) == np.clip(a * 0.5, lo, hi)
