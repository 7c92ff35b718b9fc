"""The ETH/UCY loader: parsing, gap splitting, the dense form, and every error path."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from probavoid.data import (
    DATA_ENV,
    DataError,
    Recording,
    default_data_dir,
    default_data_files,
    load_ethucy,
    resolve_data_file,
)

REPO_ROOT = Path(__file__).resolve().parents[1]
REAL_DIR = REPO_ROOT.parent / "shared" / "data" / "ethucy"


def write(tmp_path: Path, text: str, name: str = "scene.txt") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


# --- parsing ------------------------------------------------------------------------------


def test_parses_rows_in_any_order_tabs_and_spaces(tmp_path: Path) -> None:
    p = write(
        tmp_path,
        "10\t1.0\t1.5\t-2.0\n0   1.0   0.5   -1.0\n\n0\t2.0\t3.0\t4.0\n20.0 1.0 2.5 -3.0\n",
    )
    rec = load_ethucy(p)
    assert isinstance(rec, Recording)
    assert rec.name == "scene"
    assert rec.path == p
    assert rec.frame_step == 10
    assert rec.dt == pytest.approx(0.4)
    assert [t.ped_id for t in rec.tracks] == [1, 2]
    assert all(isinstance(t.ped_id, int) for t in rec.tracks)
    t1 = rec.tracks[0]
    np.testing.assert_array_equal(t1.frames, [0, 10, 20])
    np.testing.assert_allclose(t1.positions, [[0.5, -1.0], [1.5, -2.0], [2.5, -3.0]])
    np.testing.assert_array_equal(t1.line_numbers, [2, 1, 5])
    assert rec.num_pedestrians == 2
    assert rec.num_rows == 4


def test_non_integral_ids_are_kept(tmp_path: Path) -> None:
    rec = load_ethucy(write(tmp_path, "0 1.5 0 0\n10 1.5 1 0\n"))
    assert rec.tracks[0].ped_id == 1.5


def test_frame_step_is_inferred_from_consecutive_frames_of_one_pedestrian(tmp_path: Path) -> None:
    # Pedestrian 1: steps 6, 6, 6; pedestrian 2 starts 12 later: step stays 6, not 12.
    p = write(tmp_path, "0 1 0 0\n6 1 1 0\n12 1 2 0\n18 1 3 0\n12 2 5 5\n30 2 6 6\n")
    with pytest.warns(UserWarning, match="frame step 6"):
        rec = load_ethucy(p)
    assert rec.frame_step == 6
    # 12 -> 30 is a gap for pedestrian 2: two tracks of one row each.
    assert [(t.ped_id, len(t)) for t in rec.tracks] == [(1, 4), (2, 1), (2, 1)]


def test_dt_follows_the_frame_step_on_the_standard_clock(tmp_path: Path) -> None:
    # 10 frame numbers are 0.4 s: a copy that keeps every other annotation is at 0.8 s,
    # and says what it assumed; the standard step is silent.
    with pytest.warns(UserWarning, match=r"frame step 20, not 10: assuming 0\.8 s"):
        rec = load_ethucy(write(tmp_path, "0 1 0 0\n20 1 1 0\n40 1 2 0\n"))
    assert rec.frame_step == 20
    assert rec.dt == pytest.approx(0.8)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert load_ethucy(write(tmp_path, "0 1 0 0\n10 1 1 0\n")).dt == pytest.approx(0.4)
        # A given dt wins and needs no warning.
        given = load_ethucy(write(tmp_path, "0 1 0 0\n1 1 1 0\n2 1 2 0\n"), dt=0.4)
    assert (given.frame_step, given.dt) == (1, 0.4)


def test_explicit_frame_step_and_dt(tmp_path: Path) -> None:
    rec = load_ethucy(write(tmp_path, "0 1 0 0\n5 1 1 0\n10 1 2 0\n"), frame_step=5, dt=0.2)
    assert rec.frame_step == 5
    assert rec.dt == 0.2
    assert len(rec.tracks) == 1


# --- gaps ---------------------------------------------------------------------------------


def test_gap_ends_the_track_and_starts_a_new_one(tmp_path: Path) -> None:
    rows = [
        (0, 1, 0.0, 0.0),
        (10, 1, 1.0, 0.0),
        (20, 1, 2.0, 0.0),
        # frames 30, 40 missing for pedestrian 1 -> gap
        (50, 1, 5.0, 0.0),
        (60, 1, 6.0, 0.0),
        (10, 2, 0.0, 1.0),
        (20, 2, 0.0, 2.0),
        (30, 2, 0.0, 3.0),
        (40, 2, 0.0, 4.0),
    ]
    p = write(tmp_path, "".join(f"{f} {i} {x} {y}\n" for f, i, x, y in rows))
    rec = load_ethucy(p)
    assert rec.frame_step == 10
    summary = [(t.ped_id, t.frames.tolist()) for t in rec.tracks]
    assert summary == [(1, [0, 10, 20]), (2, [10, 20, 30, 40]), (1, [50, 60])]
    np.testing.assert_allclose(rec.tracks[2].positions, [[5.0, 0.0], [6.0, 0.0]])
    assert rec.num_pedestrians == 2
    # Nothing interpolated: the rows are exactly the file's.
    assert rec.num_rows == len(rows)


def test_positions_by_frame_dense_form(tmp_path: Path) -> None:
    p = write(tmp_path, "0 1 0 0\n10 1 1 0\n40 1 4 0\n50 1 5 0\n10 2 7 7\n")
    rec = load_ethucy(p)
    frames, pos, present = rec.positions_by_frame()
    np.testing.assert_array_equal(frames, [0, 10, 20, 30, 40, 50])
    np.testing.assert_array_equal(rec.frames_array(), frames)
    assert pos.shape == (6, 3, 2)
    # Columns follow rec.tracks: ped 1 [0, 10], ped 2 [10], ped 1 [40, 50].
    assert [t.ped_id for t in rec.tracks] == [1, 2, 1]
    np.testing.assert_array_equal(
        present,
        [
            [True, False, False],
            [True, True, False],
            [False, False, False],
            [False, False, False],
            [False, False, True],
            [False, False, True],
        ],
    )
    np.testing.assert_allclose(pos[1, 1], [7.0, 7.0])
    np.testing.assert_allclose(pos[5, 2], [5.0, 0.0])
    assert np.all(np.isnan(pos[~present]))
    assert np.all(np.isfinite(pos[present]))


# --- errors -------------------------------------------------------------------------------


def test_missing_file_says_where_to_put_the_data(tmp_path: Path) -> None:
    with pytest.raises(DataError) as exc:
        load_ethucy(tmp_path / "nope.txt")
    msg = str(exc.value)
    assert "nope.txt" in msg and "not found" in msg and DATA_ENV in msg
    assert "\n" not in msg
    assert isinstance(exc.value, ValueError)


def test_directory_is_rejected(tmp_path: Path) -> None:
    with pytest.raises(DataError, match="directory"):
        load_ethucy(tmp_path)


@pytest.mark.parametrize(
    ("text", "line", "fragments"),
    [
        ("0 1 0 0\n10 1 1.0\n", 2, ["4 columns", "got 3"]),
        ("0 1 0 0\n10 1 1 0 7\n", 2, ["4 columns", "got 5"]),
        ("0 1 0 0\n\n10 1 abc 0\n", 3, ["x", "not a number", "'abc'"]),
        ("0 1 0 0\n10 1 1 0\n20 one 2 0\n", 3, ["pedestrian_id", "not a number"]),
        ("ten 1 0 0\n", 1, ["frame", "not a number"]),
        ("0 1 0 0\n10 1 nan 0\n", 2, ["x", "not finite"]),
        ("0 1 0 0\n10 1 0 -inf\n", 2, ["y", "not finite"]),
        ("0 1 0 0\n10.5 1 0 0\n", 2, ["frame", "not an integer"]),
        ("0 1 0 0\n10 1 1 0\n0 2 5 5\n10 1 9 9\n", 4, ["duplicate", "frame 10", "line 2"]),
        ("0 1 0 0\n10 1 1 0\n20 1 2 0\n25 2 0 0\n", 4, ["not on the frame grid", "25"]),
    ],
)
def test_malformed_rows_name_file_line_and_problem(
    tmp_path: Path, text: str, line: int, fragments: list[str]
) -> None:
    p = write(tmp_path, text, name="bad_scene.txt")
    with pytest.raises(DataError) as exc:
        load_ethucy(p)
    msg = str(exc.value)
    assert "bad_scene.txt" in msg
    assert f"line {line}:" in msg
    for fragment in fragments:
        assert fragment in msg
    assert "\n" not in msg


@pytest.mark.parametrize("text", ["", "\n\n   \n", "# only a comment\n"])
def test_empty_file_is_an_error(tmp_path: Path, text: str) -> None:
    with pytest.raises(DataError, match="empty"):
        load_ethucy(write(tmp_path, text, name="empty.txt"))


def test_bad_parameters(tmp_path: Path) -> None:
    p = write(tmp_path, "0 1 0 0\n")
    with pytest.raises(DataError, match="frame_step"):
        load_ethucy(p, frame_step=0)
    with pytest.raises(DataError, match="dt"):
        load_ethucy(p, dt=float("nan"))


# --- default location ---------------------------------------------------------------------


def test_default_data_dir_beside_the_repository(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(DATA_ENV, raising=False)
    assert default_data_dir().resolve() == REAL_DIR.resolve()


def test_env_variable_overrides_default(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    write(tmp_path, "0 1 0 0\n10 1 1 1\n", name="b.txt")
    write(tmp_path, "0 1 0 0\n", name="a.txt")
    write(tmp_path, "not data", name="notes.md")
    monkeypatch.setenv(DATA_ENV, str(tmp_path))
    assert default_data_dir() == tmp_path
    assert [p.name for p in default_data_files()] == ["a.txt", "b.txt"]
    # A bare name is looked up there when it is not in the working directory.
    monkeypatch.chdir(tmp_path.parent)
    assert resolve_data_file("b.txt") == tmp_path / "b.txt"
    assert len(load_ethucy("b.txt").tracks[0]) == 2
    with pytest.raises(DataError) as exc:
        load_ethucy("c.txt")
    assert str(tmp_path) in str(exc.value) and DATA_ENV in str(exc.value)


def test_env_variable_pointing_to_missing_dir(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(DATA_ENV, str(tmp_path / "missing"))
    assert default_data_files() == []


# --- the real files -----------------------------------------------------------------------

REAL = {
    # file: (pedestrians, distinct annotated frames) from shared/data/ethucy/README.md
    "biwi_eth.txt": (360, 876),
    "biwi_hotel.txt": (389, 1168),
    "crowds_zara01.txt": (148, 872),
}


@pytest.mark.parametrize("name", sorted(REAL))
def test_real_files_match_the_readme(name: str) -> None:
    path = REAL_DIR / name
    if not path.is_file():
        pytest.skip(f"ETH/UCY data not available: {path} (see SPEC §2.3; set {DATA_ENV})")
    rec = load_ethucy(path)
    peds, frames = REAL[name]
    assert rec.frame_step == 10
    assert rec.num_pedestrians == peds
    _, _, present = rec.positions_by_frame()
    assert int(present.any(axis=1).sum()) == frames
    assert rec.num_rows == sum(1 for line in path.read_text().splitlines() if line.strip())
