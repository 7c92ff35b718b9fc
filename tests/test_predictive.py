"""The predictive planner: bounded field, look-ahead, sizes, the hand-off, stuck reported."""

from __future__ import annotations

import math

import numpy as np
import pytest
from crowds import NumpyUnicycle, random_histories, random_state
from hypothesis import given, settings
from hypothesis import strategies as st

import probavoid as pa
from probavoid.planners.base import EpisodeInfo
from probavoid.planners.predictive import (
    PredictivePlanner,
    bounded_repulsion,
    inflated_shape,
    radial_clearance,
)
from probavoid.sim.scenario import ObstacleTracks, Scenario


def scenario_with(positions: np.ndarray, goal=(10.0, 0.0), steps: int = 60) -> Scenario:
    """Robot from the origin to ``goal`` at 0.5 m/s, dt = 1, obstacles on given tracks."""
    pos = np.asarray(positions, dtype=float)
    tracks = ObstacleTracks(pos, np.ones(pos.shape[:2], bool), np.full(pos.shape[1], 0.3))
    return Scenario(
        name="test", start=np.zeros(2), goal=np.array(goal), obstacles=lambda seed: tracks,
        robot_radius=0.3, robot_speed=0.5, dt=1.0, max_steps=steps,
    )


def test_inflated_shape_is_exact_for_circles() -> None:
    q = inflated_shape(np.eye(2) * 0.25, k=2.0, radius=0.6)  # radius 1.0 + 0.6
    np.testing.assert_allclose(q, np.eye(2) * 1.6**2, atol=1e-7)


def test_inflated_shape_contains_the_minkowski_sum_of_a_segment() -> None:
    cov = np.array([[1.0, 0.0], [0.0, 0.0]])  # k = 1: segment of half-length 1
    q_inv = np.linalg.inv(inflated_shape(cov, 1.0, 0.5))
    ang = np.linspace(0, 2 * np.pi, 64)
    for x0 in np.linspace(-1, 1, 9):  # the stadium's boundary
        pts = np.stack([x0 + 0.5 * np.cos(ang), 0.5 * np.sin(ang)], -1)
        m2 = np.einsum("ni,ij,nj->n", pts, q_inv, pts)
        assert np.all(m2 <= 1.0 + 1e-9)


def test_radial_clearance_of_a_circle() -> None:
    q_inv = np.eye(2) / 4.0  # circle of radius 2
    d, m = radial_clearance(np.array([[3.0, 0.0], [0.0, 1.0], [0.0, 0.0]]), q_inv)
    np.testing.assert_allclose(d, [1.0, -1.0, -2.0])
    np.testing.assert_allclose(m, [1.5, 0.5, 0.0])


def test_repulsion_is_bounded_and_finite() -> None:
    d = np.array([-10.0, -0.1, 0.0, 0.2, 0.5, 3.0, 1e9])
    phi = bounded_repulsion(d, influence=0.5, radius=0.6)
    assert np.all(np.isfinite(phi)) and phi.min() >= 0.0 and phi.max() <= 2.0
    assert phi[-2] == 0.0 and phi[2] == 1.0
    unbounded = bounded_repulsion(d, influence=0.5, radius=0.6, bounded=False)
    assert np.all(np.isfinite(unbounded)) and unbounded.max() > 100


def planner(**kw: object) -> PredictivePlanner:
    p = pa.make_planner("predictive", **kw)
    assert isinstance(p, PredictivePlanner)
    p.reset(EpisodeInfo(dt=1.0, speed=0.5, robot_radius=0.3, obstacle_radius=0.3))
    return p


@pytest.mark.parametrize(
    "histories",
    [
        [],
        [np.zeros((1, 2))],  # seen once, on the robot
        [np.zeros((6, 2))],  # standing exactly on the robot
        [np.array([[1.0, 0.0], [0.5, 0.0], [0.0, 0.0]])],  # arriving onto the robot
        [np.full((5, 2), 1e-9)] * 3,
        list(np.random.default_rng(0).normal(size=(50, 7, 2)).cumsum(axis=1)),  # a crowd
    ],
)
def test_step_is_finite_and_never_longer_than_v_dt(histories: list[np.ndarray]) -> None:
    p = planner()
    x = np.zeros(2)
    for _ in range(3):
        nxt = p.plan(x, np.array([5.0, 0.0]), histories)
        assert nxt.shape == (2,) and np.all(np.isfinite(nxt))
        assert np.hypot(*(nxt - x)) <= 0.5 + 1e-12
        x = nxt


