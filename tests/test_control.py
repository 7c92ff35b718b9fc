"""The control-loop API: Tracker resampling, ids coming and going, ControlLoopPlanner, the
observation layout shared with the environments, and the example script."""

from __future__ import annotations

import runpy
from pathlib import Path

import numpy as np
import pytest

import probavoid as pa
from probavoid.control import pack_observation, unpack_observation
from probavoid.scenarios import crowd_scenario
from probavoid.sim.engine import MAX_HISTORY, observe_histories

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "control_loop.py"


def walker(t: np.ndarray | float) -> np.ndarray:
    """A pedestrian at constant velocity (0.8, -0.3) m/s from (1, 2)."""
    tt = np.asarray(t, dtype=np.float64)[..., None]
    return np.array([1.0, 2.0]) + tt * np.array([0.8, -0.3])


# --- Tracker -------------------------------------------------------------------------------


def test_observations_every_dt_come_back_unchanged() -> None:
    tr = pa.Tracker(dt=0.1)
    rng = np.random.default_rng(0)
    seen = []
    for n in range(8):
        p = 0.1 * rng.normal(size=2)
        seen.append(p)
        tr.update(0.1 * n, {"a": p})  # 0.1 * n is not exact in binary: times snap
    (h,) = tr.histories()
    np.testing.assert_array_equal(h, np.array(seen))


def test_uneven_intervals_are_resampled_to_the_planners_dt() -> None:
    tr = pa.Tracker(dt=0.25)
    times = np.cumsum(np.random.default_rng(1).uniform(0.05, 0.17, 60))
    for t in times:
        tr.update(t, {7: walker(t)})
    (h,) = tr.histories()
    assert len(h) == MAX_HISTORY
    want = walker(times[-1] - 0.25 * np.arange(MAX_HISTORY - 1, -1, -1))
    np.testing.assert_allclose(h, want, atol=1e-12)  # linear motion: interpolation is exact


def test_history_starts_at_the_first_observation_and_is_capped() -> None:
    tr = pa.Tracker(dt=0.5, max_history=4)
    tr.update(0.0, {"a": walker(0.0)})
    assert len(tr.histories()[0]) == 1
    tr.update(0.7, {"a": walker(0.7)})
    np.testing.assert_allclose(tr.histories()[0], walker(np.array([0.2, 0.7])))
    for t in np.arange(1.0, 6.0, 0.3):
        tr.update(t, {"a": walker(t)})
    assert len(tr.histories()[0]) == 4


def test_ids_appear_disappear_and_a_long_absence_starts_a_new_track() -> None:
    tr = pa.Tracker(dt=0.2, forget_after=0.5, keep_s=0.3)
    tr.update(0.0, {"a": walker(0.0), "b": [5.0, 5.0]})
    tr.update(0.2, {"a": walker(0.2), "b": [5.0, 5.2]})
    tr.update(0.4, {"b": [5.0, 5.4], "c": [0.0, 0.0]})  # a missed, c appears: a is kept
    assert tr.ids == ["a", "b", "c"]
    np.testing.assert_allclose(tr.ages(), [0.2, 0.0, 0.0])
    np.testing.assert_allclose(tr.histories()[0][-1], walker(0.4), atol=1e-12)  # carried on
    tr.update(0.6, {"a": walker(0.6), "b": [5.0, 5.6]})  # a back after 0.4 s: same track
    assert tr.ids == ["a", "b", "c"]  # c unseen for 0.2 s: kept
    ids, hists = tr.snapshot()
    np.testing.assert_allclose(hists[0], walker(np.array([0.0, 0.2, 0.4, 0.6])), atol=1e-12)
    tr.update(0.8, {"b": [5.0, 5.8]})
    assert tr.ids == ["a", "b"]  # c unseen for 0.4 s > keep_s
    tr.update(1.1, {"b": [5.0, 6.1]})
    assert tr.ids == ["b"]
    tr.update(1.4, {"a": walker(1.4), "b": [5.0, 6.4]})  # a gone 0.8 s > 0.5 s: new track
    ids, hists = tr.snapshot()
    assert ids == ["b", "a"] and len(hists[1]) == 1
    assert len(hists[0]) == 8  # b: 1.4 back to 0.0 every 0.2 s
    assert tr.stats.reused_ids == 1 and tr.stats.coasted == 3  # a at 0.4, c at 0.6, a at 0.8


