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
from sampled_mpc import SampledMPC, outcomes  # noqa: E402

from probavoid.planners.base import EpisodeInfo  # noqa: E402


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
    assert head == (
        "linear, 1 seeds from 0, futures law x 8 (window 20, jitter 1), horizon 3, lam 5, "
        "first-step disc law"
    )
    assert result.startswith("  0 collisions [], 0 stuck [], 0 timeouts; mean path")


def test_a_head_start_gives_each_obstacle_earlier_moves_by_the_law() -> None:
    mpc = SampledMPC("multi", head_start=12)
    mpc.reset(EpisodeInfo())
    before = mpc._before
    assert before.shape == (3, 12, 2)
    speed = np.hypot(before[..., 0], before[..., 1])
    assert speed.max() <= 1.0
    heading = np.degrees(np.arctan2(before[..., 1], before[..., 0]))
    off = (heading - np.array([135.0, -45.0, 225.0])[:, None] + 180.0) % 360.0 - 180.0
    assert np.abs(off).max() <= 60.0 + 1e-9
    # the same earlier moves in every replay of an episode
    again = SampledMPC("multi", head_start=12)
    again.reset(EpisodeInfo())
    np.testing.assert_array_equal(again._before, before)
    assert SampledMPC("multi")._before.shape == (3, 0, 2)
