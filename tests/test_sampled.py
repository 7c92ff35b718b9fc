"""The ``sampled`` planner (:mod:`probavoid.planners.sampled`): its risk, plans, futures,
first-step check and what it does in an episode."""

from __future__ import annotations

import math

import numpy as np
import pytest
from crowds import NumpyUnicycle, assert_same_mpc_step, random_histories, random_state
from hypothesis import given, settings
from hypothesis import strategies as st

from probavoid.planners import EpisodeInfo, make_planner
from probavoid.planners.sampled import (
    SampledPlanner,
    first_step_clearance,
    plan_risk,
    robot_plans,
)
from probavoid.scenarios.paper import paper_scenario
from probavoid.sim.batch import simulate_batch
from probavoid.sim.collision import swept_min_distance


def test_the_risk_is_the_discounted_share_of_futures_hit_first() -> None:
    plans = np.zeros((1, 4, 2))  # the robot stands at the origin for 3 steps
    futures = np.zeros((2, 4, 1, 2))
    # future 0 passes through the origin in step 2 (from (1, -1) to (-1, 1)), then leaves
    futures[0, :, 0] = [[3.0, -3.0], [1.0, -1.0], [-1.0, 1.0], [-3.0, 3.0]]
    futures[1, :, 0] = [[5.0, 5.0]] * 4  # future 1 stays 7 m away
    risk = plan_risk(plans, futures, 0.6, 0.5)
    assert risk[0] == pytest.approx(0.5 / 2)  # gamma ** (2 - 1), in one future of two


def test_the_risk_matches_the_simulators_swept_distance() -> None:
    rng = np.random.default_rng(3)
    plans = np.cumsum(rng.uniform(-0.5, 0.5, (7, 6, 2)), axis=1)
    futures = rng.uniform(-3.0, 3.0, (9, 1, 3, 2)) + np.cumsum(
        rng.uniform(-0.7, 0.7, (9, 6, 3, 2)), axis=1
    )
    gamma = 0.8
    d = swept_min_distance(
        plans[:, None, :-1, None],
        plans[:, None, 1:, None],
        futures[None, :, :-1],
        futures[None, :, 1:],
    ).min(axis=-1)  # (P, M, H)
    hit = d < 1.0
    first = np.where(hit.any(axis=-1), hit.argmax(axis=-1), -1)
    expected = np.where(first >= 0, gamma ** np.maximum(first, 0), 0.0).mean(axis=1)
    np.testing.assert_allclose(plan_risk(plans, futures, 1.0, gamma), expected, rtol=1e-12)
    assert 0 < expected.min() and expected.max() < 1  # the case tests something


def test_the_plans_hold_a_heading_then_head_for_the_goal() -> None:
    x, goal = np.array([0.0, 0.0]), np.array([3.0, 0.0])
    plans = robot_plans(x, goal, 0.5, 8, 4, (1, 2))
    assert plans.shape == (2 * 4 * 2 + 2 + 1, 9, 2)
    np.testing.assert_allclose(plans[:, 0], 0.0)
    # the last plan: straight at the goal, 0.5 m a step, and it stops on the goal
    np.testing.assert_allclose(plans[-1, :, 0], [0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.0, 3.0])
    # heading 90 deg at full speed held 2 steps: (0, 1), then 0.5 m a step towards the goal
    up = plans[1 * 2 + 1]
    np.testing.assert_allclose(up[1:3], [[0.0, 0.5], [0.0, 1.0]], atol=1e-12)
    step = np.hypot(*np.diff(up[2:4], axis=0).T)
    assert step[0] == pytest.approx(0.5)
    # half speed: the same headings at 0.25 m
    assert np.hypot(*plans[8, 1]) == pytest.approx(0.25)
    # standing still for 2 steps, then going
    np.testing.assert_allclose(plans[-2, :3], 0.0)
    assert plans[-2, 3, 0] == pytest.approx(0.5)


