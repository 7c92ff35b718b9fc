"""Exact (Clopper–Pearson) intervals of the bench rates, against closed forms."""

from __future__ import annotations

import math

import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st

from probavoid.bench import summarize
from probavoid.stats import rate_interval


def test_zero_and_full_counts_have_closed_forms():
    # P(X = 0 | p) = (1 - p)^n = 0.025 at the upper end: the "rule of three" (~3.69 / n).
    low, high = rate_interval(0, 1000)
    assert low == 0.0
    assert high == pytest.approx(1.0 - 0.025 ** (1 / 1000), rel=1e-9)
    assert high == pytest.approx(0.003682, abs=1e-6)
    low, high = rate_interval(1000, 1000)
    assert (low, high) == (pytest.approx(0.025 ** (1 / 1000), rel=1e-9), 1.0)


def test_one_in_two_by_hand():
    # Lower end: P(X >= 1 | p) = 1 - (1 - p)^2 = 0.025, so p = 1 - sqrt(0.975).
    low, high = rate_interval(1, 2)
    assert low == pytest.approx(1.0 - math.sqrt(0.975), rel=1e-9)
    assert high == pytest.approx(math.sqrt(0.975), rel=1e-9)


def test_nothing_observed_is_the_whole_unit_interval():
    assert rate_interval(0, 0) == [0.0, 1.0]


@pytest.mark.parametrize(
    ("args", "field"),
    [((3, 2), "count"), ((-1, 5), "count"), ((1, 2.5), "total"), ((1, 2, 1.0), "confidence")],
)
def test_bad_arguments_name_the_field(args, field):
    with pytest.raises(ValueError, match=field):
        rate_interval(*args)


@given(st.integers(1, 5000), st.data())
def test_the_interval_holds_the_observed_rate_and_moves_with_the_count(n, data):
    k = data.draw(st.integers(0, n))
    low, high = rate_interval(k, n)
    assert 0.0 <= low <= k / n <= high <= 1.0
    assert high > low
    if k < n:
        low2, high2 = rate_interval(k + 1, n)
        assert low2 > low and high2 > high


def test_summary_rates_carry_their_intervals():
    rows = [
        {
            "planner": "a",
            "group": "g",
            "seed": i,
            "status": s,
            "time_s": 1.0,
            "path_length": 1.0,
            "min_clearance": 0.5,
            "discomfort_steps": 0,
            "n_steps": 4,
        }
        for i, s in enumerate(("collision", "success"))
    ]
    s = summarize(pd.DataFrame(rows))["a"]
    assert s["collision_ci95"] == pytest.approx([1.0 - math.sqrt(0.975), math.sqrt(0.975)])
    assert s["stuck_ci95"] == pytest.approx([0.0, 1.0 - math.sqrt(0.025)])
