"""``bench`` on several processes gives the table of one process, row for row."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from probavoid.bench import run_bench
from probavoid.cli import app
from probavoid.parallel import (
    MIN_CHUNK,
    SERIAL_BELOW,
    SuiteRequest,
    chunk_bounds,
    run_bench_parallel,
)

REAL_DIR = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "ethucy"


def test_chunks_cover_every_episode_once_in_order() -> None:
    for n in (1, 9, 10, 11, 57, 500, 10_000):
        for w in (1, 2, 3, 8):
            b = chunk_bounds(n, w)
            assert b[0][0] == 0 and b[-1][1] == n
            assert all(hi == lo2 for (_, hi), (lo2, _) in zip(b, b[1:], strict=False))
            assert all(hi - lo >= MIN_CHUNK for lo, hi in b[:-1])
    assert chunk_bounds(0, 2) == []
    assert len(chunk_bounds(500, 2)) == 32  # sixteen a worker


CASES = [
    pytest.param(SuiteRequest.of("paper", 4), ("paper", "orca"), id="paper-batch-kernel"),
    pytest.param(SuiteRequest.of("crowd", 24, 7), ("straight", "orca"), id="crowd"),
    pytest.param(
        SuiteRequest.of("crowd", 20, 3, kinematics="unicycle", visible=True),
        ("predictive",),
        id="crowd-unicycle-visible",
    ),
    pytest.param(SuiteRequest.of("dense", 20, variant="fixed"), ("orca",), id="dense-live"),
]


@pytest.mark.parametrize(("request_", "planners"), CASES)
def test_two_workers_give_the_serial_table(request_: SuiteRequest, planners: tuple) -> None:
    serial = run_bench(request_.specs(), planners)
    seen: list[dict] = []
    parallel = run_bench_parallel(request_, planners, workers=2, on_episode=seen.append)
    assert len(request_.specs()) >= SERIAL_BELOW  # so it did run on two processes
    pd.testing.assert_frame_equal(parallel, serial)
    assert len(seen) == len(serial)


@pytest.mark.skipif(not (REAL_DIR / "biwi_hotel.txt").exists(), reason="ETH/UCY data absent")
def test_two_workers_on_recordings() -> None:
    files = [REAL_DIR / "biwi_hotel.txt", REAL_DIR / "biwi_eth.txt"]
    request_ = SuiteRequest.of("ethucy", 10, data=files)
    serial = run_bench(request_.specs(), ("human", "paper"))
    parallel = run_bench_parallel(request_, ("human", "paper"), workers=2)
    pd.testing.assert_frame_equal(parallel, serial)


def test_cli_json_is_the_same_for_one_and_two_workers() -> None:
    runner = CliRunner()
    args = ["bench", "--suite", "crowd", "--planners", "orca,paper", "--episodes", "20",
            "--first-seed", "40", "--json"]  # fmt: skip
    one = runner.invoke(app, [*args, "--workers", "1"])
    two = runner.invoke(app, [*args, "--workers", "2"])
    assert one.exit_code == 0 and two.exit_code == 0, one.output + two.output
    assert json.loads(one.stdout) == json.loads(two.stdout)


def test_resumed_run_on_two_workers_skips_what_is_done(tmp_path: Path) -> None:
    runner = CliRunner()
    args = ["bench", "--suite", "crowd", "--planners", "orca", "--episodes", "20",
            "--json", "--workers", "2"]  # fmt: skip
    first = runner.invoke(app, [*args, "--out", str(tmp_path / "a")])
    assert first.exit_code == 0, first.output
    lines = (tmp_path / "a" / "crowd_episodes.jsonl").read_text().splitlines()
    assert len(lines) == 40  # orca and the difficulty's straight
    (tmp_path / "a" / "crowd_episodes.jsonl").write_text("\n".join(lines[:25]) + "\n")
    again = runner.invoke(app, [*args, "--out", str(tmp_path / "a"), "--resume"])
    assert again.exit_code == 0, again.output
    assert json.loads(again.stdout) == json.loads(first.stdout)


@pytest.mark.parametrize("bad", [0, -3, True, 1.5])
def test_workers_must_be_a_positive_integer(bad: object) -> None:
    with pytest.raises(ValueError, match="workers: must be an integer >= 1"):
        run_bench_parallel(SuiteRequest.of("crowd", 2), ("straight",), workers=bad)  # type: ignore[arg-type]


def test_cli_workers_zero_is_one_line_exit_2() -> None:
    res = CliRunner().invoke(app, ["bench", "--suite", "crowd", "--workers", "0"])
    assert res.exit_code == 2
    assert "--workers: must be >= 1, got 0" in res.output


def test_a_worker_does_not_outlive_a_killed_parent(tmp_path: Path) -> None:
    import os
    import signal
    import subprocess
    import sys
    import time

    pid_file = tmp_path / "worker.pid"
    script = tmp_path / "parent.py"  # spawn pickles job by name: a file, not -c
    script.write_text(f"""
import multiprocessing, os, time
from concurrent.futures import ProcessPoolExecutor
from probavoid.parallel import _exit_with_parent

def job(path):
    open(path, "w").write(str(os.getpid()))
    time.sleep(60)

if __name__ == "__main__":
    pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_exit_with_parent, initargs=(os.getpid(),))
    pool.submit(job, {str(pid_file)!r})
    time.sleep(60)
""")
    parent = subprocess.Popen([sys.executable, str(script)])
    try:
        deadline = time.monotonic() + 30
        while not (pid_file.exists() and pid_file.read_text()) and time.monotonic() < deadline:
            time.sleep(0.05)
        worker = int(pid_file.read_text())
        parent.send_signal(signal.SIGKILL)  # no chance to shut its pool down
        parent.wait(10)
        deadline = time.monotonic() + 10
        alive = True
        while alive and time.monotonic() < deadline:
            try:
                os.kill(worker, 0)
                time.sleep(0.1)
            except ProcessLookupError:
                alive = False
        assert not alive, "the worker ran on after its parent was killed"
    finally:
        parent.kill()


def test_compiled_planners_alone_stay_in_this_process(monkeypatch: pytest.MonkeyPatch) -> None:
    import probavoid.parallel as par

    def no_workers(*args: object) -> None:
        raise AssertionError("started workers for a run of batch kernels")

    monkeypatch.setattr(par, "_map_unordered", no_workers)
    request_ = SuiteRequest.of("paper", 20)
    df = run_bench_parallel(request_, ("straight", "paper"), workers=2)
    pd.testing.assert_frame_equal(df, run_bench(request_.specs(), ("straight", "paper")))