def test_the_first_step_clearance_takes_the_worst_move_in_the_disc() -> None:
    x = np.array([0.0, 0.0])
    first = np.array([[0.0, 0.0], [0.5, 0.0]])  # stand still; step towards the obstacle
    pos = np.array([[2.0, 0.0]])
    # the obstacle moves 0.5 m towards the robot, give or take 0.5 m: it can end 1 m away
    clear = first_step_clearance(x, first, pos, np.array([[-0.5, 0.0]]), np.array([0.5]))
    np.testing.assert_allclose(clear, [1.0, 0.5], atol=1e-12)


def test_an_obstacle_seen_once_may_go_anywhere_within_the_unknown_speed() -> None:
    planner = SampledPlanner(futures=128, unknown_speed=1.5)
    planner.reset(EpisodeInfo(dt=0.4))
    fut = planner.futures([np.array([[1.0, 2.0]])], 0.4)
    assert fut.shape == (128, 11, 1, 2)  # 10 steps of 0.4 s: 4 s
    np.testing.assert_allclose(fut[:, 0, 0], [[1.0, 2.0]] * 128)
    moves = np.diff(fut, axis=1)
    r = np.hypot(moves[..., 0], moves[..., 1])
    assert r.max() <= 1.5 * 0.4 and r.max() > 0.55
    a = np.arctan2(moves[..., 1], moves[..., 0])
    assert a.min() < -3.0 and a.max() > 3.0  # every direction


def test_one_move_seen_is_repeated_with_a_jitter_of_half_its_length() -> None:
    # seen twice, 0.4 m apart along x: every future move is that move plus a Gaussian
    # jitter of 0.2 m per axis
    planner = SampledPlanner(futures=2000)
    planner.reset(EpisodeInfo())
    moves = np.diff(planner.futures([np.array([[0.0, 0.0], [0.4, 0.0]])], 1.0), axis=1)
    moves = moves.reshape(-1, 2)
    np.testing.assert_allclose(moves.mean(axis=0), [0.4, 0.0], atol=0.01)
    np.testing.assert_allclose(moves.std(axis=0), [0.2, 0.2], rtol=0.03)


def test_only_the_last_window_moves_count() -> None:
    # 0.3 m along x twice, then 0.1 m along y twice: with window 2 the futures move along y
    hist = np.cumsum([[0.0, 0.0], [0.3, 0.0], [0.3, 0.0], [0.0, 0.1], [0.0, 0.1]], axis=0)
    planner = SampledPlanner(window=2)
    planner.reset(EpisodeInfo())
    moves = np.diff(planner.futures([hist], 1.0), axis=1).reshape(-1, 2)
    np.testing.assert_allclose(moves, [[0.0, 0.1]] * len(moves), atol=1e-12)


def test_an_episode_replays_exactly() -> None:
    planner = make_planner("sampled")
    a = simulate_batch(paper_scenario("random"), planner, [3])[0]
    b = simulate_batch(paper_scenario("random"), planner, [3])[0]
    np.testing.assert_array_equal(a.robot, b.robot)
    assert len(a.robot) > 20  # a whole episode, not a stub


def test_without_obstacles_it_walks_straight_to_the_goal() -> None:
    planner = make_planner("sampled")
    planner.reset(EpisodeInfo(speed=0.5, dt=1.0))
    step = planner.plan(np.zeros(2), np.array([3.0, 4.0]), [])
    np.testing.assert_allclose(step, [0.3, 0.4], atol=1e-12)
    near = planner.plan(np.array([2.9, 3.9]), np.array([3.0, 4.0]), [])
    np.testing.assert_allclose(near, [3.0, 4.0], atol=1e-12)  # steps onto the goal