def test_histories_carried_forward_to_the_cycle_time() -> None:
    tr = pa.Tracker(dt=0.25)
    for t in (0.0, 0.25, 0.5):
        tr.update(t, {"a": walker(t)})
    (h,) = tr.histories(t=0.6)
    np.testing.assert_allclose(h, walker(np.array([0.1, 0.35, 0.6])), atol=1e-12)
    (held,) = tr.histories(t=5.0)  # beyond max_extrapolation (= dt): held there
    np.testing.assert_allclose(held[-1], walker(0.75), atol=1e-12)
    with pytest.raises(ValueError, match="before the latest frame"):
        tr.histories(t=0.1)


@pytest.mark.parametrize(
    ("t", "frame", "kind"),
    [
        (0.5, {"a": [0.0, 0.0]}, "out_of_order"),
        (1.0, {"a": [0.0, 0.0]}, "duplicate_frames"),
        (1.0, {"a": [0.1, 0.0]}, "repeated_time"),
        (np.inf, {"a": [0.0, 0.0]}, "bad_time"),
        (np.nan, {}, "bad_time"),
        (2.0, [("a", [0.0, 0.0]), ("a", [1.0, 0.0])], "duplicate_ids"),
        (2.0, {"a": [np.nan, 0.0]}, "non_finite"),
        (2.0, {"a": [0.0, np.inf], "b": [1.0, 1.0]}, "non_finite"),
        (1.1, {"a": [3.0, 0.0]}, "jumps"),
    ],
)
def test_what_a_stream_may_send_is_dropped_or_repaired_and_counted(
    t: float, frame: object, kind: str
) -> None:
    tr = pa.Tracker(dt=0.25)
    tr.update(1.0, {"a": [0.0, 0.0]})
    before = tr.stats.as_dict()
    tr.update(t, frame)  # type: ignore[arg-type]
    after = tr.stats.as_dict()
    assert after[kind] == before[kind] + 1
    assert np.isfinite(np.concatenate([np.zeros((0, 2)), *tr.histories()])).all()
    if kind == "jumps":  # a new track: one position, not a 3 m step in 0.1 s
        assert len(tr.histories()[0]) == 1


@pytest.mark.parametrize(
    ("frame", "match"),
    [
        ({"a": [0.0, 0.0, 0.0]}, r"observations\['a'\]: expected \(x, y\)"),
        ({"a": "here"}, r"observations\['a'\]"),
        ([("a",)], "pairs"),
        (42, "expected"),
    ],
)
def test_a_frame_no_stream_could_mean_is_a_value_error(frame: object, match: str) -> None:
    tr = pa.Tracker(dt=0.25)
    with pytest.raises(ValueError, match=match):
        tr.update(1.0, frame)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="dt"):
        pa.Tracker(dt=None)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="keep_s"):
        pa.Tracker(dt=0.25, keep_s=2.0)


# --- ControlLoopPlanner --------------------------------------------------------------------


def test_a_loop_at_the_planners_rate_reproduces_simulate() -> None:
    scenario = crowd_scenario()
    for seed in range(3):
        want = pa.simulate(scenario, "paper", seed=seed)
        tracks = want.tracks
        tr = pa.Tracker(dt=scenario.dt)
        loop = pa.ControlLoopPlanner("paper", dt=scenario.dt, speed=scenario.robot_speed)
        x = scenario.start.copy()
        for i in range(want.steps):
            tr.update(i * scenario.dt, {j: tracks.positions[i, j]
                                        for j in np.flatnonzero(tracks.present[i])})
            hist, _ = observe_histories(tracks, i)
            for got, h in zip(tr.histories(), hist, strict=True):
                np.testing.assert_array_equal(got, h)
            x = x + loop.plan(x, scenario.goal, tr) * scenario.dt
            np.testing.assert_allclose(x, want.robot[i + 1], rtol=0, atol=1e-12)


