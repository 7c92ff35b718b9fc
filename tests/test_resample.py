"""The tracker's compiled resampling against the numpy path it replaced, bit for bit."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import probavoid as pa
from probavoid._resample import resample_reference
from probavoid.tracker import _TIME_SNAP


@settings(max_examples=200, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    frames=st.integers(1, 60),
    dt=st.sampled_from([0.1, 0.25, 0.4, 1.0]),
    rate=st.sampled_from([0.05, 0.1, 0.25, 0.33]),
    drop=st.floats(0.0, 0.6),
    ahead=st.floats(0.0, 0.7),
)
def test_histories_equal_the_numpy_resampling_bit_for_bit(seed, frames, dt, rate, drop, ahead):
    rng = np.random.default_rng(seed)
    tr = pa.Tracker(dt=dt, keep_s=0.5, forget_after=1.0)
    t = 0.0
    pos = rng.uniform(-5, 5, (6, 2))
    for _ in range(frames):
        t += rate * rng.uniform(0.5, 1.5)  # uneven intervals
        pos += rng.normal(0, 0.05, pos.shape)
        seen = {i: pos[i].copy() for i in range(len(pos)) if rng.random() >= drop}
        tr.update(t, seen)
    assert tr.time is not None
    t_ref = tr.time + ahead
    ids, hists = tr.snapshot(t_ref)
    for oid, h in zip(ids, hists, strict=True):
        track = tr._tracks[oid]
        ref = resample_reference(track.times(), track.positions(), t_ref, dt, tr.max_history,
                                 tr.max_extrapolation, tr.time, _TIME_SNAP)
        assert h.shape == ref.shape
        assert np.array_equal(h, ref), (oid, h - ref)


def test_observations_on_the_grid_come_back_exactly():
    tr = pa.Tracker(dt=0.25)
    pts = np.array([[0.1 * k, 1.0 / 3.0 * k] for k in range(8)])
    for k, p in enumerate(pts):
        tr.update(0.25 * k, {"a": p})
    (h,) = tr.histories()
    assert np.array_equal(h, pts)
