"""The compiled kernels of the sampled MPC against plain references: the culled hit
test against every pair, the first-step clearance against its broadcast formula, the
vectorised futures against the draws of one obstacle after another."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from probavoid.planners import EpisodeInfo, _hits
from probavoid.planners.sampled import (
    SampledPlanner,
    first_step_clearance,
    path_disc_clearance,
    robot_plans,
)


def _random_walkers(rng: np.random.Generator, n: int, spread: float) -> list[np.ndarray]:
    out = []
    for _ in range(n):
        t = int(rng.integers(1, 25))
        out.append(rng.uniform(-spread, spread, 2) + np.cumsum(rng.normal(0, 0.2, (t, 2)), 0))
    return out


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(0, 40), reach=st.floats(0.05, 2.0),
       spread=st.floats(0.5, 20.0))  # fmt: skip
def test_the_culled_hit_test_equals_testing_every_pair(seed, n, reach, spread) -> None:
    rng = np.random.default_rng(seed)
    planner = SampledPlanner(futures=16)
    planner.reset(EpisodeInfo(dt=0.25))
    hist = _random_walkers(rng, n, spread)
    fut = np.ascontiguousarray(planner.futures(hist, 0.25)) if n else np.zeros((16, 17, 0, 2))
    plans = robot_plans(rng.normal(size=2), np.array([6.0, 1.0]), 0.25, 16, 8, (1, 3))
    got = _hits.plan_hits(plans, fut, reach, 0.9)
    np.testing.assert_array_equal(got, _hits.plan_hits_all_pairs(plans, fut, reach, 0.9))


def test_the_hit_test_finds_hits_it_could_cull_wrongly() -> None:
    # future 0: an obstacle standing 0.42 m off the end of plan 0, diagonally (its box
    # within reach only at a corner); future 1: one crossing plan 1's path 0.38 m ahead
    plans = np.array([[[0.0, 0.0], [1.0, 0.0]], [[0.0, 0.0], [0.0, 1.0]]])
    fut = np.array([[[[1.3, 0.3]], [[1.3, 0.3]]], [[[0.6, 1.0]], [[-0.6, 1.0]]]])  # (2, 2, 1, 2)
    got = _hits.plan_hits(plans, fut, 0.5, 0.9)
    np.testing.assert_array_equal(got, _hits.plan_hits_all_pairs(plans, fut, 0.5, 0.9))
    np.testing.assert_array_equal(got, [[1.0, 0.0], [0.0, 1.0]])
    np.testing.assert_array_equal(_hits.plan_hits(plans, fut, 0.4, 0.9), [[0.0, 0.0], [0.0, 1.0]])


def _broadcast_first_step(x, first, pos, disc_c, disc_r):
    tau = np.linspace(0.0, 1.0, 21)
    q = (pos - x)[None, None] + tau[None, :, None, None] * (
        disc_c[None, None] - (first - x)[:, None, None])
    return (np.hypot(q[..., 0], q[..., 1]) - tau[None, :, None] * disc_r[None, None]).min(
        axis=(1, 2))  # fmt: skip


def _broadcast_path(path, pos, disc_c, disc_r):
    tau = np.arange(path.shape[1], dtype=np.float64) / (path.shape[1] - 1)
    q = (pos[None, None] + tau[None, :, None, None] * disc_c[None, None]) - path[:, :, None]
    return (np.hypot(q[..., 0], q[..., 1]) - tau[None, :, None] * disc_r[None, None]).min(
        axis=(1, 2))  # fmt: skip


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 60), p=st.integers(1, 40))
def test_the_first_step_clearance_equals_its_broadcast_formula(seed, n, p) -> None:
    rng = np.random.default_rng(seed)
    x, first = rng.normal(size=2), rng.normal(size=(p, 2))
    pos = rng.normal(size=(n, 2)) * 4
    disc_c, disc_r = rng.normal(size=(n, 2)) * 0.3, rng.uniform(0, 0.4, n)
    np.testing.assert_array_equal(first_step_clearance(x, first, pos, disc_c, disc_r),
                                  _broadcast_first_step(x, first, pos, disc_c, disc_r))
    path = rng.normal(size=(p, 9, 2))
    np.testing.assert_array_equal(path_disc_clearance(path, pos, disc_c, disc_r),
                                  _broadcast_path(path, pos, disc_c, disc_r))
    # a robot's first steps: every path from one point, most obstacles far (the skip acts)
    path = x + np.cumsum(rng.normal(size=(p, 9, 2)) * 0.05, axis=1)
    path[:, 0] = x
    np.testing.assert_array_equal(path_disc_clearance(path, pos, disc_c, disc_r),
                                  _broadcast_path(path, pos, disc_c, disc_r))


def _one_obstacle_after_another(planner: SampledPlanner, histories, dt):
    """The futures drawn obstacle by obstacle (the planner's first implementation)."""
    m, h, n = planner.n_futures, planner.steps(dt), len(histories)
    moves, pos, rng = np.empty((m, h, n, 2)), np.empty((n, 2)), planner.rng
    for i, hist in enumerate(histories):
        pos[i] = hist[-1]
        seen = np.diff(hist, axis=0)[-planner.window :]
        k = len(seen)
        if k == 0:
            r = planner.unknown_speed * dt * np.sqrt(rng.uniform(0.0, 1.0, (m, h)))
            a = rng.uniform(0.0, 2 * np.pi, (m, h))
        elif k == 1:
            moves[:, :, i] = seen[0] + float(np.hypot(*seen[0])) / 2 * rng.standard_normal(
                (m, h, 2))
            continue
        else:
            speed = np.hypot(seen[:, 0], seen[:, 1])
            total = seen.sum(axis=0)
            ref = math.atan2(total[1], total[0]) if np.hypot(*total) > 1e-12 else 0.0
            rel = (np.arctan2(seen[:, 1], seen[:, 0]) - ref + np.pi) % (2 * np.pi) - np.pi
            ws = (speed.max() - speed.min()) / (k - 1)
            wh = (rel.max() - rel.min()) / (k - 1)
            r = rng.uniform(max(speed.min() - ws, 0.0), speed.max() + ws, (m, h))
            a = ref + rng.uniform(max(rel.min() - wh, -np.pi), min(rel.max() + wh, np.pi), (m, h))
        moves[:, :, i] = np.stack([r * np.cos(a), r * np.sin(a)], -1)
    return np.concatenate([np.broadcast_to(pos, (m, 1, n, 2)), pos + np.cumsum(moves, 1)], 1)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 25))
def test_the_futures_are_the_draws_of_one_obstacle_after_another(seed, n) -> None:
    rng = np.random.default_rng(seed)
    hist = _random_walkers(rng, n, 5.0)
    hist[0] = hist[0][-2:]  # one move seen, then (below) seen once
    if n > 2:
        hist[2] = hist[2][-1:]
    a, b = SampledPlanner(futures=32), SampledPlanner(futures=32)
    a.reset(EpisodeInfo(dt=0.4))
    b.reset(EpisodeInfo(dt=0.4))
    for _ in range(2):  # and the generator goes on in step
        np.testing.assert_allclose(a.futures(hist, 0.4), _one_obstacle_after_another(b, hist, 0.4),
                                   rtol=0, atol=1e-12)  # fmt: skip
