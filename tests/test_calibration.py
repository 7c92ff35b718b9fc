"""The calibrated region model: formula, fit, evaluation, CLI (fit, predict --model)."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner
from walkers import write_walkers

from probavoid.calibration import (
    FIT_START,
    CalibratedModel,
    SceneScale,
    calibrated_covariance,
    calibrated_region,
    evaluate_model,
    fit_calibration,
    gaussian_nll,
    loso_calibration,
    nelder_mead,
    online_scene_scales,
    scene_scales,
)
from probavoid.cli import app
from probavoid.data.ethucy import load_ethucy
from probavoid.evaluate import prediction_windows_at


def write_file(tmp_path: Path, seed: int = 0, peds: int = 12, frames: int = 40) -> Path:
    return write_walkers(tmp_path, seed, peds, frames, stem="synthetic")


def test_static_obstacle_gets_floor_and_growth_only() -> None:
    m = CalibratedModel(floor=0.05, growth=0.1, growth_power=2.0, residual_horizons=0, scale=1.0)
    cov = calibrated_covariance(np.zeros((1, 2)), [1, 2], dt=0.5, model=m)
    expected = [0.05**2 + 0.01 * t**2 for t in (0.5, 1.0)]
    np.testing.assert_allclose(cov[:, 0, 0], expected)
    np.testing.assert_allclose(cov[:, 0, 1], 0.0)


def test_speed_term_is_along_the_heading() -> None:
    m = CalibratedModel(
        floor=0.0,
        noise_gain=0.0,
        growth=0.0,
        accel_gain=0.0,
        speed_gain=0.1,
        speed_power=2.0,
        speed_time_power=2.0,
        cross_ratio=0.25,
        residual_horizons=0,
        scale=1.0,
    )
    hist = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])  # 1 m/s along x, dt = 1
    cov = calibrated_covariance(hist, 3, dt=1.0, model=m)
    along = 0.01 * 1.0 * 9.0
    np.testing.assert_allclose(cov, [[along, 0.0], [0.0, 0.25 * along]], atol=1e-15)


def test_noise_term_follows_second_differences() -> None:
    m = CalibratedModel(
        floor=0.0,
        noise_gain=1.0,
        noise_power=2.0,
        speed_gain=0.0,
        growth=0.0,
        accel_gain=0.0,
        residual_horizons=0,
        scale=1.0,
    )
    hist = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.2], [3.0, 0.0]])
    # second differences (0, 0.2), (0, -0.4): second moment yy = (0.04 + 0.16) / 2 = 0.1
    cov = calibrated_covariance(hist, 2, dt=1.0, model=m)
    np.testing.assert_allclose(cov, [[0.0, 0.0], [0.0, 0.4]], atol=1e-15)


def test_covariance_batches_and_is_positive_definite() -> None:
    rng = np.random.default_rng(1)
    hist = rng.normal(size=(3, 4, 9, 2)).cumsum(axis=-2)
    cov = calibrated_covariance(hist, np.arange(1, 13), dt=0.4)
    assert cov.shape == (3, 4, 12, 2, 2)
    assert np.all(np.linalg.eigvalsh(cov) > 0)
    single = calibrated_covariance(hist[1, 2], np.arange(1, 13), dt=0.4)
    np.testing.assert_allclose(cov[1, 2], single)


def test_region_is_centred_on_eq_1() -> None:
    hist = np.array([[0.0, 0.0], [0.4, 0.1]])
    r = calibrated_region(hist, horizon=3, dt=0.4)
    np.testing.assert_allclose(r.mean, [1.6, 0.4])
    assert r.k == 2.0


def test_bad_horizon_and_dt_are_named() -> None:
    with pytest.raises(ValueError, match="horizons"):
        calibrated_covariance(np.zeros((3, 2)), [0], dt=0.4)
    with pytest.raises(ValueError, match="dt"):
        calibrated_covariance(np.zeros((3, 2)), [1], dt=-1.0)
    with pytest.raises(ValueError, match="floor"):
        CalibratedModel(floor=-1.0)


def test_nll_is_infinite_only_for_singular_covariances() -> None:
    nll = gaussian_nll(np.array([[0.0, 0.0], [1.0, 0.0]]), np.stack([np.eye(2), np.zeros((2, 2))]))
    assert nll[0] == pytest.approx(math.log(2 * math.pi))
    assert nll[1] == math.inf


def test_nelder_mead_finds_a_quadratic_minimum() -> None:
    x, fx, evals = nelder_mead(lambda p: float(np.sum((p - [1.0, -2.0]) ** 2)), [0.0, 0.0])
    np.testing.assert_allclose(x, [1.0, -2.0], atol=1e-4)
    assert fx < 1e-8 and evals > 0


def test_fit_improves_calibration_on_synthetic_walkers(tmp_path: Path) -> None:
    path = write_file(tmp_path)
    start = CalibratedModel(noise_gain=0.01, speed_gain=0.01, growth=0.001, accel_gain=0.0)
    res = fit_calibration(
        [path], start=start, parameters=("noise_gain", "speed_gain"), max_evals=150
    )
    nominal = 1 - math.exp(-2)
    # the fit fits the offline model: compare it without the online scene adaptation
    before = evaluate_model(path, "calibrated", calibration=start)["coverage_offline"]
    after = res.coverage["synthetic0"]
    gap_before = max(abs(before[h] - nominal) for h in before)
    gap_after = max(abs(after[h] - nominal) for h in after)
    assert gap_after < gap_before
    assert gap_after < 0.1


def test_fit_rejects_unknown_parameters(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="cannot fit"):
        fit_calibration([write_file(tmp_path)], parameters=("nope",))


def test_paper_model_keeps_the_reference_coverage(tmp_path: Path) -> None:
    from probavoid.evaluate import evaluate_prediction

    path = write_file(tmp_path)
    paper = evaluate_model(path, "paper")
    assert paper["coverage"] == evaluate_prediction(path)["coverage"]
    cal = evaluate_model(path, "calibrated")
    assert cal["ade"] == paper["ade"] and cal["fde"] == paper["fde"]
    assert set(cal["coverage"]) == {str(h) for h in range(1, 13)}
    assert math.isfinite(cal["nll"]) and cal["singular_fraction"] == 0.0


def test_cli_predict_model_json_and_plot(tmp_path: Path) -> None:
    path = write_file(tmp_path)
    png = tmp_path / "cal.png"
    res = CliRunner().invoke(
        app, ["predict", "--data", str(path), "--model", "calibrated", "--json", "--plot", str(png)]
    )
    assert res.exit_code == 0, res.output
    obj = json.loads(res.stdout)
    assert obj["model"] == "calibrated" and "nll" in obj and "12" in obj["coverage"]
    assert png.stat().st_size > 1000


def test_cli_predict_takes_the_interval_from_the_frame_step(tmp_path: Path) -> None:
    # The same positions annotated every 20 frames are 0.8 s apart on the standard clock:
    # predict says so (dt, one warning line); told --dt 0.4 it is the step-10 file again.
    ten = write_file(tmp_path)
    twenty = tmp_path / "every20.txt"
    twenty.write_text(
        "".join(f"{2 * int(r.split()[0])}\t" + r.split(None, 1)[1] + "\n"
                for r in ten.read_text().splitlines())
    )  # fmt: skip

    def run(*extra: str) -> tuple[dict[str, Any], str]:
        res = CliRunner().invoke(app, ["predict", "--model", "calibrated", "--json", *extra])
        assert res.exit_code == 0, res.output
        return json.loads(res.stdout), res.stderr

    base, quiet = run("--data", str(ten))
    slow, warned = run("--data", str(twenty))
    told, _ = run("--data", str(twenty), "--dt", "0.4")
    assert (base["dt"], slow["dt"]) == (0.4, 0.8)
    assert quiet == ""
    assert warned.count("\n") == 1 and warned.startswith("warning: every20.txt: frame step 20")
    assert told["coverage"] == base["coverage"] and told["nll"] == base["nll"]
    assert slow["ade"] == base["ade"]  # the positions are the same
    assert slow["nll"] != base["nll"]  # the region's clock is not


def test_cli_predict_unknown_model_is_one_line(tmp_path: Path) -> None:
    res = CliRunner().invoke(app, ["predict", "--data", str(write_file(tmp_path)), "--model", "x"])
    assert res.exit_code == 2
    assert "--model" in res.output and "Traceback" not in res.output


def test_cli_fit_prints_the_model(tmp_path: Path) -> None:
    path = write_file(tmp_path)
    res = CliRunner().invoke(app, ["fit", "--data", str(path), "--max-evals", "40", "--json"])
    assert res.exit_code == 0, res.output
    obj = json.loads(res.stdout)
    assert set(obj["model"]) >= {"floor", "noise_gain", "speed_gain", "growth"}
    assert "synthetic0" in obj["coverage"]


def test_adaptation_scales_by_the_tracks_own_one_step_residuals() -> None:
    # Σ_0 = I (floor 1, nothing else); past one-step residuals = second differences.
    m = CalibratedModel(
        floor=1.0,
        noise_gain=0.0,
        speed_gain=0.0,
        growth=0.0,
        accel_gain=0.0,
        residual_horizons=1,
        prior_strength=2.0,
        scale=3.0,
    )
    hist = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.2], [3.0, 0.0]])
    # residuals (0, 0.2), (0, -0.4): sum of m^2 = 0.2; λ = (2 + 0.2) / (2 + 2 * 2) = 0.3667
    cov = calibrated_covariance(hist, [1, 5], dt=1.0, model=m)
    np.testing.assert_allclose(cov, np.broadcast_to(3.0 * (2.2 / 6.0) * np.eye(2), (2, 2, 2)))
    off = calibrated_covariance(hist, [1, 5], dt=1.0, model=m.base())
    np.testing.assert_allclose(off, np.broadcast_to(np.eye(2), (2, 2, 2)))


def test_longer_residuals_enter_only_from_their_horizon_on() -> None:
    m = CalibratedModel(
        floor=1.0,
        noise_gain=0.0,
        speed_gain=0.0,
        growth=0.0,
        accel_gain=0.0,
        residual_horizons=2,
        prior_strength=1.0,
        scale=1.0,
    )
    hist = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 1.0]])
    # 1-step residuals (0, 0), (0, 1); the 2-step one predicts r_3 from r_0, r_1: (0, 1)
    cov = calibrated_covariance(hist, [1, 2, 3], dt=1.0, model=m)
    np.testing.assert_allclose(cov[:, 0, 0], [(1 + 1) / (1 + 4), (1 + 2) / (1 + 6), 3 / 7])


def test_erratic_track_gets_a_wider_region_than_a_smooth_one() -> None:
    t = np.arange(8.0)
    smooth = np.stack([0.5 * t, 0 * t], axis=-1)
    erratic = smooth + np.array(
        [[0, 0], [0, 0.1], [0, -0.1], [0, 0.1], [0, -0.1], [0, 0.1], [0, -0.1], [0, 0]]
    )
    erratic[-1] = erratic[-2] + (smooth[-1] - smooth[-2])  # same last velocity
    c_s = calibrated_covariance(smooth, 4, dt=0.4)
    c_e = calibrated_covariance(erratic, 4, dt=0.4)
    assert np.linalg.det(c_e) > 4 * np.linalg.det(c_s)


def test_static_person_keeps_a_calibrated_floor() -> None:
    m = CalibratedModel()
    cov = calibrated_covariance(np.ones((8, 2)), np.arange(1, 13), dt=0.4, model=m)
    base = calibrated_covariance(np.ones((8, 2)), np.arange(1, 13), dt=0.4, model=m.base())
    n = 6  # one-step residuals in 8 positions
    factor = m.scale * m.prior_strength / (m.prior_strength + 2 * n)
    np.testing.assert_allclose(cov, factor * base)
    assert np.all(np.linalg.eigvalsh(cov) > 1e-5)
    assert np.all(np.diff(cov[:, 0, 0]) > 0)  # grows with the horizon (may start walking)


@pytest.mark.parametrize("length", [1, 2, 3, 8, 30])
def test_outputs_are_finite_symmetric_psd_for_any_history(length: int) -> None:
    rng = np.random.default_rng(length)
    hist = np.concatenate(
        [
            rng.normal(size=(5, length, 2)).cumsum(axis=-2),
            np.zeros((1, length, 2)),  # static
            np.broadcast_to(np.arange(length)[:, None] * [0.4, 0.0], (1, length, 2)),  # exact CV
            1e6 * rng.normal(size=(1, length, 2)),  # wild
        ]
    )
    cov = calibrated_covariance(hist, np.arange(1, 13), dt=0.4)
    assert cov.shape == (8, 12, 2, 2) and np.all(np.isfinite(cov))
    np.testing.assert_array_equal(cov, np.swapaxes(cov, -1, -2))
    assert np.all(np.linalg.eigvalsh(cov) > 0)


def test_bad_adaptation_parameters_are_named() -> None:
    with pytest.raises(ValueError, match="residual_horizons"):
        CalibratedModel(residual_horizons=-1)
    with pytest.raises(ValueError, match="prior_strength"):
        CalibratedModel(prior_strength=0.0)
    with pytest.raises(ValueError, match="cannot fit"):
        fit_calibration([Path("x")], parameters=("residual_horizons",))


DEV = Path(__file__).resolve().parents[2] / "shared" / "data" / "ethucy"
DEV_FILES = sorted(DEV.glob("*.txt")) if DEV.is_dir() else []


@pytest.mark.skipif(not DEV_FILES, reason="development scenes not available")
@pytest.mark.parametrize("path", DEV_FILES, ids=lambda p: p.stem)
def test_defaults_are_calibrated_on_each_development_scene(path: Path) -> None:
    from probavoid.evaluate import evaluate_prediction

    res = evaluate_model(path, "calibrated")
    for h in ("1", "4", "8", "12"):
        assert abs(res["coverage"][h] - res["nominal"]) <= 0.03, (h, res["coverage"][h])
    ref = evaluate_prediction(path)  # the mean is eq (1): ADE/FDE unchanged
    assert res["ade"] == ref["ade"] and res["fde"] == ref["fde"]
    assert math.isfinite(res["nll"])


def test_defaults_come_from_fit_start() -> None:
    d, s = CalibratedModel().to_dict(), FIT_START.to_dict()
    from probavoid.calibration import FIT_PARAMETERS

    assert {k for k in d if d[k] != s[k]} <= set(FIT_PARAMETERS)


def test_loso_scores_each_scene_with_a_model_fitted_without_it(tmp_path: Path) -> None:
    a, b = write_file(tmp_path, seed=0), write_file(tmp_path, seed=1)
    res = loso_calibration([a, b], parameters=("scale",), max_evals=40)
    assert set(res.held_out) == {"synthetic0", "synthetic1"}
    only_b = fit_calibration([b], parameters=("scale",), max_evals=40).model
    assert res.models["synthetic0"] == only_b
    assert (
        res.held_out["synthetic0"]["coverage"]
        == evaluate_model(a, "calibrated", calibration=only_b)["coverage"]
    )
    with pytest.raises(ValueError, match="at least two"):
        loso_calibration([a])


def test_cli_fit_loso_json(tmp_path: Path) -> None:
    a, b = write_file(tmp_path, seed=0), write_file(tmp_path, seed=1)
    res = CliRunner().invoke(
        app, ["fit", "--data", str(a), "--data", str(b), "--max-evals", "20", "--loso", "--json"]
    )
    assert res.exit_code == 0, res.output
    obj = json.loads(res.stdout)
    assert set(obj["loso"]) == {"synthetic0", "synthetic1"}
    assert set(obj["loso"]["synthetic1"]["coverage"]) == {str(h) for h in range(1, 13)}
    res = CliRunner().invoke(
        app, ["fit", "--data", str(a), "--data", str(b), "--max-evals", "20", "--loso"]
    )
    assert res.exit_code == 0 and "Leave-one-scene-out" in res.output


# --- online scene adaptation ---------------------------------------------------------------

NOMINAL = 1 - math.exp(-2)


def write_staggered(tmp_path: Path, noise: float = 0.02, seed: int = 0, peds: int = 80) -> Path:
    """Walkers entering one after another (every 4 frames), 30 annotations each: windows are
    made all along the recording, so the online scale has something to learn from."""
    rng = np.random.default_rng(seed)
    lines = []
    for pid in range(peds):
        heading = rng.uniform(0, 2 * np.pi)
        p = rng.uniform(-5, 5, 2)
        for f in range(4 * pid, 4 * pid + 30):
            heading += rng.normal(0, 0.05)
            p = p + 0.48 * np.array([np.cos(heading), np.sin(heading)])
            q = p + rng.normal(0, noise, 2)
            lines.append(f"{10 * f}\t{pid}\t{q[0]:.5f}\t{q[1]:.5f}")
    path = tmp_path / f"staggered{seed}.txt"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_scene_scale_ignores_everything_after_the_prediction(tmp_path: Path) -> None:
    path = write_staggered(tmp_path)
    rec = load_ethucy(path)
    _, made = prediction_windows_at(rec)
    cut = int(np.median(made))
    full = scene_scales(rec)
    # positions after the cut replaced by nonsense: predictions up to the cut keep their scale
    rows = [line.split("\t") for line in path.read_text().splitlines()]
    rng = np.random.default_rng(1)
    wild = [
        r if int(r[0]) <= cut else [r[0], r[1], *(f"{v:.3f}" for v in rng.normal(0, 9, 2))]
        for r in rows
    ]
    other = tmp_path / "wild.txt"
    other.write_text("\n".join("\t".join(r) for r in wild) + "\n")
    perturbed = scene_scales(other)
    before = made <= cut
    np.testing.assert_array_equal(perturbed[before], full[before])
    assert not np.array_equal(perturbed[~before], full[~before])  # the test can see a change
    # the rows after the cut removed: the windows complete by then get the same scales
    other.write_text("\n".join("\t".join(r) for r in rows if int(r[0]) <= cut) + "\n")
    kept = made + 12 * rec.frame_step <= cut
    np.testing.assert_array_equal(scene_scales(other), full[kept])


def test_cold_start_is_the_offline_model(tmp_path: Path) -> None:
    path = write_staggered(tmp_path)
    rec = load_ethucy(path)
    _, made = prediction_windows_at(rec)
    s = scene_scales(rec)
    first_complete = made.min() + 12 * rec.frame_step
    assert np.all(s[made < first_complete] == 1.0) and np.any(s != 1.0)
    off = CalibratedModel().offline()
    assert not off.adapts and off.scene_prior is None
    np.testing.assert_array_equal(scene_scales(rec, off), 1.0)
    res = evaluate_model(rec, "calibrated", calibration=off)
    assert res["coverage"] == res["coverage_offline"] and res["nll"] == res["nll_offline"]
    # every prediction made before the first one completes: adapted = offline
    burst = write_file(tmp_path, peds=10, frames=20)
    res = evaluate_model(burst, "calibrated")
    assert res["coverage"] == res["coverage_offline"]


def test_adaptation_recovers_nominal_coverage_when_the_model_is_twice_too_narrow(
    tmp_path: Path,
) -> None:
    path = write_staggered(tmp_path)
    fitted = fit_calibration(
        [path], parameters=("floor", "growth", "growth_power", "scale"), max_evals=150
    ).model
    off = evaluate_model(path, "calibrated", calibration=fitted.offline())["coverage"]
    assert all(abs(c - NOMINAL) < 0.02 for c in off.values())  # calibrated offline
    narrow = dataclasses.replace(fitted, scale=fitted.scale / 4)  # the errors: twice its std
    res = evaluate_model(path, "calibrated", calibration=narrow)
    for h in ("1", "4", "8", "12"):
        assert res["coverage_offline"][h] < 0.5, h
        assert abs(res["coverage"][h] - NOMINAL) < 0.03, (h, res["coverage"][h])
        assert res["scene_scale"][h] == pytest.approx(4.0, rel=0.2)  # the variance ratio


def test_online_scale_learns_a_scores_distribution_twice_as_wide() -> None:
    rng = np.random.default_rng(0)
    n = 6000
    scores = 4.0 * rng.chisquare(2, size=(n, 3))  # errors of twice the model's std
    made = np.repeat(np.arange(n // 3), 3).astype(float)  # three predictions per step
    s = online_scene_scales(scores, made, made + 12, memory=75.0)
    assert np.mean(scores <= 4.0) < 0.45  # offline: 39 %
    np.testing.assert_allclose(np.mean(scores / s <= 4.0, axis=0), NOMINAL, atol=0.01)
    np.testing.assert_allclose(np.median(s[n // 2 :], axis=0), 4.0, rtol=0.15)


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(1, 60),
    delay=st.integers(1, 15),
    cut=st.integers(0, 40),
)
def test_online_scale_is_causal_positive_and_starts_at_one(
    seed: int, n: int, delay: int, cut: int
) -> None:
    rng = np.random.default_rng(seed)
    made = np.sort(rng.integers(0, 40, n)).astype(float)
    ready = made + delay
    scores = rng.exponential(2.0, (n, 2)) * rng.choice([0.1, 1.0, 30.0], (n, 1))
    s = online_scene_scales(scores, made, ready, memory=10.0, gain=0.05)
    assert np.all(np.isfinite(s)) and np.all(s > 0)
    assert np.all(s[made < ready.min()] == 1.0)
    later = ready > cut  # outcomes not yet observed at the cut may be anything
    changed = np.where(later[:, None], rng.exponential(50.0, scores.shape), scores)
    s2 = online_scene_scales(changed, made, ready, memory=10.0, gain=0.05)
    np.testing.assert_array_equal(s2[made <= cut], s[made <= cut])


def test_scene_parameters_and_time_order_are_checked() -> None:
    with pytest.raises(ValueError, match="scene_prior"):
        CalibratedModel(scene_prior=0.0)
    with pytest.raises(ValueError, match="scene_memory"):
        CalibratedModel(scene_memory=0.0)
    with pytest.raises(ValueError, match="scene_gain"):
        CalibratedModel(scene_gain=-1.0)
    assert CalibratedModel(scene_prior=None).to_dict()["scene_prior"] is None
    with pytest.raises(ValueError, match="ready"):
        online_scene_scales(np.ones((2, 1)), [0.0, 1.0], [1.0, 1.0])
    state = SceneScale(2)
    state.predict(5.0)
    with pytest.raises(ValueError, match="decrease"):
        state.predict(4.0)


def test_cli_predict_reports_adapted_and_offline_coverage(tmp_path: Path) -> None:
    path = write_staggered(tmp_path)
    run = CliRunner().invoke
    res = run(app, ["predict", "--data", str(path), "--model", "calibrated", "--json"])
    assert res.exit_code == 0, res.output
    obj = json.loads(res.stdout)
    assert set(obj["coverage_offline"]) == set(obj["coverage"]) and "nll_offline" in obj
    assert obj["coverage"] != obj["coverage_offline"]
    res = run(
        app, ["predict", "--data", str(path), "--model", "calibrated", "--no-adapt", "--json"]
    )
    off = json.loads(res.stdout)
    assert off["coverage"] == obj["coverage_offline"] and off["calibration"]["scene_prior"] is None
    res = run(app, ["predict", "--data", str(path), "--model", "calibrated"])
    assert res.exit_code == 0 and "offline" in res.output


@settings(max_examples=150, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(1, 5),
    length=st.integers(1, 24),
    horizons=st.integers(1, 16),
    dt=st.sampled_from([0.1, 0.25, 0.4]),
    scale=st.sampled_from([0.0, 0.01, 0.3, 1.5]),
    variant=st.sampled_from([{}, {"speed_power": 1.7, "noise_gain": 0.3, "accel_gain": 0.2,
                                  "cross_ratio": 0.4, "residual_horizons": 3},
                             {"speed_power": 0.5, "residual_horizons": 2}]),
)
def test_compiled_covariance_is_the_numpy_formula_bit_for_bit(
    seed, n, length, horizons, dt, scale, variant
):
    """calibrated_covariance runs compiled; the numpy functions (kept for the fit) give
    the same numbers exactly, for the shipped model and for others."""
    import probavoid.calibration as cal

    m = dataclasses.replace(cal.as_calibrated_model(None), **variant)
    rng = np.random.default_rng(seed)
    hist = np.cumsum(rng.normal(size=(n, length, 2)) * scale, axis=1) + rng.normal(size=(n, 1, 2))
    if length >= 3 and rng.random() < 0.2:
        hist[:, -2:] = hist[:, -3:-2]  # stopped
    hs = np.arange(1, horizons + 1, dtype=np.float64)
    got = cal.calibrated_covariance(hist, hs, dt, m)
    want = cal._adaptive_covariance(cal._track_features(hist, m, dt), hs, dt, m)
    assert got.shape == (n, horizons, 2, 2)
    from probavoid._vecmath import EXACT

    if EXACT:  # numpy's power reproduced (here)
        assert np.array_equal(got, want)
    else:
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-300)