def test_every_ablation_switch_plans_finitely() -> None:
    hist = [np.array([[3.0, 1.0], [2.5, 0.8], [2.0, 0.6]])]
    for flag in ("inflate", "lookahead", "time_weight", "calibrated", "bounded", "handoff",
                 "speed_modulation", "safety", "reach_cap", "adaptive", "pass_behind"):
        nxt = planner(**{flag: False}).plan(np.zeros(2), np.array([5.0, 0.0]), hist)
        assert np.all(np.isfinite(nxt))


def test_waits_for_a_crossing_obstacle_instead_of_detouring() -> None:
    # An obstacle crosses the robot's line at x = 3 when the robot would be there.
    t = np.arange(61.0)
    obs = np.stack([np.full_like(t, 3.0), -3.0 + 0.5 * t], -1)[:, None, :]
    res = pa.simulate(scenario_with(obs), planner(), seed=0)
    assert res.status == "success"
    assert res.min_clearance > 0
    assert res.path_length < 1.1 * 10.0


def test_symmetric_head_on_encounter_is_passed() -> None:
    t = np.arange(61.0)
    obs = np.stack([10.0 - 0.5 * t, np.zeros_like(t)], -1)[:, None, :]  # exactly head-on
    res = pa.simulate(scenario_with(obs, goal=(10.0, 0.0)), planner(), seed=0)
    assert res.status == "success" and res.min_clearance > 0


def test_obstacle_between_robot_and_goal_is_walked_around() -> None:
    obs = np.tile(np.array([[5.0, 0.0]]), (61, 1, 1))  # static, on the straight line
    res = pa.simulate(scenario_with(obs), planner(), seed=0)
    assert res.status == "success" and res.min_clearance > 0


def test_unreachable_goal_is_reported_stuck() -> None:
    # The goal sits inside a standing obstacle: no way in, and no touching it either; the
    # no-progress watchdog ends the episode.
    obs = np.tile(np.array([[6.0, 0.0]]), (61, 1, 1))
    res = pa.simulate(scenario_with(obs, goal=(6.0, 0.1)), planner(), seed=0)
    assert res.status == "stuck"
    assert res.min_clearance > 0


def test_many_obstacles_do_not_freeze_the_robot_in_a_free_corridor() -> None:
    # Twenty standing obstacles in two walls beside a 2 m wide corridor: the forces of
    # eq (19) would cancel; the robot must still drive through.
    xs = np.linspace(1.0, 9.0, 10)
    walls = np.concatenate([np.stack([xs, np.full(10, 1.2)], -1),
                            np.stack([xs, np.full(10, -1.2)], -1)])
    res = pa.simulate(scenario_with(np.tile(walls, (61, 1, 1))), planner(), seed=0)
    assert res.status == "success" and res.min_clearance > 0
    assert res.path_length < 1.15 * 10.0


def test_paper_linear_pattern_is_avoided_with_a_short_path() -> None:
    res = pa.simulate(pa.paper_scenario("linear"), "predictive", seed=0)
    assert res.status == "success" and res.min_clearance > 0
    assert res.path_length <= 1.15 * np.hypot(10, 10)


def test_bad_parameters_are_named() -> None:
    with pytest.raises(ValueError, match="speeds"):
        pa.make_planner("predictive", speeds="0,2")
    with pytest.raises(ValueError, match="headings"):
        pa.make_planner("predictive", headings=2)
    with pytest.raises(ValueError, match="horizon_m"):
        pa.make_planner("predictive", horizon_m=-1)
    with pytest.raises(ValueError, match="drift_window"):
        pa.make_planner("predictive", drift_window=1)


def test_a_far_hold_gives_a_second_candidate_set() -> None:
    p = PredictivePlanner(far_hold_m="3", speeds=(1.0,))
    p.reset(EpisodeInfo())
    p._room = p._has_room(np.zeros(2), [])  # no obstacle: room everywhere
    cand = p.candidates(np.zeros(2), np.array([10.0, 0.0]), 0.5)
    # 24 directions per hold (1 m, then 3 m), then standing still.
    assert cand.shape == (2 * 24 + 1, 2)
    # Rolled out 6 steps: the long hold keeps a sideways step for 6 steps (3 m), the
    # short one for 2 (1 m) and then turns to the goal.
    side = np.flatnonzero(np.isclose(cand[:, 1], 0.5) & np.isclose(cand[:, 0], 0.0, atol=1e-12))
    path = p.rollout(np.zeros(2), np.array([10.0, 0.0]), cand, np.arange(1.0, 7.0), 1.0)
    assert np.allclose(path[side[1], -1], [0.0, 3.0])
    assert np.allclose(path[side[0], 1], [0.0, 1.0])
    towards = (np.array([10.0, 0.0]) - [0.0, 1.0]) / np.sqrt(101.0)
    assert np.allclose(path[side[0], -1], np.array([0.0, 1.0]) + 2.0 * towards)
    with pytest.raises(ValueError, match="hold_m"):
        PredictivePlanner(hold_m=-2.0)


