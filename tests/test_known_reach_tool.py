"""tools/known_reach.py: the paper suite with the law's reach disc, which the README quotes."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

TOOLS = Path(__file__).resolve().parents[1] / "tools"
sys.path.insert(0, str(TOOLS))
from known_reach import KnownReachPlanner, failures, law_disc  # noqa: E402

from probavoid.planners.predictive import PredictivePlanner  # noqa: E402


@pytest.mark.parametrize(
    ("pattern", "ahead", "radius"),
    [
        ("linear", 0.5, 0.0),  # one possible move, 0.5 m along the heading
        ("random-speed", 0.5, 0.5),  # the segment 0..1 m: its midpoint
        # the 0.5 m arc over +-60 deg: the chord (0.25, +-0.433) is the diameter
        ("random-heading", 0.25, 0.5 * math.sin(math.radians(60))),
        # the 1 m sector over +-60 deg: the chord of its arc is the diameter
        ("random", 0.5, math.sin(math.radians(60))),
        ("multi", 0.5, math.sin(math.radians(60))),
    ],
)
def test_the_law_disc_is_the_smallest_disc_of_every_move(pattern, ahead, radius) -> None:
    c, r = law_disc(pattern)
    assert c == pytest.approx(ahead, abs=1e-3)
    assert r == pytest.approx(radius, abs=1e-3)


def test_the_planner_uses_the_law_disc_along_each_nominal_heading() -> None:
    planner = KnownReachPlanner("multi")
    h = [np.array([[10.0, 0.0], [9.7, 0.3]]), np.array([[0.0, 10.0]]), np.array([[12.0, 12.0]])]
    *_, disc_c, disc_r = planner.obstacle_regions(h, np.array([1.0]), 1.0)
    s = 0.5 / math.sqrt(2)
    np.testing.assert_allclose(disc_c, [[-s, s], [s, -s], [-s, -s]], atol=1e-3)
    np.testing.assert_allclose(disc_r, math.sin(math.radians(60)), atol=1e-3)
    with pytest.raises(ValueError, match="every obstacle"):
        planner.obstacle_regions(h[:2], np.array([1.0]), 1.0)


def test_random_seed_1150_collides_only_with_the_estimated_disc() -> None:
    # development seed: an obstacle moves outside the disc estimated from its last moves
    # (the field alone: with the hand-off, the sampled MPC plans this episode, and it succeeds)
    assert failures("random", [1150], PredictivePlanner(handoff=False)) == ([1150], [])
    assert failures("random", [1150], KnownReachPlanner("random")) == ([], [])


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--param", "nokey"], "key=value"),
        (["--param", "horizon_m=-1"], "horizon_m: must be finite and > 0"),
        (["--param", "nope=1"], "unexpected keyword argument 'nope'"),
        (["--episodes", "0"], "--episodes must be >= 1"),
    ],
)
def test_bad_arguments_give_one_usage_line_and_exit_2(args, message) -> None:
    proc = subprocess.run(
        [sys.executable, str(TOOLS / "known_reach.py"), *args],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert message in proc.stderr and "Traceback" not in proc.stderr
    assert proc.stdout == ""  # nothing half-written
