"""tools/sampled_mpc.py: the sampled chance-constrained MPC the README measures."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

TOOLS = Path(__file__).resolve().parents[1] / "tools"
sys.path.insert(0, str(TOOLS))
from sampled_mpc import (  # noqa: E402
    SampledMPC,
    first_step_clearance,
    outcomes,
    plan_risk,
    robot_plans,
)

from probavoid.planners.base import EpisodeInfo  # noqa: E402
from probavoid.sim.collision import swept_min_distance  # noqa: E402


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


def test_the_laws_futures_keep_to_the_law() -> None:
    planner = SampledMPC("multi")
    planner.reset(EpisodeInfo())
    moves = planner.law_moves(3)
    assert moves.shape == (128, 8, 3, 2)
    speed = np.hypot(moves[..., 0], moves[..., 1])
    assert speed.max() <= 1.0
    heading = np.degrees(np.arctan2(moves[..., 1], moves[..., 0]))
    off = (heading - np.array([135.0, -45.0, 225.0]) + 180.0) % 360.0 - 180.0
    assert np.abs(off).max() <= 60.0 + 1e-9 and np.abs(off).max() > 55.0


def test_an_obstacle_seen_once_may_go_anywhere_within_the_unknown_speed() -> None:
    planner = SampledMPC("random", particles="bootstrap")
    planner.reset(EpisodeInfo())
    moves = planner.bootstrap_moves([np.array([[1.0, 2.0]])])
    r = np.hypot(moves[..., 0], moves[..., 1])
    assert r.max() <= 1.5 and r.max() > 1.4
    a = np.arctan2(moves[..., 1], moves[..., 0])
    assert a.min() < -3.0 and a.max() > 3.0  # every direction


def test_random_seed_1150_is_avoided_by_the_sampled_planner() -> None:
    # development seed 1150 collides with `predictive` (tests/test_known_reach_tool.py)
    by = outcomes("random", [1150], SampledMPC("random", particles="bootstrap", disc="estimated"))
    assert by["collision"] == [] and by["stuck"] == [] and by["timeout"] == []
    assert 14.1 < by["path"] < 1.15 * 10 * math.sqrt(2)  # the bound on the path


def test_a_bad_choice_is_refused() -> None:
    with pytest.raises(ValueError, match="particles law|bootstrap"):
        SampledMPC("random", particles="oracle")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--particles", "oracle"], "invalid choice: 'oracle'"),
        (["--episodes", "0"], "--episodes must be >= 1"),
        (["--seeds", "1,x"], "comma-separated integers"),
        (["--futures", "0"], "--futures: expected a whole number >= 1, got '0'"),
        (["--horizon", "2.5"], "--horizon: expected a whole number >= 1"),
        (["--lam", "-1"], "--lam: expected a number > 0, got '-1'"),
    ],
)
def test_bad_arguments_give_one_usage_line_and_exit_2(args, message) -> None:
    proc = subprocess.run(
        [sys.executable, str(TOOLS / "sampled_mpc.py"), *args],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert message in proc.stderr and "Traceback" not in proc.stderr
    assert proc.stdout == ""


def test_budget_and_weight_reach_the_planner() -> None:
    proc = subprocess.run(
        [
            sys.executable,
            str(TOOLS / "sampled_mpc.py"),
            *("--pattern", "linear", "--seeds", "0", "--futures", "8", "--horizon", "3"),
            *("--lam", "5"),
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    head, result = proc.stdout.splitlines()
    assert head == "linear, 1 seeds from 0, futures law x 8, horizon 3, lam 5, first-step disc law"
    assert result.startswith("  0 collisions [], 0 stuck [], 0 timeouts; mean path")