def _planned_holds(obstacle: list[float], **params: object) -> set[float]:
    p = PredictivePlanner(speeds=(1.0,), **params)  # type: ignore[arg-type]
    p.reset(EpisodeInfo())
    still = np.tile(np.asarray(obstacle, dtype=float), (5, 1))
    p.plan(np.zeros(2), np.array([10.0, 0.0]), [still], 1.0)
    assert p._cand_hold is not None
    return set(np.round(p._cand_hold, 6).tolist())


def test_far_holds_join_the_candidates_only_while_every_obstacle_is_far() -> None:
    # Default far_hold_m (2, 3 m) beyond far_m = 4 m: an obstacle 4.5 m away leaves room,
    # one 3.5 m away does not (centre distances).
    assert _planned_holds([0.0, 4.5]) == {1.0, 2.0, 3.0}
    assert _planned_holds([0.0, 3.5]) == {1.0}
    assert _planned_holds([0.0, 4.5], far_hold_m="") == {1.0}
    assert _planned_holds([0.0, 4.5], far_m=5.0) == {1.0}
    with pytest.raises(ValueError, match="far_hold_m"):
        PredictivePlanner(far_hold_m="2,x")


@pytest.mark.parametrize("seed", [86, 236, 364])
def test_far_holds_turn_a_crossing_collision_into_a_success(seed: int) -> None:
    # Dev seeds of `multi`: with short holds only, the robot keeps to the diagonal and is
    # caught where the three obstacles meet; committing to a way round while they are
    # still far avoids them. Measured on the field alone (the hand-off of erratic movers
    # to the sampled MPC off), as the holds were developed.
    scenario = pa.paper_scenario("multi")
    field = {"handoff": False}
    assert (
        pa.simulate(scenario, "predictive", seed=seed, far_hold_m="", **field).status
        == "collision"
    )
    res = pa.simulate(scenario, "predictive", seed=seed, **field)
    assert res.status == "success" and res.min_clearance > 0


@pytest.mark.parametrize("seed", [26, 239])
def test_not_losing_ground_turns_a_retreat_into_a_success(seed: int) -> None:
    # Three erratic obstacles converge at the crossing (dev seeds of `multi`): backing away
    # from them runs out the 10 s progress clock; giving way by at most ground_m does not.
    # Measured with the short holds only (far_hold_m off) and the field alone (handoff
    # off), as the term was developed.
    scenario = pa.paper_scenario("multi")
    short = {"far_hold_m": "", "handoff": False}
    assert (
        pa.simulate(scenario, "predictive", seed=seed, ground_weight=0.0, **short).status
        == "stuck"
    )
    res = pa.simulate(scenario, "predictive", seed=seed, **short)
    assert res.status == "success" and res.min_clearance > 0


def test_first_step_check_by_hand() -> None:
    # A still obstacle 1 m ahead on the way to the goal (reach disc: its centre, radius 0);
    # the check demands both radii plus safe_margin, 0.3 + 0.3 + 0.05 = 0.65 m.
    p = PredictivePlanner()
    p.reset(EpisodeInfo(dt=1.0, speed=0.5, robot_radius=0.3, obstacle_radius=0.3))
    still = [np.tile([1.0, 0.0], (4, 1))]
    x, goal = np.zeros(2), np.array([5.0, 0.0])
    cand = p.candidates(x, goal, 0.5)
    _, shortfall = p._repulsion(x, goal, cand, still, 1.0)
    _, _, disc_c, disc_r = p._reach(still, 1.0)
    assert disc_c == pytest.approx(np.zeros((1, 2)))
    assert disc_r == pytest.approx([0.0])
    # The full step at the goal ends 0.5 m from it: short by 0.15 of 0.65.
    assert cand[0] == pytest.approx([0.5, 0.0])
    assert shortfall[0] == pytest.approx(0.15 / 0.65)
    # The full step away (the opposite heading) and standing still are safe.
    away = p.headings // 2
    assert cand[away] == pytest.approx([-0.5, 0.0])
    assert shortfall[away] == 0.0
    assert shortfall[np.flatnonzero(np.all(cand == 0.0, axis=1))] == pytest.approx([0.0])


# --- the hand-off of erratic movers to the sampled MPC -------------------------------------

PED = EpisodeInfo(speed=1.0, dt=0.4, robot_radius=0.2, obstacle_radius=0.1)


def _walk(start: list[float], moves: list[list[float]]) -> np.ndarray:
    return np.cumsum(np.r_[[start], moves], axis=0)


