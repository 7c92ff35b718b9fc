"""ADE/FDE and coverage on hand-made recordings, and the reference figures on ETH/UCY."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from probavoid.data import DATA_ENV, DataError, load_ethucy
from probavoid.evaluate import (
    evaluate_prediction,
    nominal_coverage,
    prediction_windows,
    prediction_windows_at,
    window_tracks,
)

REAL_DIR = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "ethucy"


def write_tracks(tmp_path: Path, tracks: dict[int, list[tuple[int, float, float]]]) -> Path:
    lines = [f"{f}\t{pid}.0\t{x}\t{y}" for pid, rows in tracks.items() for f, x, y in rows]
    p = tmp_path / "hand.txt"
    p.write_text("\n".join(lines) + "\n")
    return p


def hand_recording(tmp_path: Path) -> Path:
    """Three pedestrians; only pedestrian 1 has full 20-frame windows (two of them).

    Pedestrian 1, 21 positions: x = t; y = 0 up to t = 7, then y = 0.5 (t - 7).
      * window t = 0..19: last two observed (6, 0), (7, 0) -> velocity (1, 0); true
        r_{7+h} = (7 + h, 0.5 h), predicted (7 + h, 0): error 0.5 h.
        ADE = 0.5 * mean(1..12) = 3.25, FDE = 0.5 * 12 = 6.
      * window t = 1..20: last two observed (7, 0), (8, 0.5) -> velocity (1, 0.5);
        predicted (8 + h, 0.5 + 0.5 h) = true. ADE = FDE = 0.
      Averages: ADE 1.625, FDE 3.0.
    Pedestrian 2: 19 positions -> no window.
    Pedestrian 3: 24 frames with a gap after the 12th -> pieces of 12 and 12, no window
      (a loader that ignored the gap would give 5).
    """
    ped1 = [(10 * t, float(t), 0.0 if t <= 7 else 0.5 * (t - 7)) for t in range(21)]
    ped2 = [(10 * t, 0.0, float(t)) for t in range(19)]
    ped3 = [(10 * t, -float(t), 1.0) for t in list(range(12)) + list(range(13, 25))]
    return write_tracks(tmp_path, {1: ped1, 2: ped2, 3: ped3})


def test_ade_fde_by_hand(tmp_path: Path) -> None:
    out = evaluate_prediction(hand_recording(tmp_path))
    assert out["windows"] == 2
    assert out["ade"] == pytest.approx(1.625, abs=1e-12)
    assert out["fde"] == pytest.approx(3.0, abs=1e-12)
    assert out["tracks"] == 4  # ped 1, ped 2, ped 3 in two pieces


def test_coverage_by_hand(tmp_path: Path) -> None:
    # Window 1: the last five observed movements are all (1, 0): zero covariance, the
    # region is the point mu, the truth is 0.5 h away -> outside. Window 2 is predicted
    # exactly -> inside. Coverage is 1/2 at every horizon.
    out = evaluate_prediction(hand_recording(tmp_path))
    assert set(out["coverage"]) == {str(h) for h in range(1, 13)}
    for h in range(1, 13):
        assert out["coverage"][str(h)] == pytest.approx(0.5)
    assert out["nominal"] == pytest.approx(1.0 - math.exp(-2.0))
    assert out["k"] == 2.0 and out["window"] == 5
    assert out["file"].endswith("hand.txt")
    json.dumps(out)  # JSON-ready


def test_one_track_gives_a_coverage_interval_without_spread(tmp_path: Path) -> None:
    # both windows are pedestrian 1's (track 0): the rate rests on one track
    rec = load_ethucy(hand_recording(tmp_path))
    np.testing.assert_array_equal(window_tracks(rec), [0, 0])
    out = evaluate_prediction(rec)
    assert out["coverage_ci95"] == {str(h): [0.5, 0.5] for h in range(1, 13)}


def test_window_tracks_follow_the_windows(tmp_path: Path) -> None:
    a = [(10 * t, float(t), 0.0) for t in range(22)]  # 3 windows
    b = [(10 * t, 0.0, 0.3 * t) for t in range(5)]  # none
    c = [(10 * t, 5.0, float(t) ** 1.5) for t in range(21)]  # 2
    rec = load_ethucy(write_tracks(tmp_path, {1: a, 2: b, 3: c}))
    tracks = window_tracks(rec)
    np.testing.assert_array_equal(tracks, [0, 0, 0, 2, 2])
    windows = prediction_windows(rec)
    for w, t in zip(windows, tracks, strict=True):
        pos = rec.tracks[t].positions
        assert any(np.array_equal(w, pos[i : i + 20]) for i in range(len(pos) - 19))
    out = evaluate_prediction(rec)
    for h, (lo, hi) in out["coverage_ci95"].items():
        assert lo <= out["coverage"][h] <= hi


def test_coverage_uses_the_region_scaled_by_h(tmp_path: Path) -> None:
    # obs_len 3, window 2: observed (0,0), (1,0), (2,1): movements (1,0), (1,1); their
    # population covariance is [[0, 0], [0, 0.25]] -> at k = 2 the region is a vertical
    # segment of half-length 2 * sqrt(h * 0.25) = sqrt(h) around mu = (2,1) + h (1,1).
    #   h = 1: mu (3, 2), half-length 1;      h = 2: mu (4, 3), half-length sqrt(2) = 1.414.
    # (with h^2 scaling the h = 2 half-length would be 2 and both futures would be inside)
    obs = [(0, 0.0, 0.0), (10, 1.0, 0.0), (20, 2.0, 1.0)]
    tracks = {
        1: obs + [(30, 3.0, 2.9), (40, 4.0, 3.0 + 1.40)],  # inside at h = 1 and h = 2
        2: obs + [(30, 3.0, 3.1), (40, 4.0, 3.0 + 1.43)],  # outside at both
        3: obs + [(30, 3.1, 2.0), (40, 4.0, 3.0 - 1.40)],  # off the segment at h = 1, in at 2
    }
    out = evaluate_prediction(write_tracks(tmp_path, tracks), obs_len=3, pred_len=2, window=2)
    assert out["windows"] == 3
    assert out["coverage"] == {"1": pytest.approx(1 / 3), "2": pytest.approx(2 / 3)}
    # Errors: h=1: 0.9, 1.1, 0.1; h=2: 1.4, 1.43, 1.4.
    assert out["ade"] == pytest.approx((0.9 + 1.1 + 0.1 + 1.4 + 1.43 + 1.4) / 6)
    assert out["fde"] == pytest.approx((1.4 + 1.43 + 1.4) / 3)


def test_selected_horizons_and_k(tmp_path: Path) -> None:
    out = evaluate_prediction(hand_recording(tmp_path), horizons=[12, 1, 1], k=1.0)
    assert list(out["coverage"]) == ["1", "12"]
    assert out["nominal"] == pytest.approx(1.0 - math.exp(-0.5))
    assert nominal_coverage(3.0) == pytest.approx(1.0 - math.exp(-4.5))


def test_accepts_a_recording(tmp_path: Path) -> None:
    rec = load_ethucy(hand_recording(tmp_path))
    assert evaluate_prediction(rec)["ade"] == pytest.approx(1.625)
    w = prediction_windows(rec)
    assert w.shape == (2, 20, 2)
    np.testing.assert_allclose(w[1, 0], [1.0, 0.0])
    np.testing.assert_allclose(w[1, -1], [20.0, 6.5])


def test_windows_know_the_frame_of_their_last_observation(tmp_path: Path) -> None:
    rec = load_ethucy(hand_recording(tmp_path))
    w, frames = prediction_windows_at(rec)
    np.testing.assert_array_equal(w, prediction_windows(rec))
    np.testing.assert_array_equal(frames, [70, 80])  # pedestrian 1, 8th and 9th annotation
    empty, none = prediction_windows_at(rec, 8, 40)
    assert empty.shape == (0, 48, 2) and none.shape == (0,)


def test_no_full_window_is_an_error(tmp_path: Path) -> None:
    p = write_tracks(tmp_path, {1: [(10 * t, float(t), 0.0) for t in range(19)]})
    with pytest.raises(DataError, match="no track has 20 consecutive"):
        evaluate_prediction(p)


def test_missing_file_is_a_data_error(tmp_path: Path) -> None:
    with pytest.raises(DataError, match=DATA_ENV):
        evaluate_prediction(tmp_path / "absent.txt")


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"obs_len": 1}, "obs_len"),
        ({"pred_len": 0}, "pred_len"),
        ({"window": 0}, "window"),
        ({"k": 0.0}, "k"),
        ({"k": float("nan")}, "k"),
        ({"horizons": [0]}, "horizons"),
        ({"horizons": [13]}, "horizons"),
        ({"horizons": []}, "horizons"),
    ],
)
def test_bad_parameters(tmp_path: Path, kwargs: dict[str, Any], name: str) -> None:
    with pytest.raises(ValueError, match=name):
        evaluate_prediction(hand_recording(tmp_path), **kwargs)


# --- reference figures (shared/data/ethucy/README.md) -------------------------------------

REFERENCE = {
    "biwi_eth.txt": (364, 1.075, 2.282),
    "biwi_hotel.txt": (1197, 0.319, 0.614),
    "crowds_zara01.txt": (2356, 0.427, 0.952),
}


@pytest.mark.parametrize("name", sorted(REFERENCE))
def test_reference_figures(name: str) -> None:
    path = REAL_DIR / name
    if not path.is_file():
        pytest.skip(f"ETH/UCY data not available: {path} (see SPEC §2.3; set {DATA_ENV})")
    windows, ade, fde = REFERENCE[name]
    out = evaluate_prediction(path)
    assert out["windows"] == windows
    assert out["ade"] == pytest.approx(ade, abs=1e-3)
    assert out["fde"] == pytest.approx(fde, abs=1e-3)
    cov = out["coverage"]
    assert set(cov) == {str(h) for h in range(1, 13)}
    assert all(0.0 <= v <= 1.0 for v in cov.values())
    # The paper's region is over-confident on real pedestrians, and more so further out.
    assert cov["12"] < cov["1"] < out["nominal"]
    # its interval resamples whole tracks: it holds the estimate, and it is wider than
    # if the overlapping windows were independent trials
    ci = out["coverage_ci95"]
    for h in cov:
        assert ci[h][0] <= cov[h] <= ci[h][1]
    binomial = 2 * 1.96 * math.sqrt(cov["4"] * (1 - cov["4"]) / windows)
    assert ci["4"][1] - ci["4"][0] > binomial


def test_the_calibrated_interval_is_that_of_the_adapted_coverage() -> None:
    from probavoid.calibration import evaluate_model

    path = REAL_DIR / "biwi_eth.txt"
    if not path.is_file():
        pytest.skip(f"ETH/UCY data not available: {path} (see SPEC §2.3; set {DATA_ENV})")
    adapted = evaluate_model(path, "calibrated")
    paper = evaluate_model(path, "paper")
    assert adapted["coverage_ci95"] != paper["coverage_ci95"]
    for h, cov in adapted["coverage"].items():
        lo, hi = adapted["coverage_ci95"][h]
        assert lo <= cov <= hi and hi - lo > 0.03  # 364 windows of 44 tracks: wide
        assert not lo <= paper["coverage"][h] <= hi