def test_velocity_is_at_most_the_speed_and_stateful_peers_get_the_robot_velocity() -> None:
    tr = pa.Tracker(dt=0.25)
    tr.update(0.0, {"h": [0.0, 1.5]})
    tr.update(0.25, {"h": [0.0, 1.25]})
    for name in ("straight", "paper", "apf", "orca"):
        loop = pa.ControlLoopPlanner(name, dt=0.25, speed=1.0)
        v1 = loop.plan([0.0, -1.0, 0.0, 1.0], [0.0, 4.0], tr)
        v2 = loop.plan([0.0, -1.0, 0.0, 1.0], [0.0, 4.0], tr)
        assert np.hypot(*v1) <= 1.0 + 1e-12
        np.testing.assert_array_equal(v1, v2)  # same state, same command: no drift
    orca = pa.ControlLoopPlanner("orca", dt=0.25, speed=1.0)
    moving = orca.plan([0.0, -1.0, 0.0, 1.0], [0.0, 4.0], tr)
    still = orca.plan([0.0, -1.0, 0.0, 0.0], [0.0, 4.0], tr)
    assert not np.array_equal(moving, still)  # ORCA used the robot's velocity
    with pytest.raises(ValueError, match="robot_state"):
        orca.plan([0.0, 1.0, 2.0], [0.0, 4.0], tr)
    with pytest.raises(ValueError, match="tracker: resamples"):
        orca.plan([0.0, 0.0], [0.0, 4.0], pa.Tracker(dt=0.1))


# --- the observation layout ----------------------------------------------------------------


def test_packed_observation_reads_back_to_the_planners_input() -> None:
    rng = np.random.default_rng(3)
    histories = [rng.normal(size=(n, 2)) for n in (1, 4, 20, 25)]
    obs = pack_observation([1.0, 2.0], [0.1, 0.2], [5.0, 5.0], histories, [0.3, 0.2, 0.3, 0.1],
                           (1.5, 0.25, 1.0, 0.3, 0.3), max_obstacles=6)
    o = unpack_observation(obs)
    assert len(o.histories) == 4
    for got, h in zip(o.histories, histories, strict=True):
        np.testing.assert_array_equal(got, h[-MAX_HISTORY:])
    np.testing.assert_array_equal(obs["obstacle_radius"], [0.3, 0.2, 0.3, 0.1, 0.0, 0.0])
    assert (o.time_s, o.info.dt, o.info.speed) == (1.5, 0.25, 1.0)
    np.testing.assert_array_equal(o.x, [1.0, 2.0])
    np.testing.assert_array_equal(o.velocity, [0.1, 0.2])


# --- the example ---------------------------------------------------------------------------


def test_the_control_loop_example_reaches_the_goal_and_reports_planning_time(
    capsys: pytest.CaptureFixture[str],
) -> None:
    main = runpy.run_path(str(EXAMPLE))["main"]
    assert main(["--seed", "1"]) == 0
    printed = capsys.readouterr().out
    assert "goal reached" in printed and "per-cycle planning time" in printed


# --- ControlLoopPlanner with a robot model -------------------------------------------------


def test_with_a_unicycle_the_loop_gives_admissible_commands_and_drives_it_to_the_goal() -> None:
    from probavoid.robot import make_robot_model, robot_state

    model = make_robot_model("unicycle", v_max=1.0, w_max=1.0)
    dt, cycle, goal = 0.25, 0.02, np.array([3.0, 4.0])
    tr = pa.Tracker(dt=dt)
    tr.update(0.0, {})  # an empty scene
    for name in ("straight", "paper"):  # through the tracking law
        loop = pa.ControlLoopPlanner(name, dt=dt, speed=1.0, robot_model=model)
        state = robot_state([0.0, 0.0], theta=-np.pi / 2)  # facing away from the goal
        turned = False
        for n in range(2000):
            if np.hypot(*(goal - state[:2])) <= 0.05:
                break
            u = loop.plan(state, goal, tr, n * cycle)
            assert u.shape == (2,) and model.admissible(state, u, dt), (name, u)
            turned |= abs(u[1]) == 1.0  # at the turn limit: the law asked for more
            state = model.step(state, u, cycle)  # the exact arc over one cycle
        else:
            raise AssertionError(f"{name}: the unicycle did not reach the goal")
        assert turned and n * cycle < 8.0, name