def test_erratic_movers_by_hand() -> None:
    p = PredictivePlanner()
    # moving 0.5 m a step along +y, then turning by +-60 deg around it: independent moves
    # (the mean of the moves before predicts each better than the last one), mean speed
    # well above 0.3 m/s, turns beyond 45 deg
    turns = np.radians([60, -60, 60, -60, 0, 60, -60, 0])
    zig = _walk([3.0, -3.0], [[-0.5 * np.sin(a), 0.5 * np.cos(a)] for a in turns])
    straight = _walk([3.0, -3.0], [[0.0, 0.5]] * 8)
    still = _walk([3.0, 1.0], [[0.02, 0.0], [-0.02, 0.0]] * 4)  # jitter on the spot
    gentle = _walk([3.0, -3.0], [[-0.5 * np.sin(a), 0.5 * np.cos(a)] for a in turns / 2])
    assert p.erratic(np.stack([zig, still, gentle])).all()
    assert not p.erratic(straight[None])[0]
    movers = p.erratic_movers([zig, straight, still, gentle, zig[:3]], 1.0)
    # zig: yes; straight: eq (1) predicts it; still: too slow (mean move 0); gentle: its
    # turns are 30 deg; seen three times: too few sightings to tell
    assert movers.tolist() == [True, False, False, False, False]
    assert PredictivePlanner(handoff_deg=25.0).erratic_movers([gentle], 1.0)[0]
    # its mean move is 0.31 m a step: 0.31 m/s at dt = 1 s (a mover), 0.16 m/s at 2 s
    assert not PredictivePlanner(handoff_speed=0.3).erratic_movers([zig], 2.0)[0]


def test_hand_off_takes_the_sampled_step_for_an_erratic_mover_only() -> None:
    from probavoid.planners.sampled import SampledPlanner

    x, goal = np.zeros(2), np.array([8.0, 0.0])
    smooth = _walk([3.0, -3.0], [[0.0, 0.5]] * 7)
    rng = np.random.default_rng(1)
    angles = rng.uniform(-np.pi / 3, np.pi / 3, 9) + np.pi / 2  # +-60 deg around +y
    zig = _walk([3.0, -2.0], [[0.4 * np.cos(a), 0.4 * np.sin(a)] for a in angles])
    on, field, mpc = PredictivePlanner(), PredictivePlanner(handoff=False), SampledPlanner()
    for p in (on, field, mpc):
        p.reset(PED)
    assert on.erratic_movers([zig], PED.dt)[0] and not on.erratic_movers([smooth], 0.4)[0]
    np.testing.assert_array_equal(on.plan(x, goal, [smooth]), field.plan(x, goal, [smooth]))
    assert on.mode == "field"
    on.reset(PED)
    np.testing.assert_array_equal(on.plan(x, goal, [zig]), mpc.plan(x, goal, [zig]))
    assert on.mode == "mpc" and on.mpc_steps == 1
    assert not np.array_equal(on.plan(x, goal, [smooth]), x)  # finite, moving


def test_an_erratic_mover_stays_one_while_tracked(monkeypatch: pytest.MonkeyPatch) -> None:
    p = PredictivePlanner()
    p.reset(PED)
    track = _walk([3.0, -3.0], [[0.0, 0.5]] * 9)
    flags = iter([[True], [False], [False]])
    monkeypatch.setattr(p, "_erratic_movers", lambda *packed_dt: np.array(next(flags)))
    assert p._hand_off([track[:8]], 0.4)  # erratic now
    assert p._hand_off([track[:9]], 0.4)  # the same obstacle one sighting on: still
    p.reset(PED)  # a new episode forgets it
    assert not p._hand_off([track[:10]], 0.4)


@pytest.mark.parametrize(("pattern", "seed"), [("multi", 552), ("multi", 189), ("random", 1150)])
def test_the_hand_off_turns_a_failure_of_the_field_into_a_success(pattern: str, seed: int) -> None:
    # Development seeds: the field alone collides (552, 1150) or runs out the 10 s progress
    # clock (189) among erratic obstacles; the sampled MPC gets through.
    scenario = pa.paper_scenario(pattern)
    assert pa.simulate(scenario, "predictive", seed=seed, handoff=False).status != "success"
    res = pa.simulate(scenario, "predictive", seed=seed)
    assert res.status == "success" and res.min_clearance > 0


def test_bad_hand_off_parameters_are_named() -> None:
    with pytest.raises(ValueError, match="handoff_deg"):
        PredictivePlanner(handoff_deg=200.0)
    with pytest.raises(ValueError, match="handoff_speed"):
        PredictivePlanner(handoff_speed=-1.0)
    with pytest.raises(ValueError, match="handoff"):
        PredictivePlanner(handoff="yes")  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "name",
    ["end_weight", "recovery_weight", "urgency_s", "mpc_lam", "velocity_window", "escape_deg"],
)
def test_dials_measured_not_to_help_are_gone(name: str) -> None:
    with pytest.raises(ValueError, match=f"unknown parameter {name!r}"):
        pa.make_planner("predictive", **{name: 1})


