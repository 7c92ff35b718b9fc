"""The perception model (SPEC §2.6): what the planner sees is the faulty tracker's, what
the metrics score is the truth; the same seed gives the same faults for every planner."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import pytest

import probavoid as pa
from probavoid.bench import bench_rows, suite_episodes
from probavoid.sim.collision import swept_min_distance
from probavoid.sim.perception import Perception, PerceptionState, _occluded, parse_perception


def _state(p: Perception, seed: int = 7, dt: float = 0.25) -> PerceptionState:
    return PerceptionState(p, seed, dt, 20)


def _walkers(steps: int, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.arange(steps)[:, None, None] * 0.25
    start = np.stack([np.linspace(-3, 3, n), np.full(n, 2.0)], axis=1)
    pos = start[None] + t * np.array([0.0, -0.5])
    return pos, np.ones((steps, n), dtype=bool), np.full(n, 0.3)


def test_the_names_parse_and_a_bad_one_is_named() -> None:
    p = parse_perception("noise=0.1, dropout=0.2,latency=0.2,range=5,occlusion=1,switch=0.01,"
                         "false=0.02")  # fmt: skip
    assert p == Perception(noise=0.1, dropout=0.2, latency=0.2, range=5.0, occlusion=True,
                           switch=0.01, false=0.02)  # fmt: skip
    assert parse_perception(p.spec()) == p
    assert parse_perception("") is None and parse_perception(None) is None
    for text, match in [("nois=0.1", "unknown 'nois'"), ("noise=abc", "noise must be a number"),
                        ("dropout=1.5", r"dropout must be in \[0, 1\]"), ("noise", "name=value"),
                        ("occlusion=2", "occlusion must be 0 or 1"), ("range=0", "range"),
                        ("noise=-1", "noise must be")]:  # fmt: skip
        with pytest.raises(ValueError, match=match):
            parse_perception(text)


def test_the_cli_names_a_bad_perception_in_one_line() -> None:
    run = subprocess.run([sys.executable, "-m", "probavoid.cli", "bench", "--suite", "crowd",
                          "--planners", "paper", "--episodes", "2", "--perception", "delay=0.2"],
                         capture_output=True, text=True)  # fmt: skip
    assert run.returncode == 2
    assert "--perception" in run.stderr and "unknown 'delay'" in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1


def test_a_perfect_perception_is_the_truth() -> None:
    specs = suite_episodes("crowd", 6, 0)
    perfect = suite_episodes("crowd", 6, 0, perception="keep=0")
    assert perfect[0].scenario.perception == Perception(keep=0.0)
    for planner in ("paper", "predictive", "orca"):
        a = bench_rows(specs, [planner], {})
        b = bench_rows(perfect, [planner], {})
        assert a == b
        assert len(a) == 6


def test_the_same_seed_gives_the_same_faults_whatever_the_robot_does() -> None:
    pos, present, radius = _walkers(30, 6)
    p = Perception(noise=0.2, dropout=0.3, switch=0.2, false=1.0)
    a, b = _state(p), _state(p)
    here, there = np.zeros((30, 2)), np.tile([3.0, -1.0], (30, 1))  # two robots' paths
    for step in range(30):
        fa = a.frame(step, pos[step], present[step], radius, here[step], 0.3, np.inf)
        fb = b.frame(step, pos[step], present[step], radius, there[step], 0.3, np.inf)
        ghosts_a = {k for k in fa if isinstance(k, str)}
        assert {k for k in fa if isinstance(k, int)} == {k for k in fb if isinstance(k, int)}
        for k in fa:
            if isinstance(k, int):
                np.testing.assert_array_equal(fa[k], fb[k])
        assert ghosts_a == {k for k in fb if isinstance(k, str)}
    other = _state(p, seed=8).frame(0, pos[0], present[0], radius, here[0], 0.3, np.inf)
    assert not all(np.array_equal(other[k], fa.get(k)) for k in other if isinstance(k, int))


def test_noise_dropout_and_false_detections_at_their_rates() -> None:
    pos, present, radius = _walkers(1, 10)
    pos, present = np.repeat(pos, 400, axis=0), np.repeat(present, 400, axis=0)  # standing
    s = _state(Perception(noise=0.1, dropout=0.2, false=0.5, range=20.0))
    err, seen, ghosts = [], 0, 0
    for step in range(400):
        frame = s.frame(step, pos[step], present[step], radius, np.zeros(2), 0.3, np.inf)
        for k, q in frame.items():
            if isinstance(k, int):
                err.append(q - pos[step, k])
                seen += 1
            else:
                ghosts += 1
                assert np.hypot(*q) <= 5.0  # within the false detections' reach
    assert abs(seen / 4000 - 0.8) < 0.03
    assert abs(ghosts / 400 - 0.5) < 0.1
    np.testing.assert_allclose(np.std(err, axis=0), [0.1, 0.1], rtol=0.08)


def test_a_person_behind_a_nearer_one_is_hidden() -> None:
    rel = np.array([[2.0, 0.0], [4.0, 0.1], [4.0, 1.5], [1.0, 0.0]])
    dist = np.hypot(rel[:, 0], rel[:, 1])
    hidden = _occluded(rel, dist, np.array([True, True, True, False]), np.full(4, 0.3))
    # 1 is behind 0; 2 is clear of it; 0 would be behind 3, but 3 is not there
    np.testing.assert_array_equal(hidden, [False, True, False, False])


def test_out_of_range_is_not_seen_edge_to_edge() -> None:
    pos = np.array([[4.0, 0.0], [6.0, 0.0]])
    frame = _state(Perception(range=3.5)).frame(0, pos, np.ones(2, bool), np.full(2, 0.3),
                                                np.zeros(2), 0.3, np.inf)  # fmt: skip
    assert set(frame) == {0}  # 4 - 0.6 = 3.4 m edge to edge: seen; 5.4: not


def test_an_id_switch_swaps_two_near_people_for_good() -> None:
    pos = np.array([[0.0, 0.0], [0.5, 0.0], [5.0, 5.0]])
    s = _state(Perception(switch=1.0))
    f0 = s.frame(0, pos, np.ones(3, bool), np.full(3, 0.3), np.zeros(2), 0.3, np.inf)
    np.testing.assert_array_equal(f0[1], pos[0])  # person 0 reported as 1
    np.testing.assert_array_equal(f0[0], pos[1])
    np.testing.assert_array_equal(f0[2], pos[2])


def test_latency_delays_what_the_planner_sees() -> None:
    pos, present, radius = _walkers(12, 2)
    s = _state(Perception(latency=0.5))  # two steps of 0.25 s
    robot = np.zeros((12, 2))
    for step in range(12):
        hist, index = s.observe(step, pos, present, radius, robot, 0.3, np.inf)
        if step < 2:
            assert hist == []
            continue
        assert list(index) == [0, 1]
        # measured two steps ago, carried forward at the last velocity to now
        want_last = pos[step - 2] + (pos[step - 2] - pos[step - 3]) * 2 if step >= 3 else pos[0]
        np.testing.assert_allclose([h[-1] for h in hist], want_last, atol=1e-12)


def test_the_metrics_use_the_truth() -> None:
    (spec,) = suite_episodes("crowd", 1, 3, perception="noise=0.5,dropout=0.3,latency=0.25")
    res = pa.simulate(spec.scenario, "predictive", seed=spec.seed)
    tr = res.tracks
    r = res.robot
    d = [swept_min_distance(r[k], r[k + 1], tr.positions[k], tr.positions[k + 1]).min()
         for k in range(res.steps)]  # fmt: skip
    assert res.min_distance == pytest.approx(min(d), abs=1e-9)


def test_one_and_two_workers_give_the_same_faults() -> None:
    from probavoid.parallel import SuiteRequest, run_bench_parallel

    req = SuiteRequest.of("crowd", 16, 0, perception="noise=0.1,dropout=0.2,latency=0.2")
    one = run_bench_parallel(req, ["predictive"], {}, workers=1)
    two = run_bench_parallel(req, ["predictive"], {}, workers=2)
    cols = [c for c in one.columns if c != "wall_s"]
    assert one[cols].equals(two[cols])
    assert dataclasses.replace(req.specs()[0].scenario).perception is not None


def test_the_noise_a_tracker_adds_is_taken_out_of_the_moves() -> None:
    from probavoid.planners.sampled import _less_noise

    rng = np.random.default_rng(0)
    sigma = 0.1
    heading = np.cumsum(rng.normal(0, 0.5, 20000))  # a walker who turns: moves of 0.3 m
    true_moves = 0.3 * np.stack([np.cos(heading), np.sin(heading)], axis=1)
    seen = np.cumsum(true_moves, axis=0) + sigma * rng.standard_normal(true_moves.shape)
    moves = np.diff(seen, axis=0)[None]

    def scatter(m: np.ndarray) -> float:
        return float(np.square(m - m.mean(1, keepdims=True)).sum(-1).mean())

    truth = scatter(true_moves[None, 1:])
    assert scatter(moves) == pytest.approx(truth + 4 * sigma**2, rel=0.03)  # 2 positions, 2 axes
    after = _less_noise(moves, sigma)
    assert scatter(after) == pytest.approx(truth, rel=0.03)  # the walker's own scatter
    np.testing.assert_allclose(after.mean(1), moves.mean(1))  # the mean move is kept
    np.testing.assert_array_equal(_less_noise(moves, 0.0), moves)  # no noise: as seen
    assert np.all(_less_noise(moves[:, :3] * 0, 1.0) == 0)  # never beyond the mean


def test_noise_alone_does_not_make_a_walker_an_erratic_mover() -> None:
    rng = np.random.default_rng(3)
    walkers = np.cumsum(np.tile([0.25, 0.0], (40, 12, 1)), axis=1)  # 1 m/s, straight
    noisy = list(walkers + 0.1 * rng.standard_normal(walkers.shape))
    heading = rng.uniform(0, 6.3, (40, 1)) + np.cumsum(rng.normal(0, 0.8, (40, 11)), axis=1)
    turning = 0.375 * np.stack([np.cos(heading), np.sin(heading)], axis=-1)  # 1.5 m/s
    erratic = list(np.concatenate([np.zeros((40, 1, 2)), np.cumsum(turning, axis=1)], axis=1))
    p = pa.make_planner("predictive")
    p.reset(pa.EpisodeInfo(dt=0.25, speed=1.0, position_noise=0.1))
    told = p.erratic_movers(noisy + erratic, 0.25)
    p.reset(pa.EpisodeInfo(dt=0.25, speed=1.0))
    untold = p.erratic_movers(noisy + erratic, 0.25)
    assert told[:40].sum() <= 2  # told the tracker's accuracy: noise is not motion
    assert untold[:40].sum() >= 10  # untold, it takes much of the noise for erratic motion
    assert not np.any(told & ~untold)  # knowing the noise only ever takes a flag away
    p.reset(pa.EpisodeInfo(dt=0.25, speed=1.0, position_noise=0.01))
    clear = p.erratic_movers(erratic, 0.25)
    np.testing.assert_array_equal(clear, untold[40:])  # motion far above 1 cm: unchanged
    assert clear.sum() >= 3


def test_run_takes_a_perception_too() -> None:
    base = [sys.executable, "-m", "probavoid.cli", "run", "--pattern", "random", "--planner",
            "predictive", "--seed", "3", "--json"]  # fmt: skip
    import json

    truth = json.loads(subprocess.run(base, capture_output=True, text=True, check=True).stdout)
    run = subprocess.run([*base, "--perception", "noise=0.3,latency=1"], capture_output=True,
                         text=True, check=True)  # fmt: skip
    faulty = json.loads(run.stdout)
    assert truth["path_length"] != faulty["path_length"]  # it planned on something else
    bad = subprocess.run([*base, "--perception", "bad=1"], capture_output=True, text=True)
    assert bad.returncode == 2 and "--perception: unknown 'bad'" in bad.stderr
