"""benchmarks/soak.py (make soak) in a few simulated seconds: it runs, and the loop it
drives takes every fault without an exception or a non-finite command."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from soak import soak  # noqa: E402


def test_a_short_soak_has_no_exception_and_no_non_finite_command() -> None:
    res = soak(minutes=0.15, humans=8, size=10.0, frame_s=0.1, planner="predictive", seed=1)
    assert res["cycles"] == 450
    assert res["exceptions"] == 0 and res["non_finite_commands"] == 0
    assert res["frames"] == 88  # frames from the second one on (0.2 s latency: 2 frames)
    assert res["travelled_m"] > 3.0  # the robot moved
    stats = res["tracker_stats"]
    assert stats["frames"] > 0 and stats["coasted"] > 0
