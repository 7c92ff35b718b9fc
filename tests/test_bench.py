"""Benchmark aggregation on hand-made episodes, and the dask sweep against a serial run."""

from __future__ import annotations

import pandas as pd
import pytest

from probavoid.bench import difficulty, run_bench, suite_episodes, summarize
from probavoid.sweep import grid_points, parse_grid, run_sweep, sweep_table


def _row(planner, seed, status, time_s, path, clear, disc, steps, group="g"):
    return {"planner": planner, "group": group, "seed": seed, "status": status,
            "time_s": time_s, "path_length": path, "min_clearance": clear,
            "discomfort_steps": disc, "n_steps": steps}


def test_summary_of_hand_made_episodes():
    df = pd.DataFrame([
        _row("a", 0, "success", 10.0, 10.0, 0.5, 0, 40),
        _row("a", 1, "collision", 3.0, 3.0, -0.1, 2, 12),
        _row("a", 2, "timeout", 25.0, 20.0, 0.2, 4, 100),
        _row("a", 3, "success", 12.0, 11.0, 0.3, 4, 48),
        _row("straight", 0, "success", 8.0, 8.0, 0.1, 0, 32),
        _row("straight", 1, "collision", 3.0, 3.0, -0.3, 1, 12),
        _row("straight", 2, "collision", 3.0, 3.0, -0.3, 1, 12),
        _row("straight", 3, "success", 8.0, 8.0, 0.1, 0, 32),
    ])
    s = summarize(df, reference="straight")["a"]
    assert s["episodes"] == 4
    assert (s["success_rate"], s["collision_rate"], s["timeout_rate"], s["stuck_rate"]) == (
        0.5, 0.25, 0.25, 0.0)
    assert s["mean_time_s"] == pytest.approx(11.0)  # successes only: (10 + 12) / 2
    assert s["mean_path_length"] == pytest.approx(10.5)
    assert s["mean_min_clearance"] == pytest.approx((0.5 - 0.1 + 0.2 + 0.3) / 4)
    assert s["discomfort_frequency"] == pytest.approx(10 / 200)  # steps, over all episodes
    # Ratios over episodes both finished: seeds 0 and 3: (10/8 + 11/8) / 2.
    assert s["path_length_ratio_vs_straight"] == pytest.approx(21 / 16)
    assert difficulty(df) == pytest.approx(0.5)


def test_first_sight_rate_counts_flagged_collisions_and_tolerates_old_rows():
    rows = [
        _row("a", 0, "collision", 3.0, 3.0, -0.1, 1, 12),
        _row("a", 1, "collision", 3.0, 3.0, -0.1, 1, 12),
        _row("a", 2, "success", 10.0, 10.0, 0.5, 0, 40),
    ]
    # Rows written before the column existed (a resumed run) have no value: not counted.
    for row, flag in zip(rows, (True, False), strict=False):
        row["collision_at_first_sight"] = flag
    s = summarize(pd.DataFrame(rows))["a"]
    assert s["collision_rate"] == pytest.approx(2 / 3)
    assert s["first_sight_collision_rate"] == pytest.approx(1 / 3)
    old = summarize(pd.DataFrame([_row("a", 0, "collision", 3.0, 3.0, -0.1, 1, 12)]))["a"]
    assert old["first_sight_collision_rate"] == 0.0


def test_run_bench_shares_the_obstacle_motion_across_planners():
    specs = suite_episodes("paper", 3, 0, "random")
    df = run_bench(specs, ["straight", "paper"])
    assert len(df) == 6
    # straight is deterministic given the obstacle: re-running gives the same rows.
    again = run_bench(specs, ["straight", "paper"])
    pd.testing.assert_frame_equal(df, again)


def test_parse_grid_and_its_errors():
    g = parse_grid(["c2=0.0035,0.01", "repulsion=paper,gradient"])
    assert g == {"c2": [0.0035, 0.01], "repulsion": ["paper", "gradient"]}
    assert len(grid_points(g)) == 4
    for bad in (["c2"], ["c2="], ["c2=1,,2"], ["c2=1", "c2=2"]):
        with pytest.raises(ValueError, match="--grid"):
            parse_grid(bad)


def test_sweep_on_two_dask_workers_equals_the_serial_run():
    grid = {"c2": [0.0035, 0.03], "k": [1.0, 3.0]}
    df2 = run_sweep("paper", "paper", grid, episodes=4, pattern="random", workers=2, chunk=2)
    rows = []
    for point in grid_points(grid):
        serial = run_bench(suite_episodes("paper", 4, 0, "random"), ["paper"], {"paper": point})
        for k, v in point.items():
            serial[f"param.{k}"] = v
        rows.append(serial)
    serial_df = pd.concat(rows, ignore_index=True)
    cols = [c for c in serial_df.columns]
    key = ["param.c2", "param.k", "seed"]
    pd.testing.assert_frame_equal(
        df2[cols].sort_values(key).reset_index(drop=True),
        serial_df[cols].sort_values(key).reset_index(drop=True),
    )
    table = sweep_table(df2, grid)
    assert [(r["c2"], r["k"]) for r in table] == [(0.0035, 1.0), (0.0035, 3.0), (0.03, 1.0),
                                                 (0.03, 3.0)]
    assert all(r["episodes"] == 4 for r in table)


def test_parse_grid_reads_booleans() -> None:
    # bool("false") is True: a string must never reach a planner's switch.
    assert parse_grid(["safety=true,False", "k=1,2.5"]) == {"safety": [True, False], "k": [1, 2.5]}


def test_ethucy_episodes_run_on_the_given_clock(tmp_path) -> None:
    # Two pedestrians walking 0.5 m per annotation for 30 annotations, every 20 frames:
    # 0.8 s apart on the standard clock (warned), or what --dt says.
    rows = [
        f"{20 * f} {pid} {0.5 * f:.2f} {2.0 * pid:.2f}" for pid in (1, 2) for f in range(30)
    ]
    path = tmp_path / "slow.txt"
    path.write_text("\n".join(rows) + "\n")
    with pytest.warns(UserWarning, match="frame step 20"):
        inferred = suite_episodes("ethucy", None, 0, data=[path])
    told = suite_episodes("ethucy", None, 0, data=[path], dt=0.4)
    assert [s.scenario.dt for s in inferred] == [0.8, 0.8]
    assert [s.scenario.dt for s in told] == [0.4, 0.4]
    # the same tracks last 23.2 s or 11.6 s, and walk 0.625 or 1.25 m/s
    assert inferred[0].scenario.robot_speed == pytest.approx(0.625)
    assert told[0].scenario.robot_speed == pytest.approx(1.25)
    with pytest.raises(ValueError, match="dt: only the ethucy suite"):
        suite_episodes("paper", 1, 0, dt=0.4)
