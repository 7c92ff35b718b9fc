"""Library guards: wrong arguments are ValueErrors that name them, and every finite input
gives a finite, documented output (hypothesis properties and the 100,000-case acceptance)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import probavoid as pa
from probavoid.field import PotentialField
from probavoid.region import (
    POINT_AXIS,
    DegenerateRegionError,
    PredictionRegion,
    mahalanobis_sq,
    pdf,
)
from probavoid.sim.scenario import ObstacleTracks, Scenario

NAN, INF = float("nan"), float("inf")
HIST = np.array([[0.0, 0.0], [1.0, 0.2], [2.1, 0.3], [3.0, 0.7]])
REGION = pa.predict_region(HIST)


def _scenario() -> Scenario:
    def tracks(seed: int) -> ObstacleTracks:
        return ObstacleTracks(np.zeros((11, 0, 2)), np.zeros((11, 0), bool), np.zeros(0))

    return Scenario("empty", np.zeros(2), np.array([3.0, 0.0]), tracks, max_steps=10)


# --- wrong arguments name themselves --------------------------------------------------------

BAD_CALLS = [
    ("history", lambda: pa.predict_region(np.zeros((0, 2)))),
    ("history", lambda: pa.predict_region([[NAN, 0.0]])),
    ("history", lambda: pa.predict_region([[INF, 0.0], [0.0, 0.0]])),
    ("history", lambda: pa.predict_region(np.zeros((3, 3)))),
    ("history", lambda: pa.predict_region("abc")),
    ("history", lambda: pa.predict_region([[0.0, 0.0], [1.0]])),
    ("history", lambda: pa.predict_region(None)),
    ("window", lambda: pa.predict_region(HIST, window=0)),
    ("window", lambda: pa.predict_region(HIST, window=2.5)),
    ("window", lambda: pa.predict_region(HIST, window=NAN)),
    ("window", lambda: pa.predict_region(HIST, window="5")),
    ("horizon", lambda: pa.predict_region(HIST, horizon=0)),
    ("horizon", lambda: pa.predict_region(HIST, horizon=INF)),
    ("k", lambda: pa.predict_region(HIST, k=-1.0)),
    ("k", lambda: pa.predict_region(HIST, k=NAN)),
    ("mean", lambda: PredictionRegion(np.zeros(3), np.eye(2))),
    ("mean", lambda: PredictionRegion([NAN, 0.0], np.eye(2))),
    ("cov", lambda: PredictionRegion(np.zeros(2), -np.eye(2))),
    ("cov", lambda: PredictionRegion(np.zeros(2), [[1.0, 2.0], [3.0, 1.0]])),
    ("cov", lambda: PredictionRegion(np.zeros(2), [[1.0, 0.0], [0.0, INF]])),
    ("cov", lambda: PredictionRegion(np.zeros((3, 2)), np.zeros((2, 2, 2)))),
    ("velocity", lambda: PredictionRegion(np.zeros(2), np.eye(2), velocity=[1.0, 2.0, 3.0])),
    ("velocity", lambda: PredictionRegion(np.zeros((3, 2)), np.zeros((3, 2, 2)),
                                          velocity=np.zeros((2, 2)))),
    ("points", lambda: pdf([NAN, 0.0], np.zeros(2), np.eye(2))),
    ("points", lambda: pdf(np.zeros((3, 2)), np.zeros((4, 2)), np.tile(np.eye(2), (4, 1, 1)))),
    ("points", lambda: REGION.pdf([[0.0, 0.0, 0.0]])),
    ("x", lambda: REGION.nearest_point([INF, 0.0])),
    ("x", lambda: REGION.nearest_point([1.0])),
    ("x", lambda: pa.predict_region(np.zeros((4, 3, 2))).nearest_point(np.zeros((3, 2)))),
    ("points", lambda: mahalanobis_sq(np.zeros((3, 2)), np.zeros((2, 2)), np.eye(2))),
    ("c1", lambda: PotentialField(c1=-1.0)),
    ("c2", lambda: PotentialField(c2=NAN)),
    ("p0", lambda: PotentialField(p0=0.0)),
    ("v", lambda: PotentialField(v=INF)),
    ("d_min", lambda: PotentialField(d_min=-1e-3)),
    ("repulsion", lambda: PotentialField(repulsion="sideways")),  # type: ignore[arg-type]
    ("x", lambda: PotentialField().force([NAN, 0.0], [1.0, 1.0], REGION)),
    ("goal", lambda: PotentialField().force([0.0, 0.0], [1.0], REGION)),
    ("goal", lambda: PotentialField().force(np.zeros((3, 2)), np.ones((4, 2)), None)),
    ("regions", lambda: PotentialField().force(
        np.zeros((3, 2)), np.ones(2), pa.predict_region(np.zeros((4, 2, 3, 2))))),
    ("mask", lambda: PotentialField().force(
        np.zeros(2), np.ones(2), pa.predict_region(np.zeros((2, 3, 2))), mask=[True] * 3)),
    ("regions", lambda: PotentialField().force(np.zeros(2), np.ones(2), [REGION, "r"])),
    ("dt", lambda: PotentialField().step([0.0, 0.0], [1.0, 1.0], REGION, dt=0.0)),
    ("dt", lambda: PotentialField().step([0.0, 0.0], [1.0, 1.0], REGION, dt=NAN)),
    ("planner", lambda: pa.make_planner(5)),  # type: ignore[arg-type]
    ("planner", lambda: pa.make_planner("teleport")),
    ("c1", lambda: pa.make_planner("paper", c1=NAN)),
    ("c1", lambda: pa.make_planner("paper", c1="abc")),
    ("window", lambda: pa.make_planner("paper", window=NAN)),
    ("unknown parameter", lambda: pa.make_planner("paper", c9=1.0)),
    ("x", lambda: pa.make_planner("paper").plan([0.0], [1.0, 1.0], [])),
    ("goal", lambda: pa.make_planner("paper").plan([0.0, 0.0], [NAN, 1.0], [])),
    ("histories[1]", lambda: pa.make_planner("paper").plan(
        [0.0, 0.0], [5.0, 5.0], [HIST, [[NAN, 1.0]]])),
    ("histories", lambda: pa.make_planner("apf").plan([0.0, 0.0], [5.0, 5.0],
                                                      np.zeros((3, 0, 2)))),
    ("dt", lambda: pa.make_planner("paper").plan([0.0, 0.0], [5.0, 5.0], [], dt=-1.0)),
    ("scenario", lambda: pa.simulate("linear")),  # type: ignore[arg-type]
    ("seed", lambda: pa.simulate(_scenario(), "straight", seed=-1)),
    ("seed", lambda: pa.simulate(_scenario(), "straight", seed=1.5)),  # type: ignore[arg-type]
    ("planner", lambda: pa.simulate(_scenario(), 5)),  # type: ignore[arg-type]
]


@pytest.mark.parametrize("name, call", BAD_CALLS, ids=[f"{i}-{n}" for i, (n, _) in
                                                        enumerate(BAD_CALLS)])
def test_a_wrong_argument_is_a_value_error_that_names_it(name, call):
    with pytest.raises(ValueError) as exc:
        call()
    assert name in str(exc.value)
    assert "\n" not in str(exc.value)


# --- the degenerate cases of SPEC §1 --------------------------------------------------------


def test_a_single_position_is_a_static_obstacle_whose_region_is_that_point():
    r = pa.predict_region([[2.0, -1.0]])
    np.testing.assert_array_equal(r.mean, [2.0, -1.0])
    np.testing.assert_array_equal(r.cov, np.zeros((2, 2)))
    np.testing.assert_array_equal(r.nearest_point([5.0, 3.0]), [2.0, -1.0])
    step = PotentialField().step([1.5, -1.0], [10.0, -1.0], r)
    assert np.all(np.isfinite(step))
    # the planner agrees: a one-position history is static, not an error.
    nxt = pa.make_planner("paper").plan([1.5, -1.0], [10.0, -1.0], [[[2.0, -1.0]]])
    assert np.all(np.isfinite(nxt))


def test_a_robot_at_the_goal_stays_on_it_whatever_the_obstacles():
    goal = np.array([1.0, 1.0])
    out = PotentialField().step(goal, goal, pa.predict_region([[1.0, 1.0], [1.0, 1.0]]))
    np.testing.assert_array_equal(out, goal)


def test_pdf_of_a_region_too_thin_for_floating_point_is_an_error_not_inf():
    with pytest.raises(DegenerateRegionError):
        pdf([0.0, 0.0], [0.0, 0.0], np.diag([1e-310, 1e-310]))


def test_pdf_far_out_is_zero_not_nan_even_when_the_squares_overflow():
    cov = np.array([[1.0, 0.5], [0.5, 1.0]])
    assert pdf([1e200, 1e200], [0.0, 0.0], cov) == 0.0
    assert pdf([1e300, -1e300], [-1e300, 1e300], cov) == 0.0


# --- hypothesis properties ------------------------------------------------------------------

coord = st.floats(-50.0, 50.0, allow_nan=False, allow_infinity=False)


@st.composite
def histories(draw: st.DrawFn) -> np.ndarray:
    """(T, 2) histories of every kind: random, static, uniform, collinear, tiny, huge."""
    t = draw(st.integers(1, 8))
    kind = draw(st.sampled_from(["walk", "static", "uniform", "collinear", "tiny", "repeat"]))
    start = np.array([draw(coord), draw(coord)])
    scale = draw(st.sampled_from([1e-6, 1e-3, 0.1, 1.0, 10.0]))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    if kind == "walk":
        moves = rng.normal(0, scale, (t - 1, 2))
    elif kind == "static":
        moves = np.zeros((t - 1, 2))
    elif kind == "uniform":
        moves = np.tile(rng.normal(0, scale, 2), (t - 1, 1))
    elif kind == "collinear":  # |rho| = 1: one direction, random step lengths
        moves = rng.uniform(-scale, scale, (t - 1, 1)) * rng.normal(0, 1, 2)
    elif kind == "tiny":
        moves = rng.normal(0, 1e-12, (t - 1, 2))
    else:  # the last movement repeated: zero variance over a short window
        moves = rng.normal(0, scale, (t - 1, 2))
        if t > 2:
            moves[-1] = moves[-2]
    return start + np.concatenate([np.zeros((1, 2)), np.cumsum(moves, axis=0)])


fields = st.builds(
    PotentialField,
    c1=st.floats(0.0, 0.1),
    c2=st.floats(0.0, 0.1),
    p0=st.floats(0.01, 5.0),
    v=st.floats(0.01, 2.0),
    repulsion=st.sampled_from(["paper", "gradient"]),
    d_min=st.floats(1e-6, 0.1),
)


@st.composite
def robot_near(draw: st.DrawFn, region: PredictionRegion) -> np.ndarray:
    where = draw(st.sampled_from(["free", "centre", "inside", "near"]))
    if where == "centre":
        return region.mean.copy()
    if where == "inside":
        return region.mean + np.array([draw(st.floats(-1e-3, 1e-3)), draw(st.floats(-1e-3, 1e-3))])
    if where == "near":
        return region.mean + np.array([draw(st.floats(-2, 2)), draw(st.floats(-2, 2))])
    return np.array([draw(coord), draw(coord)])


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), field=fields, k=st.floats(0.0, 4.0), window=st.integers(1, 6),
       dt=st.floats(0.01, 2.0), n=st.integers(0, 4))
def test_every_step_is_finite_and_exactly_v_dt_long_unless_it_snaps_or_f_is_zero(
    data, field, k, window, dt, n
):
    hists = [data.draw(histories()) for _ in range(n)]
    regions = [pa.predict_region(h, window=window, k=k) for h in hists]
    x = data.draw(robot_near(regions[0])) if regions else np.array([data.draw(coord)] * 2)
    goal = data.draw(st.one_of(st.just(x.copy()), st.builds(lambda a, b: np.array([a, b]),
                                                            coord, coord)))
    nxt = field.step(x, goal, regions or None, dt)
    assert nxt.shape == (2,) and np.all(np.isfinite(nxt))
    reach = field.v * dt
    if np.hypot(*(goal - x)) <= reach:
        np.testing.assert_array_equal(nxt, goal)
        return
    f = field.force(x, goal, regions or None)
    assert np.all(np.isfinite(f))
    if np.hypot(*f) == 0.0:
        np.testing.assert_array_equal(nxt, x)
    else:
        assert math.isclose(np.hypot(*(nxt - x)), reach, rel_tol=1e-9, abs_tol=1e-12)


@settings(max_examples=300, deadline=None)
@given(data=st.data(), k=st.floats(0.1, 4.0), window=st.integers(1, 6))
def test_nearest_point_is_the_robot_inside_and_on_the_boundary_outside(data, k, window):
    region = pa.predict_region(data.draw(histories()), window=window, k=k)
    x = data.draw(robot_near(region))
    xd = region.nearest_point(x)
    assert np.all(np.isfinite(xd))
    eps = 1e-12 * (1.0 + np.abs(region.mean).max() + np.abs(x).max())
    a, b, _ = region.semi_axes()
    # Strictly inside: the robot itself (a region of semi-axes within POINT_AXIS is a point).
    if a > POINT_AXIS and b > 0 and region.mahalanobis_sq(x) < k**2:
        np.testing.assert_array_equal(xd, x)
        return
    if region.contains(x):  # on the boundary, or within rounding of a segment or point
        assert np.hypot(*(xd - x)) <= 10 * eps
        return
    # On the boundary, to the accuracy of the coordinates: the point where the ray from
    # mu through xd crosses the ellipse is within rounding distance of xd.
    if a <= 1e-12:  # the region is the point mu
        np.testing.assert_array_equal(xd, region.mean)
    else:  # an ellipse or a segment (m finite on it): xd is on its rim
        m = float(region.mahalanobis_sq(xd))
        assert math.isfinite(m)
        radial = np.hypot(*(xd - region.mean)) * abs(1.0 - k / math.sqrt(m))
        if b > 0:  # a proper ellipse: on the boundary, not inside
            assert radial <= 10 * eps
        else:  # a segment is all rim: on it
            assert m <= k**2 or radial <= 10 * eps
    # and no boundary point is nearer (to sampling accuracy)
    ring = region.boundary(4000)
    best = np.min(np.hypot(*(ring - x).T))
    assert np.hypot(*(xd - x)) <= best + 10 * eps


@settings(max_examples=150, deadline=None)
@given(
    mean=st.tuples(coord, coord),
    l1=st.floats(1e-3, 1e2),
    ratio=st.floats(1e-3, 1.0),
    angle=st.floats(0.0, math.pi),
    points=st.lists(st.tuples(coord, coord), min_size=1, max_size=10),
)
def test_pdf_is_non_negative_and_integrates_to_one_for_non_degenerate_regions(
    mean, l1, ratio, angle, points
):
    c, s = math.cos(angle), math.sin(angle)
    rot = np.array([[c, -s], [s, c]])
    lam = np.array([l1, l1 * ratio])
    cov = rot @ np.diag(lam) @ rot.T
    cov = 0.5 * (cov + cov.T)
    mu = np.array(mean)
    values = pdf(np.array(points), mu, cov)
    assert np.all(values >= 0.0) and np.all(np.isfinite(values))
    # Midpoint rule over +-8 sigma in the principal frame (Jacobian 1: a rotation).
    n = 400
    u = (np.arange(n) + 0.5) / n * 16.0 - 8.0
    uu, ww = np.meshgrid(u * math.sqrt(lam[0]), u * math.sqrt(lam[1]), indexing="ij")
    grid = mu + np.stack([uu, ww], axis=-1) @ rot.T
    du = 16.0 / n * math.sqrt(lam[0])
    dw = 16.0 / n * math.sqrt(lam[1])
    total = pdf(grid, mu, cov).sum() * du * dw
    assert total == pytest.approx(1.0, abs=1e-3)


@settings(max_examples=200, deadline=None)
@given(h=histories())
def test_pdf_of_a_predicted_region_is_finite_or_a_degenerate_region_error(h):
    region = pa.predict_region(h)
    try:
        values = region.pdf(region.mean + np.array([[0.0, 0.0], [0.3, -0.2], [1e3, 1e3]]))
    except DegenerateRegionError:
        return
    assert np.all(np.isfinite(values)) and np.all(values >= 0.0)


# --- acceptance: 100,000 random histories and robot positions --------------------------------


def _random_histories(rng: np.random.Generator, b: int, t: int) -> np.ndarray:
    """(b, t, 2) histories of the kinds above, at scales from micrometres to kilometres."""
    start = rng.uniform(-1e3, 1e3, (b, 1, 2)) * rng.choice([1e-3, 1.0], (b, 1, 1))
    scale = 10.0 ** rng.uniform(-6, 2, (b, 1, 1))
    moves = rng.normal(0, 1, (b, max(t - 1, 0), 2)) * scale
    kind = rng.integers(0, 5, b)
    moves[kind == 1] = 0.0  # static
    if t > 1:
        moves[kind == 2] = moves[kind == 2][:, :1]  # uniform motion: zero variance
        direction = rng.normal(0, 1, (b, 1, 2))
        lengths = rng.uniform(-1, 1, (b, t - 1, 1)) * scale
        moves[kind == 3] = (lengths * direction)[kind == 3]  # collinear: |rho| = 1
        moves[kind == 4] *= 1e-9  # tiny jitter
    return start + np.concatenate([np.zeros((b, 1, 2)), np.cumsum(moves, axis=1)], axis=1)


def test_acceptance_100000_random_histories_and_positions_give_no_non_finite_output():
    rng = np.random.default_rng(20240601)
    total = 0
    fields_ = [
        PotentialField(),
        PotentialField(repulsion="gradient", d_min=1e-6),
        PotentialField(c1=0.0, c2=0.1, p0=5.0, v=2.0),
        PotentialField(c1=0.1, c2=0.0, v=0.01),
    ]
    for t, n_obst, b in [(1, 1, 10_000), (2, 2, 15_000), (3, 1, 20_000), (6, 3, 30_000),
                         (12, 1, 25_000)]:
        h = _random_histories(rng, b * n_obst, t).reshape(b, n_obst, t, 2)
        region = pa.predict_region(h, window=int(rng.integers(1, 6)),
                                   k=float(rng.uniform(0, 3)))
        # Robots: anywhere, on the first obstacle's centre, just inside it, at the goal.
        x = region.mean[:, 0] + rng.normal(0, 1, (b, 2)) * 10.0 ** rng.uniform(-9, 2, (b, 1))
        where = rng.integers(0, 4, b)
        x[where == 1] = region.mean[where == 1, 0]
        goal = x + rng.normal(0, 5, (b, 2))
        goal[where == 3] = x[where == 3]
        for f in fields_:
            dt = float(rng.uniform(0.05, 2.0))
            nxt = f.step(x, goal, region, dt)
            assert nxt.shape == (b, 2)
            bad = ~np.isfinite(nxt).all(axis=-1)
            assert not bad.any(), (t, f, np.flatnonzero(bad)[:5])
            # step length: v dt, except snapping to the goal or |F| = 0
            length = np.hypot(*(nxt - x).T)
            snapped = np.hypot(*(goal - x).T) <= f.v * dt
            force = f.force(x, goal, region)
            still = np.hypot(*force.T) == 0.0
            ok = snapped | still | np.isclose(length, f.v * dt, rtol=1e-9, atol=1e-9)
            assert ok.all(), (t, f, np.flatnonzero(~ok)[:5])
        total += b * n_obst
    assert total >= 100_000


# --- episodes always end --------------------------------------------------------------------


class _Oscillating(pa.Planner):
    """Steps 0.3 m towards the goal and back, for ever."""

    def reset(self, info=None):
        super().reset(info)
        self._n = 0

    def _plan(self, x, goal, histories, dt):
        self._n += 1
        d = (goal - x) / np.hypot(*(goal - x))
        return x + (0.3 if self._n % 2 else -0.3) * d


class _Standing(pa.Planner):
    """|F| = 0 for ever: never moves."""

    def _plan(self, x, goal, histories, dt):
        return x.copy()


class _Creeping(pa.Planner):
    """Makes real progress (0.2 m per step), just too slowly to arrive in time."""

    def _plan(self, x, goal, histories, dt):
        return x + 0.2 * (goal - x) / np.hypot(*(goal - x))


def _open_field(max_steps: int, stuck_time_s: float = 10.0, dt: float = 1.0) -> Scenario:
    def tracks(seed: int) -> ObstacleTracks:
        n = max_steps + 1
        return ObstacleTracks(np.full((n, 1, 2), 50.0), np.ones((n, 1), bool), np.array([0.3]))

    return Scenario("open", np.zeros(2), np.array([100.0, 0.0]), tracks, dt=dt,
                    max_steps=max_steps, stuck_time_s=stuck_time_s)


def test_an_oscillating_robot_is_stuck_after_the_documented_number_of_steps():
    sc = _open_field(max_steps=10_000)
    assert sc.stuck_steps == 10  # ceil(stuck_time_s / dt), at least 5
    r = pa.simulate(sc, _Oscillating())
    # its best distance improved once (step 1), then never again: stuck 10 steps later
    assert (r.status, r.steps) == ("stuck", 11)


def test_a_robot_that_never_moves_ends_the_episode_stuck_not_after_the_time_limit():
    sc = _open_field(max_steps=10_000, stuck_time_s=2.0, dt=0.25)
    assert sc.stuck_steps == 8
    r = pa.simulate(sc, _Standing())
    assert (r.status, r.steps, r.path_length) == ("stuck", 8, 0.0)


def test_steady_slow_progress_is_not_stuck_and_the_time_limit_still_ends_it():
    r = pa.simulate(_open_field(max_steps=60), _Creeping())
    assert (r.status, r.steps) == ("timeout", 60)


def test_every_suite_and_scenario_file_bounds_its_episodes():
    from probavoid.bench import suite_episodes
    from probavoid.scenarios.file import MAX_STEPS_LIMIT, parse_scenario

    for spec in suite_episodes("paper", 1) + suite_episodes("crowd", 1):
        assert 1 <= spec.scenario.max_steps <= 1000
    big = parse_scenario({"robot": {"start": [0, 0], "goal": [1, 1]},
                          "limits": {"max_steps": MAX_STEPS_LIMIT}})
    assert big.scenario.max_steps == MAX_STEPS_LIMIT
    with pytest.raises(ValueError, match="limits.max_steps"):
        parse_scenario({"robot": {"start": [0, 0], "goal": [1, 1]},
                        "limits": {"max_steps": MAX_STEPS_LIMIT + 1}})