def test_late_in_the_watchdog_the_mpc_takes_the_step() -> None:
    from probavoid.planners.sampled import SampledPlanner

    info = EpisodeInfo()  # dt 1 s, 0.5 m/s: the watchdog allows 10 steps, the MPC plans 8
    x, goal = np.zeros(2), np.array([10.0, 0.0])
    # smooth (no erratic mover), crossing the robot's way 2 m ahead: the field passes
    # behind it, stepping aside; the MPC, told the deadline, makes progress
    walker = _walk([2.0, -5.5], [[0.0, 0.5]] * 7)

    def at_step(p: SampledPlanner, step: int, best_step: int) -> SampledPlanner:
        p._step, p._best, p._best_step = step, 10.0, best_step
        return p

    mpc = at_step(SampledPlanner(), 12, 10)
    # best distance 10 m reached at step 10: after this step 10 + 10 - 12 = 8 steps left
    assert mpc.steps_left(x, goal, 1.0) == 8 and mpc.deadline_near(x, goal, 1.0)
    assert not at_step(SampledPlanner(), 11, 10).deadline_near(x, goal, 1.0)  # 9 left
    assert at_step(SampledPlanner(), 12, 10).steps_left(x + [0.2, 0.0], goal, 1.0) == 10
    steps = {}
    for late, expect in ((True, "mpc"), (False, "field")):
        p = PredictivePlanner(handoff_late=late)
        p.reset(info)
        assert p._mpc is not None
        at_step(p._mpc, 12, 10)
        field = PredictivePlanner(handoff=False)
        field.reset(info)
        ref = SampledPlanner()
        ref.reset(info)
        ref = at_step(ref, 12, 10) if expect == "mpc" else field  # type: ignore[assignment]
        steps[expect] = p.plan(x, goal, [walker])
        np.testing.assert_array_equal(steps[expect], ref.plan(x, goal, [walker]))
        assert (p.mode, p.mpc_steps, p.steps) == (expect, int(expect == "mpc"), 1)
        p.reset(info)
        assert (p.mode, p.mpc_steps, p.steps) == ("field", 0, 0)
    assert not np.allclose(steps["mpc"], steps["field"])  # the two planners differ here


# --- a robot model and walls ------------------------------------------------------------


def _hallway(start, goal, model, heading=math.pi / 2, humans=None) -> Scenario:
    """SICNav's hallway and door (walls x = +-1, a 1 m door across y = 0) at 0.95 m/s,
    ``dt = 0.25``; no people but a far, standing one unless ``humans`` tracks are given."""
    from probavoid.world import doorway_map

    pos = np.full((81, 1, 2), 50.0) if humans is None else np.asarray(humans, dtype=float)
    tracks = ObstacleTracks(pos, np.ones(pos.shape[:2], bool), np.full(pos.shape[1], 0.3))
    return Scenario(
        name="hallway", start=np.array(start), goal=np.array(goal), obstacles=lambda s: tracks,
        robot_radius=0.25, robot_speed=0.95, dt=0.25, max_steps=80, goal_tolerance=0.25,
        static=doorway_map(), robot_model=model, robot_heading=heading,
    )


def _unicycle():
    from probavoid.robot import make_robot_model

    return make_robot_model("unicycle", v_max=0.95, w_max=math.radians(60))


@pytest.mark.parametrize("kinematics", ["holonomic", "unicycle", "diff-drive", "crowdnav-unicycle"])
def test_every_model_walks_through_the_door_without_touching_a_wall(kinematics: str) -> None:
    from probavoid.robot import make_robot_model

    limits = {"unicycle": {"v_max": 0.95, "w_max": math.radians(60)},
              "diff-drive": {"v_wheel_max": 0.95, "track_width": 0.5},
              "crowdnav-unicycle": {"v_max": 0.95}}  # fmt: skip
    model = None
    if kinematics != "holonomic":
        model = make_robot_model(kinematics, **limits[kinematics])
    # Off the door's axis: the straight line to the goal grazes the door's edge.
    r = pa.simulate(_hallway((0.45, -1.5), (-0.3, 1.5), model), "predictive")
    assert r.success and not r.wall_collided
    assert r.min_wall_clearance > 0.0


