"""Fuzzing what a people tracker sends: seeded random observation streams — shuffled,
repeated and non-finite times, duplicated ids, NaN and infinite coordinates, jumps, ids
reused after a gap, people coming and going — through :class:`probavoid.Tracker` and
:class:`probavoid.ControlLoopPlanner`. Nothing raises, every command is finite, and the
tracker counts what it dropped or repaired.

CI runs ``STREAMS`` streams (``PROBAVOID_FUZZ_STREAMS=100000`` for the full run).
"""

from __future__ import annotations

import os

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import probavoid as pa

STREAMS = int(os.environ.get("PROBAVOID_FUZZ_STREAMS", "1500"))
PLANNERS = ("paper", "predictive", "orca")


def random_stream(rng: np.random.Generator, frames: int) -> list[tuple[float, dict]]:
    """Frames a faulty tracker could send: people walking, with every fault mixed in."""
    n = int(rng.integers(0, 12))
    pos = rng.uniform(-5, 5, (n, 2))
    vel = rng.normal(0, 1, (n, 2))
    t = float(rng.uniform(-100, 100))
    out: list[tuple[float, dict]] = []
    for _ in range(frames):
        t += float(rng.choice([0.05, 0.1, 0.25, 0.0, -0.1, rng.exponential(0.3)]))
        pos += vel * 0.1
        frame: dict = {}
        for j in range(n):
            if rng.random() < 0.2:
                continue  # missed
            p = pos[j] + rng.normal(0, 0.1, 2)
            r = rng.random()
            if r < 0.05:
                p = np.array([np.nan, p[1]])
            elif r < 0.08:
                p = np.array([p[0], rng.choice([np.inf, -np.inf])])
            elif r < 0.12:
                p = p + rng.uniform(-20, 20, 2)  # a jump (an id switch)
            oid = int(j if rng.random() > 0.05 else rng.integers(0, 3))  # ids reused
            frame[oid] = p
        if rng.random() < 0.05:
            frame[f"ghost{int(rng.integers(0, 4))}"] = rng.uniform(-5, 5, 2)  # false detection
        ts = t if rng.random() > 0.02 else float(rng.choice([np.nan, np.inf]))
        out.append((ts, frame))
        if rng.random() < 0.05:
            out.append((ts, dict(frame)))  # the same frame twice
    if rng.random() < 0.3:
        order = rng.permutation(len(out))  # shuffled
        out = [out[i] for i in order]
    return out


def _drive(stream: list[tuple[float, dict]], planner: str, dt: float) -> pa.Tracker:
    tr = pa.Tracker(dt=dt)
    loop = pa.ControlLoopPlanner(planner, dt=dt, speed=1.0)
    x = np.zeros(2)
    for t, frame in stream:
        tr.update(t, frame)
        now = tr.time
        v = loop.plan(x, [6.0, 0.0], tr, now)
        assert v.shape == (2,) and np.all(np.isfinite(v)), (planner, t, frame, v)
        assert np.hypot(*v) <= 1.0 + 1e-9
        x = x + v * 0.05
    return tr


def test_seeded_streams_never_raise_and_give_finite_commands() -> None:
    rng = np.random.default_rng(20261224)
    totals: dict[str, int] = {}
    for k in range(STREAMS):
        stream = random_stream(rng, int(rng.integers(1, 12)))
        tr = _drive(stream, PLANNERS[k % len(PLANNERS)], float(rng.choice([0.1, 0.25, 0.4])))
        for key, value in tr.stats.as_dict().items():
            totals[key] = totals.get(key, 0) + value
    # every kind of fault was generated, met and counted
    for kind in ("out_of_order", "repeated_time", "duplicate_frames", "bad_time", "non_finite",
                 "jumps", "reused_ids", "coasted"):  # fmt: skip
        assert totals[kind] > 0, (kind, totals)


@settings(max_examples=150, deadline=None)
@given(
    frames=st.lists(
        st.tuples(
            st.one_of(st.floats(-5, 5), st.just(float("nan")), st.just(float("inf"))),
            st.dictionaries(
                st.integers(0, 4),
                st.tuples(st.floats(allow_nan=True, allow_infinity=True, width=32),
                          st.floats(allow_nan=True, allow_infinity=True, width=32)),
                max_size=5,
            ),
        ),
        max_size=15,
    ),
    planner=st.sampled_from(PLANNERS),
)
def test_any_stream_of_numbers_is_taken_without_an_exception(frames, planner) -> None:
    tr = _drive(frames, planner, 0.25)
    s = tr.stats
    taken = s.frames + s.out_of_order + s.repeated_time + s.bad_time
    assert taken == len(frames)  # every frame is either taken or counted as dropped


def test_a_shuffled_duplicated_nan_stream_is_counted_by_kind() -> None:
    tr = pa.Tracker(dt=0.25)
    frames = [(0.0, {1: [0.0, 0.0]}), (0.25, {1: [0.25, 0.0]}), (0.5, {1: [0.5, 0.0]})]
    stream = [frames[0], frames[2], frames[1], frames[2], (0.75, {1: [np.nan, 0.0], 2: [1, 1]}),
              (np.nan, {1: [1.0, 0.0]}), (1.0, [(1, [1.0, 0.0]), (1, [9.0, 9.0])])]  # fmt: skip
    for t, f in stream:
        tr.update(t, f)
    s = tr.stats
    assert (s.frames, s.out_of_order, s.duplicate_frames, s.non_finite, s.bad_time,
            s.duplicate_ids) == (4, 1, 1, 1, 1, 1)  # fmt: skip
    ids, hists = tr.snapshot()
    assert ids == [1, 2]
    # taken at 0, 0.5 and 1.0 (the first of the repeated id), resampled every 0.25 s
    want = np.stack([np.arange(0.0, 1.01, 0.25), np.zeros(5)], axis=1)
    np.testing.assert_allclose(hists[0], want, atol=1e-12)
