"""tools/patience.py: the stuck-or-slow diagnostic the README quotes."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

TOOLS = Path(__file__).resolve().parents[1] / "tools"
sys.path.insert(0, str(TOOLS))
from patience import rerun  # noqa: E402


def test_a_stuck_development_episode_is_a_slow_detour() -> None:
    # multi seed 189 (development): cut short as stuck at the suite's 10 s limit, it
    # reaches the goal when allowed 40 s without progress, well inside the 100 steps.
    (short,) = rerun("multi", [189], 10.0)
    (long,) = rerun("multi", [189], 40.0)
    assert short.status == "stuck"
    assert long.status == "success"
    assert short.steps < long.steps < 100


def test_the_limit_does_not_change_an_episode_that_was_not_stuck() -> None:
    # seed 0 succeeds either way, on the same path.
    a, b = rerun("multi", [0], 10.0)[0], rerun("multi", [0], 40.0)[0]
    assert a.status == b.status == "success"
    assert a.steps == b.steps


def test_bad_arguments_give_one_usage_line_and_exit_2() -> None:
    for args in (["--seeds", "1,x"], ["--seeds", "1", "--stuck-s", "0"]):
        proc = subprocess.run(
            [sys.executable, str(TOOLS / "patience.py"), *args],
            capture_output=True,
            text=True,
        )
        assert proc.returncode == 2
        assert "Traceback" not in proc.stderr