def test_the_first_step_keeps_off_a_wall_the_goal_lies_behind() -> None:
    """Facing the door's wall with the goal beyond it: no command drives into the wall, and
    in an episode the robot never touches it (a goal straight behind a wall is a local
    minimum: the critics keep the robot off walls, they do not plan a way round them)."""
    model = _unicycle()
    sc = _hallway((0.7, -1.0), (0.7, 1.0), model)
    r = pa.simulate(sc, "predictive")
    assert not r.wall_collided and r.min_wall_clearance >= 0.05 - 1e-9
    p = PredictivePlanner()
    p.reset(EpisodeInfo(dt=0.25, speed=0.95, robot_radius=0.25, robot_model=model,
                        static=sc.static))  # fmt: skip
    state = np.array([0.7, -0.31, math.pi / 2, 0.95, 0.0])  # 6 cm from the wall, full speed
    u = p.command(state, np.array([0.7, 1.0]), [np.full((3, 2), 50.0)], 0.25)
    path = model.positions(state, u, 0.25, 8)
    assert float(sc.static.path_clearance(path)) >= float(sc.static.distance(state[:2])) - 1e-9


def test_a_unicycle_facing_away_turns_towards_the_goal_side() -> None:
    """Goal behind and to the right: the first command turns right (clockwise), the way the
    tracking law would take to the goal, and it is one of the model's own commands."""
    model = _unicycle()
    p = PredictivePlanner()
    p.reset(EpisodeInfo(dt=0.25, speed=0.95, robot_radius=0.25, robot_model=model))
    state = np.array([0.0, 0.0, math.pi / 2, 0.0, 0.0])  # facing +y
    goal = np.array([1.0, -3.0])  # behind, to the right
    u = p.command(state, goal, [], 0.25)
    assert u[1] < 0
    cands = p.model_candidates(model, state, goal, 0.25)
    assert np.any(np.all(np.isclose(cands, u), axis=1))


def test_without_a_model_or_walls_command_is_plans_next_position() -> None:
    p = PredictivePlanner()
    p.reset(EpisodeInfo(dt=1.0, speed=0.5))
    hist = [np.array([[4.0, 1.0], [3.6, 0.8]])]
    x, g = np.zeros(2), np.array([10.0, 0.0])
    q = PredictivePlanner()
    q.reset(EpisodeInfo(dt=1.0, speed=0.5))
    np.testing.assert_array_equal(p.command(np.zeros(5), g, hist), q.plan(x, g, hist))


def _numpy_region_repulsion(p, path, hs, pos, vel, cov, dt, done):
    """The region repulsion in numpy (as it was before it was compiled): the reference."""
    from probavoid.planners.predictive import _inverse_2x2, inflated_shape

    info = p.info
    radius = (info.robot_radius + info.obstacle_radius if p.inflate else 0.0) + p.margin
    q_inv = _inverse_2x2(inflated_shape(cov, p.k, radius))
    centre = pos[:, None, :] + hs[None, :, None] * vel[:, None, :]
    rel = path[:, None, :, :] - centre[None]
    if p.pass_behind and p.ahead_m > 0:
        span = p.ahead_m / (info.speed * dt)
        v2 = np.square(vel).sum(-1)
        s_along = np.clip(np.einsum("cnhi,ni->cnh", rel, vel)
                          / np.where(v2 > 0, v2, 1.0)[None, :, None], 0.0, span)
        rel = rel - s_along[..., None] * vel[None, :, None, :]
    clear, _ = radial_clearance(rel, q_inv[None])
    phi = bounded_repulsion(clear, p.influence, radius, p.bounded)
    if p.time_weight:
        phi = phi * p._weights(hs, dt)
    if done is not None:
        phi = np.where(done[:, None, :], 0.0, phi)
    return phi.max(axis=-1).sum(axis=-1)


@settings(max_examples=120, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), c=st.integers(1, 30), n=st.integers(1, 12),
       h=st.integers(1, 8), options=st.sampled_from([{}, {"bounded": False},
                                                      {"pass_behind": False},
                                                      {"time_weight": False}]),
       masked=st.booleans())
def test_compiled_region_repulsion_is_numpys(seed, c, n, h, options, masked):
    """The compiled repulsion gives the numpy formula's numbers exactly: inside, on and
    outside the regions, standing and moving obstacles, robots on a region's centre."""
    rng = np.random.default_rng(seed)
    p = PredictivePlanner(**options)
    p.reset(EpisodeInfo(dt=0.25, speed=1.0, robot_radius=0.3, obstacle_radius=0.3))
    pos = rng.uniform(-3, 3, (n, 2))
    vel = rng.normal(size=(n, 2)) * rng.choice([0.0, 0.1], size=(n, 1))
    a = rng.normal(size=(n, h, 2, 2)) * 0.3
    cov = a @ np.swapaxes(a, -1, -2) + 1e-4 * np.eye(2)
    hs = np.arange(1, h + 1, dtype=np.float64)
    path = rng.uniform(-3, 3, (c, h, 2))
    path[0, 0] = pos[0] + vel[0]  # on a centre
    done = rng.random((c, h)) < 0.2 if masked else None
    got = p._region_repulsion(path, hs, pos, vel, cov, 0.25, done)
    want = _numpy_region_repulsion(p, path, hs, pos, vel, cov, 0.25, done)
    assert np.array_equal(got, want)


