"""Runs that survive interruption: the append-only store, resuming, and SIGKILL mid-run."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from probavoid.bench import run_bench, suite_episodes
from probavoid.cli import app
from probavoid.results import (
    ResultsError,
    ResultStore,
    episode_key,
    read_results,
    resumable_bench,
    resumable_sweep,
)
from probavoid.sweep import grid_points

ROW = {"planner": "paper", "seed": 3, "min_clearance": float("inf"), "x": 0.1 + 0.2,
       "ok": True, "n": 7, "none": None}


# --- the store ------------------------------------------------------------------------------


def test_rows_round_trip_exactly_and_a_key_is_committed_once(tmp_path: Path):
    path = tmp_path / "r.jsonl"
    with ResultStore(path) as store:
        store.append("a", ROW)
        store.append("a", {**ROW, "x": 1.0})  # the same episode again: not written
        assert len(store) == 1
    assert path.read_bytes().count(b"\n") == 1
    assert read_results(path) == {"a": ROW}


def test_a_partial_last_line_is_ignored_on_read_and_cut_off_on_resume(tmp_path: Path):
    path = tmp_path / "r.jsonl"
    with ResultStore(path) as store:
        store.append("a", ROW)
        store.append("b", ROW)
    committed = path.read_bytes()
    with path.open("ab") as f:
        f.write(b'{"key": "c", "row": {"planner": "pa')  # a writer killed mid-line
    assert set(read_results(path)) == {"a", "b"}
    with ResultStore(path, resume=True) as store:
        assert store.resumed == 2 and "c" not in store
        assert path.read_bytes() == committed
        store.append("c", ROW)
    assert set(read_results(path)) == {"a", "b", "c"}
    assert all(json.loads(line) for line in path.read_bytes().splitlines())


def test_finished_episodes_are_never_overwritten_without_resume(tmp_path: Path):
    path = tmp_path / "r.jsonl"
    with ResultStore(path) as store:
        store.append("a", ROW)
    with pytest.raises(ResultsError, match="already holds 1 finished episode"):
        ResultStore(path)
    assert read_results(path) == {"a": ROW}


def test_a_corrupt_committed_line_is_an_error_not_a_silent_loss(tmp_path: Path):
    path = tmp_path / "r.jsonl"
    path.write_text('{"key": "a", "row": {}}\nnot json\n{"key": "b", "row": {}}\n')
    with pytest.raises(ResultsError, match="line 2: not a JSON record"):
        read_results(path)
    path.write_text('{"key": 1, "row": {}}\n')
    with pytest.raises(ResultsError, match="line 1"):
        ResultStore(path, resume=True)


def test_only_one_run_writes_a_file_at_a_time(tmp_path: Path):
    path = tmp_path / "r.jsonl"
    with ResultStore(path), pytest.raises(ResultsError, match="another run"):
        ResultStore(path, resume=True)
    ResultStore(path, resume=True).close()  # free again


def test_episode_keys_tell_apart_parameters_and_ignore_their_order():
    a = episode_key("paper", "random", 1, "paper", {"c1": 0.01, "k": 2.0})
    assert a == episode_key("paper", "random", 1, "paper", {"k": 2.0, "c1": 0.01})
    assert a != episode_key("paper", "random", 1, "paper", {"c1": 0.02, "k": 2.0})
    assert a != episode_key("paper", "random", 2, "paper", {"c1": 0.01, "k": 2.0})


# --- resuming in-process ------------------------------------------------------------------------


class Interrupted(Exception):
    pass


def test_an_interrupted_bench_resumes_to_exactly_the_uninterrupted_table(tmp_path: Path):
    specs = suite_episodes("paper", 4, 0, "random-heading")
    planners = ["straight", "apf", "paper"]
    params = {"paper": {"k": 1.5}}
    expected = run_bench(specs, planners, params)
    path = tmp_path / "r.jsonl"
    for stop_after in (2, 5, 11):  # three crashes, each after a few more episodes
        with ResultStore(path, resume=True) as store, pytest.raises(Interrupted):

            def crash(row, store=store, stop_after=stop_after):
                if len(store) >= stop_after:
                    raise Interrupted

            resumable_bench(specs, planners, params, store, crash)
        assert len(read_results(path)) == stop_after
    with ResultStore(path, resume=True) as store:
        ran = []
        df = resumable_bench(specs, planners, params, store, ran.append)
    assert len(ran) == len(expected) - 11  # only what was missing
    pd.testing.assert_frame_equal(df, expected)


def test_an_interrupted_sweep_resumes_to_exactly_the_uninterrupted_rows(tmp_path: Path):
    grid = {"c2": [0.0035, 0.03]}
    specs = suite_episodes("paper", 3, 0, "random")
    serial = []
    for point in grid_points(grid):
        df = run_bench(specs, ["paper"], {"paper": point})
        df["param.c2"] = point["c2"]
        serial.append(df)
    expected = pd.concat(serial, ignore_index=True)
    path = tmp_path / "sweep.jsonl"
    # An earlier run finished the first grid point's seeds 0 and 2, then died.
    with ResultStore(path) as store:
        for row in expected.iloc[[0, 2]].to_dict("records"):
            store.append(episode_key("paper", row["group"], row["seed"], "paper",
                                     {"c2": row["param.c2"]}), row)
    with ResultStore(path, resume=True) as store:
        df = resumable_sweep("paper", "paper", grid, store, 3, 0, "random", workers=1, chunk=1)
    assert len(read_results(path)) == len(expected)
    cols = list(expected.columns)
    pd.testing.assert_frame_equal(df[cols], expected[cols])


# --- SIGKILL at a random moment -----------------------------------------------------------------

BENCH = ["bench", "--suite", "paper", "--planners", "apf,paper", "--episodes", "12",
         "--pattern", "multi", "--json"]
TOTAL = 3 * 12  # apf, paper and the straight probe


def _committed(path: Path) -> int:
    try:
        return len(read_results(path))
    except ResultsError:  # pragma: no cover - would be a bug: fail loudly below
        return -1


def _run_and_kill(out: Path, at_least: int, rng: random.Random) -> int:
    """Start the bench, SIGKILL it once ``at_least`` episodes are committed (plus a random
    few milliseconds); return how many were committed when it died."""
    env = {**os.environ, "MPLBACKEND": "Agg"}
    args = [sys.executable, "-m", "probavoid.cli", *BENCH, "--out", str(out), "--resume"]
    proc = subprocess.Popen(args, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    path = out / "paper_episodes.jsonl"
    deadline = time.monotonic() + 60
    try:
        while _committed(path) < at_least and proc.poll() is None:
            assert time.monotonic() < deadline, "the bench made no progress"
            time.sleep(0.002)
        time.sleep(rng.uniform(0.0, 0.03))
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait()
        if proc.stderr is not None:
            proc.stderr.close()
    done = _committed(path)
    assert done >= at_least, "a committed episode was lost"
    return done


def test_bench_killed_with_sigkill_twice_then_resumed_gives_the_uninterrupted_result(
    tmp_path: Path,
):
    seed = int.from_bytes(os.urandom(4), "little")
    rng = random.Random(seed)
    reference = CliRunner().invoke(app, BENCH)
    assert reference.exit_code == 0, reference.output
    out = tmp_path / "run"
    first = _run_and_kill(out, rng.randint(1, TOTAL // 2), rng)
    second = _run_and_kill(out, rng.randint(first + 1, TOTAL - 1) if first < TOTAL - 1
                           else first, rng)
    env = {**os.environ, "MPLBACKEND": "Agg"}
    res = subprocess.run([sys.executable, "-m", "probavoid.cli", *BENCH, "--out", str(out),
                          "--resume"], env=env, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, (seed, first, second, res.stderr)
    assert json.loads(res.stdout) == json.loads(reference.stdout), (seed, first, second)
    lines = (out / "paper_episodes.jsonl").read_bytes().splitlines()
    assert len(lines) == TOTAL == len(read_results(out / "paper_episodes.jsonl")), (
        seed, first, second)  # nothing lost, nothing twice
    table = pd.read_parquet(out / "paper_episodes.parquet")
    assert len(table) == TOTAL and not table.duplicated(["planner", "group", "seed"]).any()
