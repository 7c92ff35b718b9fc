"""The crowd suite: CrowdSim's circle crossing (SPEC §2.2)."""

from __future__ import annotations

import numpy as np
import pyrvo
import pytest

from probavoid.scenarios import crowd_scenario, crowd_starts, crowd_tracks
from probavoid.sim import simulate

SEEDS = range(40)


def test_tracks_are_deterministic_per_seed_and_differ_across_seeds() -> None:
    a, b, c = crowd_tracks(3), crowd_tracks(3), crowd_tracks(4)
    np.testing.assert_array_equal(a.positions, b.positions)
    assert a.positions.shape == (101, 5, 2)
    assert a.present.all()
    np.testing.assert_array_equal(a.radius, np.full(5, 0.3))
    assert np.abs(a.positions[0] - c.positions[0]).min() > 1e-6
    assert np.abs(a.positions - c.positions).max() > 1.0


def test_scenario_settings_are_crowdnavs() -> None:
    sc = crowd_scenario()
    assert sc.dt == 0.25 and sc.max_steps == 100  # 25 s
    np.testing.assert_array_equal(sc.start, [0.0, -4.0])
    np.testing.assert_array_equal(sc.goal, [0.0, 4.0])
    assert sc.robot_radius == 0.3 and sc.robot_speed == 1.0
    assert sc.goal_tolerance == 0.3  # CrowdSim: within the robot's radius
    assert sc.discomfort_dist == 0.2
    tracks = sc.obstacles(7)
    np.testing.assert_array_equal(tracks.positions, crowd_tracks(7).positions)
    assert crowd_scenario(humans=3).obstacles(0).n_obstacles == 3


def test_humans_start_on_the_noisy_circle_and_head_for_the_antipode() -> None:
    for seed in SEEDS:
        start = crowd_starts(seed)
        r = np.linalg.norm(start, axis=-1)
        # radius 4 plus a noise of at most +-0.5 m on each axis (v_pref = 1)
        assert np.all(r > 4 - 0.5 * np.sqrt(2)) and np.all(r < 4 + 0.5 * np.sqrt(2))
        p = crowd_tracks(seed).positions
        np.testing.assert_array_equal(p[0], start)
        dist_goal = np.linalg.norm(p + start, axis=-1)  # goal = -start
        assert dist_goal[-1].max() < 0.01  # all arrived after 25 s
        # once all have arrived nobody walks through any more: they stay
        all_in = np.flatnonzero((dist_goal < 0.05).all(axis=1))
        assert all_in.size and all_in[0] < 80
        assert dist_goal[all_in[0] :].max() < 0.05
        speed = np.linalg.norm(np.diff(p, axis=0), axis=-1) / 0.25
        assert speed.max() <= 1.0 + 1e-5  # ORCA's maximum speed = v_pref


def test_no_two_agents_start_or_end_too_close() -> None:
    robot = np.array([[0.0, -4.0], [0.0, 4.0]])
    for seed in range(300):
        start = crowd_starts(seed)
        d = np.linalg.norm(start[:, None] - start[None], axis=-1)
        d[np.diag_indices(5)] = np.inf
        assert d.min() >= 0.8  # radii 0.3 + 0.3 + CrowdSim's discomfort distance 0.2
        goal_d = np.linalg.norm(start[:, None] + start[None], axis=-1)  # start vs others' goals
        goal_d[np.diag_indices(5)] = np.inf
        assert goal_d.min() >= 0.8
        assert np.linalg.norm(start[:, None] - robot[None], axis=-1).min() >= 0.8


def test_humans_never_overlap_in_orca() -> None:
    for seed in SEEDS:
        p = crowd_tracks(seed).positions
        d = np.linalg.norm(p[:, :, None] - p[:, None], axis=-1)
        d[:, np.arange(5), np.arange(5)] = np.inf
        assert d.min() > 0.6 - 1e-3