def _numpy_erratic_movers(p, histories, dt):
    """The erratic movers in numpy (as before they were compiled): the reference."""
    from probavoid.planners.base import group_histories
    from probavoid.planners.obstacles import looks_independent

    out = np.zeros(len(histories), dtype=bool)
    least = 4 if p.info.position_noise == 0 else max(4, p.drift_window + 1)
    long = np.array([i for i, h in enumerate(histories) if len(h) >= least], dtype=np.intp)
    for idx, stacked in group_histories([histories[i] for i in long]):
        moves = np.diff(stacked[:, -(p.drift_window + 1):], axis=1)
        mean = moves.mean(axis=1)
        ref = np.arctan2(mean[:, 1], mean[:, 0])
        turn = np.arctan2(moves[..., 1], moves[..., 0]) - ref[:, None]
        turn = np.abs((turn + np.pi) % (2 * np.pi) - np.pi).max(axis=1)
        scatter = np.square(moves - mean[:, None]).sum(-1).mean(-1)
        noise2 = 4.0 * p.info.position_noise**2
        out[long[idx]] = (looks_independent(stacked, p.drift_window)
                          & (np.hypot(mean[:, 0], mean[:, 1]) >= p.handoff_speed * dt)
                          & (turn >= math.radians(p.handoff_deg) - 1e-12)
                          & (scatter > 2.0 * noise2))
    return out


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(0, 15), noise=st.sampled_from([0.0, 0.05]),
       jitter=st.sampled_from([0.0, 0.02, 0.3]))
def test_compiled_erratic_movers_are_numpys(seed, n, noise, jitter):
    """The compiled erratic-mover test answers as the numpy one, walker by walker, for
    histories of every length, smooth walkers, erratic ones and standing ones."""
    from probavoid._vecmath import EXACT

    if not EXACT:
        pytest.skip("this numpy's arctan2 is neither SVML's nor the C library's")
    rng = np.random.default_rng(seed)
    p = PredictivePlanner()
    p.reset(EpisodeInfo(dt=0.25, speed=1.0, robot_radius=0.3, obstacle_radius=0.3,
                        position_noise=noise))
    histories = []
    for _ in range(n):
        t = int(rng.integers(1, 25))
        step = rng.normal(size=2) * 0.3 * rng.integers(0, 2)
        moves = step + rng.normal(size=(t, 2)) * jitter
        histories.append(np.cumsum(moves, axis=0) + rng.uniform(-3, 3, 2))
    got = p.erratic_movers(histories, 0.25)
    assert np.array_equal(got, _numpy_erratic_movers(p, histories, 0.25))


@settings(max_examples=120, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), c=st.integers(1, 30), n=st.integers(1, 12),
       s=st.integers(1, 21), need=st.sampled_from([0.0, 0.65]))
def test_compiled_sweep_violation_is_numpys(seed, c, n, s, need):
    """The first-step safety check of a robot model's candidates, compiled, gives the
    numpy formula's numbers exactly (clear, grazing and overlapping reach discs)."""
    from probavoid.planners._field_jit import sweep_violation

    rng = np.random.default_rng(seed)
    sweep = rng.uniform(-2, 2, (c, s + 1, 2))
    pos, disc_c = rng.uniform(-2, 2, (n, 2)), rng.normal(size=(n, 2)) * 0.2
    disc_r = rng.uniform(0, 0.5, n)
    ts = np.arange(s + 1, dtype=np.float64) / s
    rel = sweep[:, None] - (pos[:, None, :] + ts[None, :, None] * disc_c[:, None, :])
    want = PredictivePlanner._violation(np.hypot(rel[..., 0], rel[..., 1]), ts, disc_r, need)
    assert np.array_equal(sweep_violation(sweep, pos, disc_c, ts, disc_r, need), want)


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(0, 12),
       limits=st.sampled_from([{}, {"a_max": 1.0, "alpha_max": 2.0}, {"v_min": -0.5}]),
       options=st.sampled_from([{}, {"handoff": False}, {"far_hold_m": ()}, {"far_m": 0.5},
                                {"ground_weight": 0.0, "smooth": 0.0, "safety": False}]),
       steps=st.integers(1, 4))