def test_it_sidesteps_a_head_on_obstacle_and_keeps_clear() -> None:
    # an obstacle walking straight at the robot, 0.5 m a step, 3 m away
    planner = make_planner("sampled")
    planner.reset(EpisodeInfo(speed=0.5, dt=1.0))
    hist = np.array([[5.5 - 0.5 * i, 0.0] for i in range(6)])  # ends at (3, 0)
    step = planner.plan(np.zeros(2), np.array([10.0, 0.0]), [hist])
    assert np.hypot(*step) <= 0.5 + 1e-12
    # it does not walk on into the obstacle's path: 1 s on, the obstacle is at 2.5 m
    assert np.hypot(*(step - [2.5, 0.0])) > 0.6


@settings(max_examples=25, deadline=None)
@given(
    st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), min_size=1, max_size=6),
    st.floats(0.0, 1e6),
)
def test_any_crowd_gives_a_finite_step_within_reach(points, lam) -> None:
    planner = SampledPlanner(lam=lam, futures=16)
    planner.reset(EpisodeInfo(speed=1.0, dt=0.25))
    hists = [np.array([[px, py], [px + 0.1, py]]) for px, py in points]
    step = planner.plan(np.zeros(2), np.array([0.0, 4.0]), hists)
    assert np.all(np.isfinite(step)) and np.hypot(*step) <= 0.25 + 1e-9


@pytest.mark.parametrize(
    ("params", "field"),
    [
        ({"futures": 0}, "futures"),
        ({"horizon": 1.5}, "horizon"),
        ({"lam": -1.0}, "lam"),
        ({"gamma": 1.5}, "gamma"),
        ({"holds": "1,x"}, "holds"),
        ({"holds": [0]}, "holds"),
        ({"window": 0}, "window"),
        ({"unknown_speed": float("nan")}, "unknown_speed"),
    ],
)
def test_bad_parameters_name_the_field(params, field) -> None:
    with pytest.raises(ValueError, match=f"^{field}:"):
        make_planner("sampled", **params)


def test_seed_1150_which_predictive_collides_on() -> None:
    r = simulate_batch(paper_scenario("random"), make_planner("sampled"), [1150])[0]
    assert r.status == "success" and r.min_clearance > 0
    assert r.path_length > 10 * math.sqrt(2)


def test_polar_moves_keep_within_the_widened_ranges_seen() -> None:
    # three moves seen: speeds 0.2, 0.4, 0.6 m at headings 80, 90, 100 deg
    ang = np.radians([80.0, 90.0, 100.0])
    speed = np.array([0.2, 0.4, 0.6])
    seen = np.stack([speed * np.cos(ang), speed * np.sin(ang)], -1)
    hist = np.concatenate([np.zeros((1, 2)), np.cumsum(seen, axis=0)])
    planner = SampledPlanner(futures=500)
    planner.reset(EpisodeInfo())
    moves = np.diff(planner.futures([hist], 1.0), axis=1).reshape(-1, 2)
    s = np.hypot(moves[:, 0], moves[:, 1])
    a = np.degrees(np.arctan2(moves[:, 1], moves[:, 0]))
    # each range widened by range / (k - 1) = half of it at both ends
    assert s.min() >= 0.0 and s.max() <= 0.8 + 1e-12
    assert s.min() < 0.02 and s.max() > 0.78
    assert a.min() >= 70.0 - 1e-9 and a.max() <= 110.0 + 1e-9
    assert a.min() < 71.0 and a.max() > 109.0
    # it never moves backwards (y < 0)
    assert moves[:, 1].min() >= 0.0


