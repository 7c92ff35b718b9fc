"""Exact (Clopper–Pearson) intervals of the bench rates, against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st

from probavoid.bench import summarize
from probavoid.stats import cluster_interval, rate_interval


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


# --- the coverage interval: a bootstrap over whole tracks --------------------------------


def test_independent_trials_give_about_the_binomial_interval():
    # 1000 clusters of one trial, half of them hits: the normal approximation is
    # 0.5 +- 1.96 sqrt(0.25 / 1000) = 0.469..0.531
    hits = (np.arange(1000) % 2 == 0)[:, None]
    lo, hi = cluster_interval(hits, np.arange(1000))[0]
    assert lo == pytest.approx(0.469, abs=0.006)
    assert hi == pytest.approx(0.531, abs=0.006)


def test_trials_that_move_together_widen_the_interval():
    # the same 1000 trials as 10 tracks of 100 that are all hits or all misses: the rate
    # rests on 10 draws, not 1000 (binomial 10, p = 0.5: roughly 0.2..0.8)
    hits = (np.arange(1000) // 100 % 2 == 0)[:, None]
    tracks = np.arange(1000) // 100
    lo, hi = cluster_interval(hits, tracks)[0]
    assert lo < 0.25 and hi > 0.75
    lo1, hi1 = cluster_interval(hits, np.arange(1000))[0]
    assert hi - lo > 5 * (hi1 - lo1)


def test_one_track_or_one_outcome_has_no_spread():
    hits = np.array([[True, False], [False, False], [True, False]])
    np.testing.assert_allclose(cluster_interval(hits, [7, 7, 7]), [[2 / 3, 2 / 3], [0, 0]])
    np.testing.assert_allclose(cluster_interval(np.ones((5, 1), bool), range(5)), [[1, 1]])


def test_the_interval_is_seeded():
    rng = np.random.default_rng(1)
    hits, tracks = rng.random((300, 3)) < 0.8, rng.integers(0, 40, 300)
    np.testing.assert_array_equal(cluster_interval(hits, tracks), cluster_interval(hits, tracks))
    assert not np.array_equal(
        cluster_interval(hits, tracks), cluster_interval(hits, tracks, seed=1)
    )


@given(
    st.lists(st.tuples(st.booleans(), st.integers(0, 6)), min_size=1, max_size=60),
)
def test_the_interval_lies_in_the_unit_interval_and_is_ordered(trials):
    hits = np.array([[h] for h, _ in trials])
    tracks = np.array([c for _, c in trials])
    ((lo, hi),) = cluster_interval(hits, tracks, resamples=200)
    assert 0.0 <= lo <= hi <= 1.0
    if hits.all() or not hits.any():
        assert lo == hi == float(hits.mean())


@pytest.mark.parametrize(
    ("args", "field"),
    [
        ((np.ones(3, bool), [0, 1, 2]), "hits"),
        ((np.ones((3, 1), bool), [0, 1]), "clusters"),
        ((np.ones((3, 1), bool), [0, 1, 2], 1.5), "confidence"),
        ((np.ones((3, 1), bool), [0, 1, 2], 0.95, 0), "resamples"),
    ],
)
def test_bad_interval_arguments_name_the_field(args, field):
    with pytest.raises(ValueError, match=field):
        cluster_interval(*args)
