"""tools/failures.py: the collision and stuck diagnostic the README quotes."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

TOOLS = Path(__file__).resolve().parents[1] / "tools"
sys.path.insert(0, str(TOOLS))
from failures import describe, diagnose  # noqa: E402


def test_a_pocket_has_no_safe_step() -> None:
    # multi seed 1451 (development): every candidate fails the check at the last step.
    c = diagnose("multi", 1451)
    assert c.status == "collision"
    assert c.safe == 0 and c.candidates > 0
    assert "no safe step" in describe("multi", 1451, c)


def test_a_move_outside_the_reach_disc_is_named() -> None:
    # multi seed 552 (development): the step taken passed the check, but obstacle 1
    # moved 0.89 m, 0.14 m beyond its disc of 0.74 m.
    c = diagnose("multi", 552)
    assert c.status == "collision"
    assert 0 < c.safe < c.candidates
    ((i, excess, radius),) = c.outside
    assert i == 1
    assert excess == pytest.approx(0.14, abs=0.01)
    assert radius == pytest.approx(0.74, abs=0.01)


def test_a_stuck_robot_is_chased_not_waiting() -> None:
    # multi seed 189 (development): in its last 10 s without progress the robot drove
    # 4.83 of a possible 5 m, 4.08 m net, ending 0.49 m farther from the goal than its
    # best, with an obstacle 1.71 m away.
    f = diagnose("multi", 189)
    assert f.status == "stuck"
    assert f.driven == pytest.approx(4.83, abs=0.01)
    assert f.net == pytest.approx(4.08, abs=0.01)
    assert f.lost == pytest.approx(0.49, abs=0.01)
    assert f.nearest == pytest.approx(1.71, abs=0.01)
    assert "drove 4.83 m" in describe("multi", 189, f)


def test_a_success_is_only_reported() -> None:
    c = diagnose("multi", 0)
    assert c.status == "success"
    assert describe("multi", 0, c) == f"multi seed 0: success at step {c.step}"


def test_bad_arguments_give_one_usage_line_and_exit_2() -> None:
    for args in (["--seeds", "1,x"], ["--pattern", "nope", "--seeds", "1"]):
        proc = subprocess.run(
            [sys.executable, str(TOOLS / "failures.py"), *args],
            capture_output=True,
            text=True,
        )
        assert proc.returncode == 2
        assert "Traceback" not in proc.stderr