def test_the_deadline_follows_the_suites_no_progress_rule() -> None:
    # dt 1 s, a 5 s watchdog (the simulator's least): 5 steps without 0.1 m of progress
    planner = SampledPlanner(deadline_s=5.0, progress_m=0.1)
    planner.reset(EpisodeInfo())
    assert planner.deadline_steps(1.0) == 5 and planner.deadline_steps(0.4) == 13
    assert SampledPlanner(deadline_s=2.0).deadline_steps(1.0) == 5
    goal = np.array([10.0, 0.0])
    # two plans over 4 steps: one waits, one creeps 0.05 m then walks 0.5 m a step
    wait = np.zeros((5, 2))
    creep = np.array([[0.0, 0.0], [0.05, 0.0], [0.05, 0.0], [0.05, 0.0], [0.55, 0.0]])
    plans = np.stack([wait, creep])
    x = np.zeros(2)
    # step 0 sets the best (10 m); the deadline (step 5) is beyond the 4-step horizon
    assert not planner.misses_deadline(x, goal, plans, 1.0).any()
    # step 1, still 10 m: 4 plan steps are left, and the creeping plan gains 0.55 m by then
    assert planner.misses_deadline(x, goal, plans, 1.0).tolist() == [True, False]
    # step 2: 3 plan steps are left, in which the creeping plan gains only 0.05 m
    assert planner.misses_deadline(x, goal, plans, 1.0).tolist() == [True, True]
    # a step that betters the best by more than 0.1 m resets the clock
    ahead = np.array([0.2, 0.0])
    assert not planner.misses_deadline(ahead, goal, plans + ahead, 1.0).any()
    # the cost: either plan's distance and risk, plus 1000 for missing the deadline
    planner.reset(EpisodeInfo())
    for _ in range(3):
        cost = planner.plan_cost(x, goal, plans, [], 1.0)
    dist = np.hypot(*(goal - plans[:, 1:]).transpose(2, 0, 1)).mean(axis=1) / 0.5
    np.testing.assert_allclose(cost, dist + [1e3, 1e3])
    off = SampledPlanner(deadline_s=0.0)
    off.reset(EpisodeInfo())
    np.testing.assert_allclose(off.plan_cost(x, goal, plans, [], 1.0), dist)


def test_the_horizon_is_in_steps_or_seconds_whichever_is_longer() -> None:
    planner = SampledPlanner()  # 8 steps or 4 s
    assert [planner.steps(dt) for dt in (1.0, 0.4, 0.25)] == [8, 10, 16]
    assert SampledPlanner(horizon_s=0.0).steps(0.25) == 8
    planner.reset(EpisodeInfo(speed=1.0, dt=0.25))
    fut = planner.futures([np.array([[2.0, 0.0], [2.1, 0.0]])], 0.25)
    assert fut.shape == (32, 17, 1, 2)  # 32 futures by default


# --- a robot model and walls ------------------------------------------------------------


def _unicycle():
    from probavoid.robot import make_robot_model

    return make_robot_model("unicycle", v_max=0.95, w_max=math.radians(60))


def test_with_a_model_the_plans_are_rollouts_of_its_own_commands() -> None:
    from probavoid.planners.sampled import model_plans

    model = _unicycle()
    state = np.array([0.0, 0.0, 0.3, 0.5, 0.2])
    first, plans = model_plans(model, state, np.array([3.0, 1.0]), 8, 5, (1, 3), 0.25)
    assert first.shape == (2 * (3 * 5 + 3) + 1, 2) and plans.shape == (first.shape[0], 9, 2)
    assert np.all(model.admissible(state, first, 0.25))
    # A plan holding its first command for 3 steps is that command's exact rollout.
    held = model.rollout(state, np.repeat(first[1][None], 3, axis=0), 0.25)
    np.testing.assert_allclose(plans[1, :4], held[:, :2], atol=1e-12)
    p = SampledPlanner()
    p.reset(EpisodeInfo(dt=0.25, speed=0.95, robot_radius=0.25, robot_model=model))
    u = p.command(state, np.array([3.0, 1.0]), [np.array([[1.5, 0.4], [1.45, 0.4]])], 0.25)
    assert bool(model.admissible(state, u, 0.25))


def test_a_plan_into_a_wall_is_a_certain_hit_at_its_first_contact() -> None:
    from probavoid.planners.sampled import wall_hits
    from probavoid.world import StaticMap

    wall = StaticMap(np.array([[[-1.0, 1.0], [1.0, 1.0]]]))
    t = np.arange(6, dtype=float)
    up = np.stack([0 * t, 0.3 * t], -1)  # within 0.25 m of the wall during step 3
    along = np.stack([0.3 * t, 0 * t], -1)  # never near it
    plans = np.stack([up, along])
    w = wall_hits(wall, plans, 0.25, 0.5)
    np.testing.assert_allclose(w, [0.5**2, 0.0])