def test_a_unicycles_compiled_field_step_is_the_numpy_paths(seed, n, limits, options, steps):
    """The field step for a unicycle, its candidates and costs compiled, against the numpy
    path it replaced (the same planner on a subclass of Unicycle, which takes that path):
    the same commands, bit for bit, and the same memory (previous step, best distance,
    modes), over a few steps of a moving crowd with erratic movers among it."""
    from probavoid._vecmath import EXACT
    from probavoid.robot.models import Unicycle

    rng = np.random.default_rng(seed)
    hists = random_histories(rng, n, 5.0)
    state = random_state(rng)
    goal = rng.uniform(-5, 5, 2)
    planners = []
    for cls in (Unicycle, NumpyUnicycle):
        model = cls(v_max=1.0, w_max=1.0, **limits)
        p = PredictivePlanner(**options)
        p.reset(EpisodeInfo(dt=0.25, speed=1.0, robot_radius=0.3, robot_model=model))
        planners.append((p, model))
    for k in range(steps):
        moved = [h + 0.1 * k for h in hists]
        (fast, m_fast), (slow, _) = planners
        got = fast.command(state, goal, moved, 0.25)
        want = slow.command(state, goal, moved, 0.25)
        if EXACT:
            assert np.array_equal(got, want)
            assert np.array_equal(fast._prev_step, slow._prev_step)
        else:
            np.testing.assert_allclose(got, want, atol=1e-9)
        assert (fast.mode, fast._best, fast.steps) == (slow.mode, slow._best, slow.steps)
        state = np.asarray(m_fast.step(state, got, 0.25))


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 200),
       kind=st.sampled_from(["any", "diagonal", "equal_diagonal", "thin", "tiny_off"]))
def test_the_compiled_largest_eigenvalue_is_lapacks(seed, n, kind):
    """A 2x2 symmetric matrix's larger eigenvalue, compiled, is numpy's eigvalsh's (its
    LAPACK's) bit for bit where the import-time probe says so, else to rounding."""
    from probavoid.planners._field_jit import EIGVALSH_EXACT, largest_eigenvalues

    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n, 2, 2)) * 10.0 ** rng.uniform(-3, 3, (n, 1, 1))
    q = a @ np.swapaxes(a, -1, -2)
    if kind == "diagonal":
        q[:, 0, 1] = q[:, 1, 0] = 0.0
    elif kind == "equal_diagonal":
        q[:, 1, 1] = q[:, 0, 0]
    elif kind == "thin":
        q = q + 1e-9 * np.eye(2)
        q[:, 1, 1] = q[:, 0, 1] ** 2 / q[:, 0, 0] * (1 + 1e-9)
    elif kind == "tiny_off":
        q[:, 0, 1] = q[:, 1, 0] = q[:, 0, 0] * 1e-17
    want = np.linalg.eigvalsh(q).max(axis=-1)
    got = largest_eigenvalues(np.ascontiguousarray(q))
    if EIGVALSH_EXACT:
        assert np.array_equal(got, want)
    else:
        np.testing.assert_allclose(got, want, rtol=1e-12)


@settings(max_examples=120, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 12), h=st.integers(1, 8),
       cap=st.booleans())
def test_compiled_region_shapes_are_numpys(seed, n, h, cap):
    """The regions' inverse shapes, centres and clearance at a centre, compiled from the
    uncapped covariances, are the numpy path's (cap_covariance, inflated_shape,
    _inverse_2x2, eigvalsh) bit for bit."""
    from probavoid.planners._field_jit import EIGVALSH_EXACT, region_shapes
    from probavoid.planners.predictive import _EPS_COV, _inverse_2x2, cap_covariance
    from probavoid.region import MINOR_AXIS_RATIO

    rng = np.random.default_rng(seed)
    pos = rng.uniform(-3, 3, (n, 2))
    vel = rng.normal(size=(n, 2)) * rng.choice([0.0, 0.1], size=(n, 1))
    a = rng.normal(size=(n, h, 2, 2)) * 0.3
    cov = a @ np.swapaxes(a, -1, -2) + rng.choice([0.0, 1e-4], size=(n, h, 1, 1)) * np.eye(2)
    hs = np.arange(1, h + 1, dtype=np.float64)
    top = rng.uniform(0.0, 0.5, n)
    k, radius = 1.5, 0.65
    want_cov = cap_covariance(cov, hs[None, :] * top[:, None] / k) if cap else cov
    want_q = _inverse_2x2(inflated_shape(want_cov, k, radius))
    got_q, centre, at_centre, v2_safe = region_shapes(pos, vel, cov, hs, top, k, cap, radius,
                                                      _EPS_COV, MINOR_AXIS_RATIO)  # fmt: skip
    assert np.array_equal(got_q, want_q)
    assert np.array_equal(centre, pos[:, None, :] + hs[None, :, None] * vel[:, None, :])
    want_at = -np.sqrt(1.0 / np.max(np.linalg.eigvalsh(want_q), axis=-1))
    if EIGVALSH_EXACT:
        assert np.array_equal(at_centre, want_at)
    v2 = np.square(vel).sum(-1)
    assert np.array_equal(v2_safe, np.where(v2 > 0, v2, 1.0))
