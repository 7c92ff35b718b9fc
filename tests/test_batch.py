"""The batch engine: the same seeds give the same episodes whatever the batch size, the
backend or the planner path (batched kernel or one planner per episode)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import probavoid as pa
from probavoid import kernel
from probavoid.bench import run_bench, suite_episodes, summarize
from probavoid.scenarios.crossing import CrossingObstacles, crossing_scenario
from probavoid.scenarios.paper import paper_tracks, paper_tracks_batch
from probavoid.sim import (
    BatchTracks,
    EpisodeStepper,
    ObstacleTracks,
    Scenario,
    run_study,
    simulate_batch,
)

TOL = 1e-12


def _assert_same(a: pa.EpisodeResult, b: pa.EpisodeResult) -> None:
    np.testing.assert_allclose(a.robot, b.robot, rtol=0, atol=TOL)
    np.testing.assert_allclose(a.step_clearance, b.step_clearance, rtol=0, atol=TOL)
    ma, mb = a.metrics(), b.metrics()
    assert ma.keys() == mb.keys()
    for k in ma:
        if isinstance(ma[k], float):
            assert math.isclose(ma[k], mb[k], rel_tol=0, abs_tol=TOL), (k, ma[k], mb[k])
        else:
            assert ma[k] == mb[k], (k, ma[k], mb[k])


def _walkers(n: int, dt: float, steps: int, gaps: bool):
    """Obstacles walking around the robot's path; with ``gaps`` they leave and come back
    (a recorded scene: the history restarts when an obstacle reappears)."""

    def tracks(seed: int) -> ObstacleTracks:
        rng = np.random.default_rng(seed)
        start = rng.uniform([0.0, -2.0], [6.0, 2.0], (n, 2))
        vel = rng.normal(0, 0.4, (n, 2))
        moves = (vel + rng.normal(0, 0.2, (steps, n, 2))) * dt
        pos = np.concatenate([start[None], start + np.cumsum(moves, axis=0)])
        present = np.ones((steps + 1, n), bool)
        if gaps:
            present &= rng.random((steps + 1, n)) > 0.15
        return ObstacleTracks(pos, present, rng.uniform(0.1, 0.3, n))

    return tracks


def _mixed_scenarios() -> list[Scenario]:
    """Episodes that differ in everything but dt: obstacles (0-6, with gaps), start, goal,
    speed, radii, time limit, goal tolerance, stuck rule, collision rule."""
    rng = np.random.default_rng(42)
    out = []
    for i in range(12):
        n = int(rng.integers(0, 7))
        steps = int(rng.integers(15, 60))
        start = rng.uniform(-1, 1, 2)
        goal = start + np.array([6.0, 0.0]) + rng.uniform(-1, 1, 2)
        reference = np.linspace(start, goal, steps + 1)
        out.append(Scenario(
            name=f"mixed-{i}", start=start, goal=goal,
            obstacles=_walkers(n, 0.4, steps, gaps=bool(i % 2)),
            robot_radius=float(rng.uniform(0.1, 0.3)), robot_speed=float(rng.uniform(0.5, 1.5)),
            dt=0.4, max_steps=steps, goal_tolerance=float(rng.choice([1e-9, 0.2])),
            stuck_time_s=float(rng.uniform(2, 6)), stop_on_collision=bool(i % 3),
            discomfort_dist=0.2, reference=reference,
        ))
    return out


@pytest.mark.parametrize("backend", kernel.BACKENDS)
@pytest.mark.parametrize("planner", ["straight", "apf", "paper"])
def test_paper_suite_batch_equals_simulate_whatever_the_batch_size(backend, planner):
    with kernel.use_backend(backend):
        for pattern in pa.PATTERNS:
            sc = pa.paper_scenario(pattern)
            single = [pa.simulate(sc, planner, seed=s) for s in range(40)]
            for chunk in (1, 7, 40):
                for a, b in zip(simulate_batch(sc, planner, range(40), chunk=chunk), single,
                                strict=True):
                    _assert_same(a, b)


@pytest.mark.parametrize("backend", kernel.BACKENDS)
@pytest.mark.parametrize("planner", ["straight", "apf", "paper", "orca", "human"])
def test_mixed_episodes_batch_equals_simulate(backend, planner):
    scenarios = _mixed_scenarios()
    seeds = list(range(100, 100 + len(scenarios)))
    with kernel.use_backend(backend):
        single = [pa.simulate(sc, planner, seed=s) for sc, s in zip(scenarios, seeds, strict=True)]
        for chunk in (1, 5, 12):
            batch = simulate_batch(scenarios, planner, seeds, chunk=chunk)
            for a, b in zip(batch, single, strict=True):
                _assert_same(a, b)
    assert {r.status for r in single} >= {"collision", "success"}


def test_compiled_and_numpy_engines_give_the_same_episodes():
    scenarios = _mixed_scenarios() + [pa.paper_scenario(p) for p in pa.PATTERNS]
    seeds = list(range(len(scenarios)))
    for planner in ("straight", "apf", "paper"):
        with kernel.use_backend("numba"):
            a = simulate_batch(scenarios, planner, seeds)
        with kernel.use_backend("numpy"):
            b = simulate_batch(scenarios, planner, seeds)
        for x, y in zip(a, b, strict=True):
            _assert_same(x, y)


def test_episodes_of_different_dt_are_batched_apart_and_come_back_in_order():
    scenarios = [pa.paper_scenario("random"), *_mixed_scenarios()[:3], pa.paper_scenario("multi")]
    seeds = [5, 6, 7, 8, 9]
    batch = simulate_batch(scenarios, "paper", seeds)
    assert [r.scenario for r in batch] == [s.name for s in scenarios]
    for r, sc, s in zip(batch, scenarios, seeds, strict=True):
        _assert_same(r, pa.simulate(sc, "paper", seed=s))


def test_a_stateful_planner_instance_is_copied_per_episode():
    scenarios = _mixed_scenarios()[:4]
    seeds = [1, 2, 3, 4]
    planner = pa.make_planner("orca", time_horizon=3.0)
    batch = simulate_batch(scenarios, planner, seeds)
    for r, sc, s in zip(batch, scenarios, seeds, strict=True):
        _assert_same(r, pa.simulate(sc, "orca", seed=s, time_horizon=3.0))


@pytest.mark.parametrize("backend", kernel.BACKENDS)
def test_the_step_at_a_time_engine_is_simulate(backend):
    for sc in _mixed_scenarios()[:6]:
        planner = pa.make_planner("paper")
        tracks = sc.obstacles(3)
        ep = EpisodeStepper(sc, tracks, 3, planner.name)
        planner.reset(pa.sim.batch.episode_info(sc, tracks))
        with kernel.use_backend(backend):
            while not ep.done:
                histories, _ = ep.observe()
                ep.advance(planner.plan(ep.x, sc.goal, histories, sc.dt))
            _assert_same(ep.result(), pa.simulate(sc, "paper", seed=3))
        with pytest.raises(RuntimeError, match="already over"):
            ep.advance(ep.x)


def test_vectorised_track_generators_equal_one_seed_at_a_time():
    seeds = [0, 3, 17, 1000]
    for pattern in pa.PATTERNS:
        batch = paper_tracks_batch(pattern, seeds)
        for e, s in enumerate(seeds):
            one = paper_tracks(pattern, s)
            np.testing.assert_array_equal(batch.positions[e], one.positions)
            np.testing.assert_array_equal(batch.present[e], one.present)
    for n in (1, 2, 7, 50):
        gen = CrossingObstacles(n)
        batch = gen.batch(seeds)
        for e, s in enumerate(seeds):
            np.testing.assert_array_equal(batch.positions[e], gen(s).positions)
    stacked = BatchTracks.stack([paper_tracks("multi", 1), paper_tracks("linear", 2)])
    assert stacked.positions.shape == (2, 101, 3, 2)
    assert not stacked.present[1, :, 1:].any()


def test_a_study_in_chunks_equals_the_bench_summary():
    sc = pa.paper_scenario("random")
    seen = []
    study = run_study(sc, "paper", range(150), chunk=40, on_chunk=lambda d, t: seen.append(d))
    assert seen == [40, 80, 120, 150]
    want = summarize(run_bench(suite_episodes("paper", 150, 0, "random"), ["paper"]))["paper"]
    got = study.as_dict()
    for key, value in want.items():
        assert got[key] == pytest.approx(value, rel=1e-12), key
    assert got["steps"] > 0 and got["obstacle_steps"] == got["steps"]  # one obstacle


def test_crossing_scenario_runs_batched_and_alone_alike():
    sc = crossing_scenario(6)
    batch = simulate_batch(sc, "paper", range(10))  # uses CrossingObstacles.batch
    for s, r in enumerate(batch):
        _assert_same(r, pa.simulate(sc, "paper", seed=s))
    assert any(r.collided for r in simulate_batch(sc, "straight", range(10)))


def test_wrong_batch_arguments_name_themselves():
    sc = pa.paper_scenario("linear")
    with pytest.raises(ValueError, match="scenario"):
        simulate_batch([sc, sc], "paper", [1, 2, 3])
    with pytest.raises(ValueError, match="seed"):
        simulate_batch(sc, "paper", [1, -2])
    with pytest.raises(ValueError, match="chunk"):
        simulate_batch(sc, "paper", [1], chunk=0)
    with pytest.raises(ValueError, match="tracks"):
        simulate_batch(sc, "paper", [1, 2], tracks=[paper_tracks("linear", 1)])


def test_the_compiled_engine_on_two_threads_gives_the_same_episodes():
    pytest.importorskip("numba")
    sc = crossing_scenario(8)
    with kernel.use_backend("numba"):
        one = simulate_batch(sc, "paper", range(64))
        kernel.set_threads(2)
        try:
            two = simulate_batch(sc, "paper", range(64))
        finally:
            kernel.set_threads(None)
    for a, b in zip(one, two, strict=True):
        _assert_same(a, b)


def test_a_study_with_a_planner_without_kernel_runs_one_instance_per_episode():
    sc = pa.paper_scenario("random")
    study = run_study(sc, "orca", range(5), chunk=2).as_dict()
    want = summarize(run_bench(suite_episodes("paper", 5, 0, "random"), ["orca"]))["orca"]
    for key, value in want.items():
        assert study[key] == pytest.approx(value, rel=1e-12), key
