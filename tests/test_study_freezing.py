"""studies/freezing.py: who closed the gap at a collision, on hand-made episodes."""

from __future__ import annotations

import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "studies"))

import freezing  # noqa: E402


def _episode(robot: list[list[float]], person: list[list[float]], step: int) -> SimpleNamespace:
    pos = np.array(person, dtype=float)[:, None, :]
    tracks = SimpleNamespace(
        positions=pos, present=np.ones(pos.shape[:2], dtype=bool), radius=np.array([0.1])
    )
    return SimpleNamespace(
        first_collision_step=step, tracks=tracks, robot=np.array(robot, dtype=float),
        dt=0.5, time_s=0.5 * step, steps=step,
    )


def test_a_person_walking_into_a_standing_robot() -> None:
    # The robot stands at the origin; the person walks 0.5 m towards it in 0.5 s.
    c = freezing.closing(_episode([[0, 0], [0, 0]], [[1.0, 0], [0.5, 0]], 1))
    assert c == {"robot_speed": 0.0, "person_speed": pytest.approx(1.0), "robot_share": 0.0}


def test_a_robot_driving_into_a_standing_person() -> None:
    c = freezing.closing(_episode([[0, 0], [0.4, 0]], [[1.0, 0], [1.0, 0]], 1))
    assert c is not None
    assert c["robot_speed"] == pytest.approx(0.8) and c["robot_share"] == pytest.approx(1.0)


def test_both_closing_share_the_speed() -> None:
    c = freezing.closing(_episode([[0, 0], [0.3, 0]], [[1.0, 0], [0.7, 0]], 1))
    assert c is not None and c["robot_share"] == pytest.approx(0.5)


def test_no_collision_no_closing() -> None:
    assert freezing.closing(_episode([[0, 0], [0, 0]], [[1, 0], [1, 0]], 0)) is None