def test_a_three_element_state_takes_v_omega_from_the_last_command() -> None:
    from probavoid.robot import make_robot_model

    model = make_robot_model("unicycle", v_max=1.0, w_max=1.0, a_max=0.4)
    tr = pa.Tracker(dt=0.25)
    tr.update(0.0, {})
    loop = pa.ControlLoopPlanner("straight", dt=0.25, speed=1.0, robot_model=model)
    pose = np.array([0.0, 0.0, np.pi / 2])
    first = loop.plan(pose, [0.0, 5.0], tr)
    assert first[0] == pytest.approx(0.4 * 0.25)  # from rest, one step of acceleration
    second = loop.plan(pose, [0.0, 5.0], tr)
    assert second[0] == pytest.approx(2 * 0.4 * 0.25)  # relative to the first command
    loop.reset()
    np.testing.assert_array_equal(loop.plan(pose, [0.0, 5.0], tr), first)
    with pytest.raises(ValueError, match=r"robot_state: expected shape \(3,\) or \(5,\)"):
        loop.plan([0.0, 0.0], [0.0, 5.0], tr)


def test_a_unicycle_loop_at_the_planners_rate_reproduces_simulate() -> None:
    import dataclasses

    from probavoid.robot import make_robot_model

    model = make_robot_model("unicycle", v_max=1.0, w_max=np.radians(60.0))
    scenario = dataclasses.replace(crowd_scenario(), robot_model=model)
    # (orca and social-force are given the robot's velocity along its heading, the
    # simulator's the chord of its last step: not the same numbers on an arc.)
    for planner in ("paper", "apf"):
        for seed in range(2):
            want = pa.simulate(scenario, planner, seed=seed)
            assert want.states is not None
            tracks = want.tracks
            tr = pa.Tracker(dt=scenario.dt)
            loop = pa.ControlLoopPlanner(planner, dt=scenario.dt, speed=scenario.robot_speed,
                                         robot_model=model)
            state = want.states[0]
            for i in range(want.steps):
                tr.update(i * scenario.dt, {j: tracks.positions[i, j]
                                            for j in np.flatnonzero(tracks.present[i])})
                u = loop.plan(state, scenario.goal, tr)
                np.testing.assert_allclose(u, want.commands[i], rtol=0, atol=1e-9)
                state = model.step(state, u, scenario.dt)
                np.testing.assert_allclose(state, want.states[i + 1], rtol=0, atol=1e-9)


def test_the_control_loop_example_drives_a_unicycle_to_the_goal(
    capsys: pytest.CaptureFixture[str],
) -> None:
    main = runpy.run_path(str(EXAMPLE))["main"]
    assert main(["--seed", "1", "--kinematics", "unicycle"]) == 0
    printed = capsys.readouterr().out
    assert "unicycle robot" in printed and "goal reached" in printed


def test_a_planner_with_memory_is_asked_again_when_there_is_something_new() -> None:
    tr = pa.Tracker(dt=0.25)
    loop = pa.ControlLoopPlanner("predictive", dt=0.25, speed=1.0)
    assert loop.once_per_dt and not pa.ControlLoopPlanner("paper", dt=0.25, speed=1.0).once_per_dt
    commands = []
    for k in range(50):  # one second at 50 Hz; a frame every 0.1 s for the first half
        t = k * 0.02
        if k % 5 == 0 and t < 0.5:
            tr.update(t, {"p": [2.0 - t, 1.0]})
        commands.append(loop.plan([0.0, 0.0], [5.0, 0.0], tr, t))
    # at each of the 5 frames (0 to 0.4 s), then every 0.25 s of the loop's clock
    assert loop.planner.steps == 5 + 2  # at 0.66 and 0.92 s
    np.testing.assert_array_equal(commands[1], commands[0])  # held between
    moved = loop.plan([0.0, 0.0], [0.0, 5.0], tr, 0.99)  # a new goal: planned at once
    assert loop.planner.steps == 8 and not np.array_equal(moved, commands[-1])