def _crowdsim_per_human_orca(seed: int, steps: int = 100, dt: float = 0.25) -> np.ndarray:
    """CrowdSim's own scheme: every human has its own ORCA simulation holding itself (goal-
    directed preferred velocity) and the others (preferred velocity zero), kept between steps
    and refreshed from the observed states; positions integrate as ``p += v * dt``."""
    start = crowd_starts(seed)
    goal = -start
    n = len(start)
    pos, vel = start.copy(), np.zeros_like(start)
    out = [pos.copy()]
    sims: list[tuple[pyrvo.RVOSimulator, list[int]]] = []
    for i in range(n):
        sim = pyrvo.RVOSimulator(dt, 10, 10, 5, 5, 0.3, 1)
        order = [i] + [j for j in range(n) if j != i]
        for k, j in enumerate(order):
            assert sim.add_agent(tuple(pos[j]), 10, 10, 5, 5, 0.31, 1.0, (0.0, 0.0)) == k
        sims.append((sim, order))
    for _ in range(steps):
        new = np.zeros_like(vel)
        for i, (sim, order) in enumerate(sims):
            for k, j in enumerate(order):
                sim.set_agent_position(k, tuple(pos[j]))
                sim.set_agent_velocity(k, tuple(vel[j]))
                sim.set_agent_pref_velocity(k, (0.0, 0.0))
            dv = goal[i] - pos[i]
            sp = np.linalg.norm(dv)
            sim.set_agent_pref_velocity(0, tuple(dv / sp if sp > 1 else dv))
            sim.do_step()
            v = sim.get_agent_velocity(0)
            new[i] = (v.x, v.y)
        vel = new
        pos = pos + vel * dt
        out.append(pos.copy())
    return np.array(out)


@pytest.mark.parametrize("seed", [0, 1, 2, 17])
def test_shared_orca_simulation_equals_crowdsims_per_human_simulations(seed: int) -> None:
    np.testing.assert_allclose(
        crowd_tracks(seed).positions, _crowdsim_per_human_orca(seed), rtol=0, atol=1e-9
    )


def test_crowdnav_seeding_reproduces_crowdsims_generator() -> None:
    """``rng="crowdnav"``: test case i is ``np.random.seed(1000 + i)`` and CrowdSim's loop."""
    for case in range(5):
        np.random.seed(1000 + case)  # noqa: NPY002 - CrowdSim's legacy global stream
        agents = [((0.0, -4.0), (0.0, 4.0))]
        for _ in range(5):
            while True:
                angle = np.random.random() * np.pi * 2  # noqa: NPY002
                px = 4 * np.cos(angle) + (np.random.random() - 0.5)  # noqa: NPY002
                py = 4 * np.sin(angle) + (np.random.random() - 0.5)  # noqa: NPY002
                if all(
                    np.hypot(px - s[0], py - s[1]) >= 0.8 and np.hypot(px - g[0], py - g[1]) >= 0.8
                    for s, g in agents
                ):
                    break
            agents.append(((px, py), (-px, -py)))
        expected = np.array([s for s, _ in agents[1:]])
        np.testing.assert_allclose(crowd_starts(case, rng="crowdnav"), expected, atol=1e-12)
    assert not np.allclose(crowd_starts(0, rng="crowdnav"), crowd_starts(0))


def test_bad_arguments_are_named() -> None:
    with pytest.raises(ValueError, match="humans"):
        crowd_tracks(0, humans=-1)
    with pytest.raises(ValueError, match="humans"):
        crowd_scenario(humans=2.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="rng"):
        crowd_starts(0, rng="mt19937")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="humans: cannot place"):
        crowd_starts(0, humans=200, max_draws=200)


def test_no_humans_and_straight_probe() -> None:
    assert crowd_tracks(0, humans=0).n_obstacles == 0
    assert simulate(crowd_scenario(humans=0), "straight", 0).status == "success"
    # the suite's difficulty: the obstacle-blind robot collides in most episodes
    statuses = [simulate(crowd_scenario(), "straight", s).status for s in range(30)]
    assert statuses.count("collision") >= 25
