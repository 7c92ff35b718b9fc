"""tools/mpc_tree.py: the hand-off MPC with a tree of plans, measured in the README."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

TOOLS = Path(__file__).resolve().parents[1] / "tools"
sys.path.insert(0, str(TOOLS))
from mpc_tree import TreeMPC, tree_predictive, tree_value  # noqa: E402

import probavoid as pa  # noqa: E402
from probavoid.planners.base import EpisodeInfo  # noqa: E402
from probavoid.planners.sampled import plan_hits, plan_risk  # noqa: E402


def test_the_tree_value_by_hand() -> None:
    # 2 first steps x 2 continuations x 2 futures
    cost = np.array([[[1.0, 9.0], [9.0, 1.0]], [[4.0, 4.0], [5.0, 5.0]]])
    # open loop, min over continuations of the mean over futures: 5 and 4
    np.testing.assert_allclose(tree_value(cost, 0.0), [5.0, 4.0])
    # recourse, mean over futures of the best continuation for each: 1 and 4
    np.testing.assert_allclose(tree_value(cost, 1.0), [1.0, 4.0])
    np.testing.assert_allclose(tree_value(cost, 0.5), [3.0, 4.0])


def test_the_hits_average_to_the_mpc_risk() -> None:
    rng = np.random.default_rng(0)
    plans = np.cumsum(rng.normal(0.0, 0.5, (40, 9, 2)), axis=1)
    futures = np.cumsum(rng.normal(0.0, 0.5, (16, 9, 3, 2)), axis=1)
    hits = plan_hits(plans, futures, 0.6, 0.85)
    assert hits.shape == (40, 16) and 0 < (hits > 0).mean() < 1
    allowed = np.array([0.0] + [0.85**t for t in range(8)])  # no hit, or gamma^(t-1)
    assert np.isclose(np.unique(hits)[:, None], allowed[None]).any(axis=1).all()
    np.testing.assert_allclose(hits.mean(axis=1), plan_risk(plans, futures, 0.6, 0.85))


def test_the_tree_mpc_steps_within_reach_and_clear_of_a_walker() -> None:
    mpc = TreeMPC(futures=16)
    mpc.reset(EpisodeInfo())  # dt 1 s, 0.5 m a step
    x, goal = np.zeros(2), np.array([10.0, 10.0])
    walker = np.array([[3.0, 0.0], [2.6, 0.4], [2.2, 0.8], [1.8, 1.2]])  # coming at the robot
    step = mpc.plan(x, goal, [walker]) - x
    assert np.hypot(*step) <= 0.5 + 1e-9
    # it keeps both radii from where the walker's steady moves take it next
    reach = mpc.info.robot_radius + mpc.info.obstacle_radius
    assert np.hypot(*(x + step - (walker[-1] + [-0.4, 0.4]))) >= reach


def test_the_tree_turns_a_collision_into_a_success() -> None:
    # development seed 3209 of `random`: `predictive` collides, with the tree it does not
    scenario = pa.paper_scenario("random")
    assert pa.simulate(scenario, "predictive", seed=3209).status == "collision"
    planner = tree_predictive()
    assert isinstance(planner._mpc, TreeMPC)
    assert pa.simulate(scenario, planner, seed=3209).status == "success"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--recourse", "2"], "expected a number in [0, 1], got '2'"),
        (["--holds", "2,x"], "--holds"),
        (["--futures", "0"], "--futures: expected a whole number >= 1, got '0'"),
        (["--pattern", "zigzag"], "invalid choice: 'zigzag'"),
    ],
)
def test_bad_arguments_give_one_usage_line_and_exit_2(args: list[str], message: str) -> None:
    proc = subprocess.run(
        [sys.executable, str(TOOLS / "mpc_tree.py"), *args],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert message in proc.stderr and "Traceback" not in proc.stderr
    assert proc.stdout == ""