def test_with_walls_the_mpc_never_takes_a_first_step_into_one() -> None:
    from probavoid.world import doorway_map

    model = _unicycle()
    walls = doorway_map()
    p = SampledPlanner()
    p.reset(EpisodeInfo(dt=0.25, speed=0.95, robot_radius=0.25, robot_model=model, static=walls))
    state = np.array([0.7, -0.32, math.pi / 2, 0.95, 0.0])  # facing the wall, 7 cm off it
    u = p.command(state, np.array([0.7, 1.0]), [np.array([[0.0, 1.5], [0.0, 1.45]])], 0.25)
    path = model.positions(state, u, 0.25, 8)
    assert float(walls.path_clearance(path)) >= 0.25 + p.margin - 1e-9


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(0, 15), noise=st.sampled_from([0.0, 0.05]),
       jitter=st.sampled_from([0.0, 0.02, 0.3]), window=st.sampled_from([3, 20]))
def test_compiled_future_laws_are_the_numpy_formulas(seed, n, noise, jitter, window):
    """The futures' laws, compiled, are those of the numpy formulas (_less_noise, then
    _polar_laws, history by history), bit for bit."""
    from probavoid._vecmath import EXACT, SVML
    from probavoid.planners._obstacles_jit import future_laws
    from probavoid.planners.sampled import _less_noise, _polar_laws

    rng = np.random.default_rng(seed)
    hists = [np.cumsum(rng.normal(size=2) * 0.3 * rng.integers(0, 2)
                       + rng.normal(size=(int(rng.integers(1, 25)), 2)) * jitter, axis=0)
             for _ in range(n)]  # fmt: skip
    lengths = np.array([h.shape[0] for h in hists], dtype=np.intp)
    points = np.concatenate(hists) if n else np.zeros((0, 2))
    pos, kind, law = future_laws(points, np.cumsum(lengths) - lengths, lengths, window, noise,
                                 SVML)  # fmt: skip
    for i, h in enumerate(hists):
        recent = h[-(window + 1):]
        k = recent.shape[0] - 1
        assert kind[i] == min(k, 2)
        assert np.array_equal(pos[i], recent[-1])
        if k == 1:
            seen = recent[1] - recent[0]
            want = np.array([*seen, np.hypot(*seen) / 2, 0.0, 0.0])
        elif k >= 2:
            want = _polar_laws(_less_noise(np.diff(recent, axis=0)[None], noise))[0]
        else:
            want = np.zeros(5)
        if EXACT:  # numpy's arctan2 reproduced (here)
            assert np.array_equal(law[i], want)
        else:
            np.testing.assert_allclose(law[i], want, rtol=1e-12, atol=1e-12)


def _numpy_reach(model, histories, dt):
    """ReachModel in numpy (as it was before it was compiled): the reference."""
    from probavoid.planners.base import group_histories

    n = len(histories)
    pos, top = np.empty((n, 2)), np.empty(n)
    disc_c, disc_r = np.zeros((n, 2)), np.empty(n)
    for idx, stacked in group_histories(histories):
        pos[idx] = stacked[:, -1]
        if stacked.shape[1] >= 2:
            moves = np.diff(stacked, axis=1)
            top[idx] = np.hypot(*moves.T).max(axis=0)
            disc_r[idx] = top[idx]
            if moves.shape[1] >= 3:
                recent = moves[:, -model.window:]
                mean = recent.mean(axis=1)
                dev = np.hypot(*(recent - mean[:, None]).T).max(axis=0)
                disc_c[idx] = mean
                disc_r[idx] = np.maximum(dev, model.floor * top[idx])
        else:
            top[idx] = model.unknown_speed * dt / (1.0 + model.margin)
            disc_r[idx] = top[idx]
    top = np.maximum(top, model.min_speed * dt) * (1.0 + model.margin)
    return pos, top, disc_c, disc_r * (1.0 + model.margin)


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(0, 15), window=st.sampled_from([1, 3, 8]),
       jitter=st.sampled_from([0.0, 0.02, 0.3]))
