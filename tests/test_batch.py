"""The batch engine: the same seeds give the same episodes whatever the batch size, the
backend or the planner path (batched kernel or one planner per episode)."""

from __future__ import annotations

import copy
import math
import pickle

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


def _identical(a: pa.EpisodeResult, b: pa.EpisodeResult) -> None:
    """Every field of two results, bit for bit (types too), the tracks' arrays included."""
    assert a.metrics() == b.metrics()
    assert [type(v) for v in a.metrics().values()] == [type(v) for v in b.metrics().values()]
    for x, y in [(a.robot, b.robot), (a.step_clearance, b.step_clearance),
                 (a.tracks.positions, b.tracks.positions), (a.tracks.present, b.tracks.present),
                 (a.tracks.radius, b.tracks.radius)]:
        assert x.dtype == y.dtype and x.shape == y.shape
        np.testing.assert_array_equal(x.view(np.uint8), y.view(np.uint8))
    assert a.collision_at_first_sight is b.collision_at_first_sight


def _numpys_tracks(sc: Scenario, seeds) -> list[ObstacleTracks]:
    return [sc.obstacles(s) for s in seeds]


@pytest.mark.parametrize("planner", ["paper", "straight"])
def test_the_motion_drawn_by_the_engine_gives_the_episodes_of_numpys_tracks(planner):
    """The reference check: the compiled engine drawing the obstacles' motion itself (as
    far as each episode goes) gives bit for bit the episodes of the tracks numpy's
    generators draw seed by seed — every field, the tracks and the first-sight flag."""
    cases = [(crossing_scenario(10), range(300))]
    cases += [(pa.paper_scenario(p), range(1000, 1200)) for p in pa.PATTERNS]
    statuses = set()
    for sc, seeds in cases:
        drawn = simulate_batch(sc, planner, seeds, chunk=128)
        given = simulate_batch(sc, planner, seeds, tracks=_numpys_tracks(sc, seeds))
        assert len(drawn) == len(given) == len(seeds)
        for a, b in zip(drawn, given, strict=True):
            _identical(a, b)
        statuses |= {r.status for r in drawn}
    assert statuses >= {"collision", "success"}
    one = pa.simulate(crossing_scenario(10), planner, seed=7)
    _identical(one, simulate_batch(crossing_scenario(10), planner, range(10))[7])


def test_a_study_of_drawn_motion_equals_one_of_numpys_tracks():
    sc = crossing_scenario(10)
    plain = Scenario(name=sc.name, start=sc.start, goal=sc.goal,
                     obstacles=lambda seed: sc.obstacles(seed), robot_radius=sc.robot_radius,
                     robot_speed=sc.robot_speed, dt=sc.dt, max_steps=sc.max_steps)
    assert run_study(sc, "paper", range(300), chunk=70).as_dict() == run_study(
        plain, "paper", range(300), chunk=70).as_dict()


def test_without_numpys_trigonometry_the_engine_lets_numpy_draw(monkeypatch):
    sc = crossing_scenario(4)
    want = simulate_batch(sc, "paper", range(30))
    monkeypatch.setattr(kernel, "_trig_is_numpys", lambda: False)
    assert not kernel.compiled_walk()
    for a, b in zip(simulate_batch(sc, "paper", range(30)), want, strict=True):
        _identical(a, b)


def test_a_drawn_motion_stepped_together_equals_it_run_to_the_end():
    pytest.importorskip("numba")
    sc = crossing_scenario(5)
    seeds = list(range(30))
    b = pa.sim.BatchEpisodes(sc, kernel.Walk(sc.obstacles.random_walk, seeds), seeds, "paper")
    spec = pa.make_planner("paper").kernel()
    reach = spec.reach(b.speed, b.dt)
    while (idx := b.active()).size:
        b.advance(kernel.plan_tracks(spec, b.x, b.goal, b.positions, b.runs, b.t, reach, idx,
                                     pa.sim.batch.MAX_HISTORY))
    for e, r in enumerate(simulate_batch(sc, "paper", seeds)):
        _identical(b.result(e), r)


def test_the_results_are_a_read_only_list_built_on_access():
    sc = pa.paper_scenario("random")
    res = simulate_batch(sc, "paper", range(20))
    listed = [pa.simulate(sc, "paper", seed=s) for s in range(20)]
    assert len(res) == 20 and res[0] is res[0] and res[-1] is res[19]
    assert res[2:5] == res[2:5] and [r.seed for r in res[::-7]] == [19, 12, 5]
    assert [r.seed for r in res] == list(range(20)) and res[3] in res
    with pytest.raises(IndexError):
        res[20]
    assert res == list(res) and list(res) == res and res != tuple(res)
    assert isinstance(res + [listed[0]], list) and len([listed[0]] + res) == 21
    for a, b in zip(res, listed, strict=True):
        _identical(a, b)
    again = pickle.loads(pickle.dumps(res))
    assert isinstance(again, list) and len(again) == 20
    for a, b in zip(again, listed, strict=True):
        _identical(a, b)
    deep = copy.deepcopy(res[4])
    _identical(deep, listed[4])
    assert type(deep.tracks) is ObstacleTracks and type(again[4].tracks) is ObstacleTracks


def test_the_results_columns_and_frame_are_the_results_values():
    pd = pytest.importorskip("pandas")
    sc = [pa.paper_scenario("random"), *_mixed_scenarios()[:4], pa.paper_scenario("multi")] * 3
    seeds = list(range(50, 50 + len(sc)))
    res = simulate_batch(sc, "paper", seeds, chunk=4)
    cols = res.columns()
    for i, r in enumerate(res):
        for key, value in r.metrics().items():
            want = -1 if value is None else value
            assert cols[key][i] == want, (key, i)
        assert cols["collision_at_first_sight"][i] == r.collision_at_first_sight
    frame = res.to_frame()
    want = pd.DataFrame([{**r.metrics(), "collision_at_first_sight": r.collision_at_first_sight}
                         for r in res])
    pd.testing.assert_frame_equal(frame, want)


@pytest.mark.parametrize("kinematics", ["unicycle", "diff-drive"])
def test_a_turning_robot_batched_is_each_episode_alone(kinematics):
    # Each episode's swept check samples its own arc in as many chords as it needs alone;
    # one count for the whole batch (the largest) once made the batch differ in the last
    # digits of a clearance, and so made a run depend on how it was cut into chunks.
    specs = suite_episodes("crowd", 8, 3, kinematics=kinematics, visible=True)
    whole = run_bench(specs, ["orca"])
    for i, spec in enumerate(specs):
        alone = run_bench([spec], ["orca"]).iloc[0]
        assert whole.iloc[i]["min_distance"] == alone["min_distance"]
        assert whole.iloc[i]["time_s"] == alone["time_s"]