def test_compiled_reach_discs_are_numpys(seed, n, window, jitter):
    from probavoid.planners.obstacles import ReachModel

    rng = np.random.default_rng(seed)
    hists = [np.cumsum(rng.normal(size=2) * 0.3 * rng.integers(0, 2)
                       + rng.normal(size=(int(rng.integers(1, 25)), 2)) * jitter, axis=0)
             for _ in range(n)]  # fmt: skip
    model = ReachModel(window=window)
    for got, want in zip(model(hists, 0.25), _numpy_reach(model, hists, 0.25), strict=True):
        assert np.array_equal(got, want)


@settings(max_examples=120, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(0, 12),
       limits=st.sampled_from([{}, {"a_max": 1.0, "alpha_max": 2.0}, {"v_min": -0.5}]),
       noise=st.sampled_from([0.0, 0.05]), deadline_s=st.sampled_from([0.0, 1.0, 10.0]),
       steps=st.integers(1, 4))
def test_a_unicycles_compiled_mpc_step_is_the_numpy_paths(seed, n, limits, noise, deadline_s,
                                                          steps):
    """The sampled MPC's step for a unicycle, in one compiled call, against the numpy path
    it replaced (the same planner on a subclass of Unicycle, which takes that path): the
    same commands, bit for bit, the same draws from the generator and the same
    watchdog clock, over a few steps of a moving crowd."""
    from probavoid.robot.models import Unicycle

    rng = np.random.default_rng(seed)
    hists = random_histories(rng, n, 4.0)
    state = random_state(rng)
    goal = rng.uniform(-5, 5, 2)
    planners = []
    for cls in (Unicycle, NumpyUnicycle):
        model = cls(v_max=1.0, w_max=1.0, **limits)
        p = SampledPlanner(deadline_s=deadline_s, futures=8)
        p.reset(EpisodeInfo(dt=0.25, speed=1.0, robot_radius=0.3, robot_model=model,
                            position_noise=noise))  # fmt: skip
        planners.append((p, model))
    for k in range(steps):
        moved = [h + 0.1 * k for h in hists]
        (fast, m_fast), (slow, m_slow) = planners
        got = fast.command(state, goal, moved, 0.25)
        want = slow.command(state, goal, moved, 0.25)
        assert_same_mpc_step(fast, slow, got, want)
        state = np.asarray(m_fast.step(state, got, 0.25))


@settings(max_examples=120, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(0, 12),
       noise=st.sampled_from([0.0, 0.05]), deadline_s=st.sampled_from([0.0, 1.0, 10.0]),
       steps=st.integers(1, 4), dt=st.sampled_from([0.25, 0.4]))
def test_the_compiled_mpc_step_without_a_model_is_the_numpy_paths(seed, n, noise, deadline_s,
                                                                   steps, dt):
    """The sampled MPC's step without a robot model, in one compiled call, against its numpy
    path (which walls take): the same next positions, bit for bit, the same draws from the
    generator and the same watchdog clock, over a few steps of a moving crowd."""
    rng = np.random.default_rng(seed)
    hists = random_histories(rng, n, 4.0)
    x, goal = rng.uniform(-1, 1, 2), rng.uniform(-5, 5, 2)
    fast, slow = (SampledPlanner(deadline_s=deadline_s, futures=8) for _ in range(2))
    for p in (fast, slow):
        p.reset(EpisodeInfo(dt=dt, speed=1.0, robot_radius=0.3, position_noise=noise))
    for k in range(steps):
        moved = [h + 0.1 * k for h in hists]
        got = fast._plan(x, goal, moved, dt)
        want = slow._numpy_plan(x, goal, moved, dt)
        assert_same_mpc_step(fast, slow, got, want)
        x = got
