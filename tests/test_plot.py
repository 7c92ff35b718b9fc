"""Figures and the paper reproduction: files written, and drawn things that mean what they say."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from typing import Any

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle
from PIL import Image

from probavoid import plot as P
from probavoid.region import DegenerateRegionError, PredictionRegion, predict_region
from probavoid.reproduce import FIGURE_FILES, reproduce_paper
from probavoid.scenarios.paper import PATTERNS, paper_scenario
from probavoid.sim.engine import EpisodeResult, simulate

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _episode(pattern: str, seed: int = 0, max_steps: int = 100) -> EpisodeResult:
    sc = dataclasses.replace(paper_scenario(pattern, max_steps), stop_on_collision=False)
    return simulate(sc, "paper", seed=seed)


def _is_png(path: Path) -> bool:
    return path.is_file() and path.stat().st_size > 1000 and path.read_bytes()[:8] == PNG_MAGIC


def _region_artist(fig: Figure) -> Line2D:
    lines = [a for a in fig.axes[0].get_lines() if a.get_gid() == P.GID_REGION]
    assert len(lines) == 1
    return lines[0]


def _assert_map_axes(fig: Figure) -> None:
    for ax in fig.axes:
        if ax.get_label() == "<colorbar>":
            continue
        assert ax.get_xlabel() == "x [m]" and ax.get_ylabel() == "y [m]"
        assert ax.get_aspect() == 1.0
        assert any(g.get_visible() for g in ax.get_xgridlines())
        assert ax.get_legend() is not None or fig.legends


@pytest.fixture(scope="module")
def linear() -> EpisodeResult:
    return _episode("linear")


@pytest.fixture(scope="module")
def random_heading() -> EpisodeResult:
    return _episode("random-heading")


def test_density_figure_is_written_and_its_ellipse_is_the_region_boundary(tmp_path: Path) -> None:
    region = PredictionRegion(np.array([5.0, 4.0]), np.array([[0.04, 0.01], [0.01, 0.02]]))
    fig = P.plot_density(region)
    top = fig.axes[1]
    (line,) = [a for a in top.get_lines() if a.get_gid() == P.GID_REGION]
    np.testing.assert_allclose(line.get_xydata(), region.boundary(200))
    assert top.get_xlabel() == "x [m]" and top.get_ylabel() == "y [m]"
    assert _is_png(P.save(fig, tmp_path / "d.png"))


def test_density_of_a_degenerate_region_is_refused_clearly() -> None:
    with pytest.raises(DegenerateRegionError, match="degenerate"):
        P.plot_density(PredictionRegion(np.zeros(2), np.zeros((2, 2))))


def test_closest_approach_is_the_episodes_swept_min_distance() -> None:
    for pattern in ("linear", "random", "multi"):
        res = _episode(pattern)
        ca = P.closest_approach(res)
        assert ca.distance == pytest.approx(res.min_distance, abs=1e-9)
        assert np.linalg.norm(ca.robot - ca.obstacle_pos) == pytest.approx(ca.distance)
        assert 0.0 <= ca.t <= 1.0


def test_episode_figure_draws_both_bodies_with_true_radii_at_closest_approach(
    linear: EpisodeResult, tmp_path: Path
) -> None:
    fig = P.plot_episode(linear)
    ca = P.closest_approach(linear)
    discs = [p for p in fig.axes[0].patches if isinstance(p, Circle)]
    centres = sorted((tuple(np.round(d.center, 9)), d.radius) for d in discs)
    expected = sorted(
        [(tuple(np.round(ca.robot, 9)), 0.3), (tuple(np.round(ca.obstacle_pos, 9)), 0.3)]
    )
    assert centres == expected
    assert "collision" in fig.axes[0].get_title()
    assert any("overlap" in t.get_text() for leg in fig.legends for t in leg.get_texts())
    _assert_map_axes(fig)
    assert _is_png(P.save(fig, tmp_path / "ep.png"))


def test_obstacle_paths_figure_draws_only_the_requested_samples(linear: EpisodeResult) -> None:
    fig = P.plot_obstacle_paths(linear.tracks, upto=linear.steps)
    path = fig.axes[0].get_lines()[0]
    assert len(path.get_xdata()) == linear.steps + 1
    _assert_map_axes(fig)


def test_region_at_closest_draws_the_predicted_region_ellipse(
    random_heading: EpisodeResult,
) -> None:
    fig = P.plot_region_at_closest(random_heading, window=5, k=2.0)
    ca = P.closest_approach(random_heading)
    # What the planner saw at that step: the obstacle's positions up to it.
    history = random_heading.tracks.positions[: ca.step + 1, ca.obstacle]
    region = predict_region(history, window=5, k=2.0)
    assert float(region.semi_axes()[1]) > 0  # a real ellipse in this episode
    np.testing.assert_allclose(_region_artist(fig).get_xydata(), region.boundary(200))
    xd = [a for a in fig.axes[0].get_lines() if a.get_label().startswith("X_d")]
    np.testing.assert_allclose(
        xd[0].get_xydata()[0], region.nearest_point(random_heading.robot[ca.step])
    )
    _assert_map_axes(fig)


def test_region_at_closest_in_linear_motion_draws_the_point_and_says_so(
    linear: EpisodeResult,
) -> None:
    fig = P.plot_region_at_closest(linear)
    ca = P.closest_approach(linear)
    region = predict_region(linear.tracks.positions[: ca.step + 1, ca.obstacle])
    np.testing.assert_allclose(_region_artist(fig).get_xydata()[0], region.mean)
    text = " ".join(t.get_text() for t in fig.axes[0].texts)
    assert "degenerate" in text and "semi-axes a =" in text and " m" in text


def test_animation_has_one_frame_per_sample(tmp_path: Path) -> None:
    res = _episode("random", max_steps=6)
    out = P.animate_episode(res, tmp_path / "a.gif", dpi=40)
    with Image.open(out) as im:
        assert im.n_frames == res.steps + 1


def test_benchmark_figures_accept_an_episode_table(tmp_path: Path) -> None:
    df = pd.DataFrame(
        {
            "planner": ["a", "a", "b", "b"],
            "status": ["success", "collision", "success", "stuck"],
            "min_clearance": [0.4, -0.2, 0.3, 0.1],
        }
    )
    assert _is_png(P.save(P.plot_outcomes(df, title="t"), tmp_path / "o.png"))
    assert _is_png(P.save(P.plot_clearances(df, title="t"), tmp_path / "c.png"))
    results = {"paper": _episode("random", max_steps=5), "straight": _episode("random", 0, 5)}
    assert _is_png(P.save(P.plot_comparison(results), tmp_path / "cmp.png"))


def test_reproduce_paper_writes_every_file_and_a_complete_summary(tmp_path: Path) -> None:
    planners = ("straight", "apf", "paper")
    summary = reproduce_paper(tmp_path, seed=0, seeds=3, planners=planners)
    for name in FIGURE_FILES:
        assert _is_png(tmp_path / name), name
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk == json.loads(json.dumps(summary))
    assert set(on_disk["patterns"]) == set(PATTERNS) == set(on_disk["rates"])
    for pattern in PATTERNS:
        assert set(on_disk["patterns"][pattern]) == set(planners)
        for planner in planners:
            rates = on_disk["rates"][pattern][planner]
            assert rates["episodes"] == 3
            total = sum(rates[f"{s}_rate"] for s in ("success", "collision", "timeout", "stuck"))
            assert total == pytest.approx(1.0)
    # The drawn linear episode goes on past the contact of the sized discs.
    m = on_disk["patterns"]["linear"]["paper"]
    assert m["collided"] and m["reached_goal"] and m["steps"] > m["first_collision_step"]
    md = (tmp_path / "results.md").read_text()
    assert md.count("| linear |") == 1 + len(planners)
    assert "seeds 0–2" in md


def test_the_calibration_plot_shades_each_models_interval() -> None:
    from matplotlib.collections import PolyCollection

    from probavoid.calibration_plot import plot_calibration

    def result(cov: float, half: float | None) -> dict[str, Any]:
        out: dict[str, Any] = {"coverage": {"1": cov, "2": cov}, "nominal": 0.865, "nll": 1.0}
        if half is not None:
            out["coverage_ci95"] = {"1": [cov - half, cov + half], "2": [cov - half, cov + half]}
        return out

    fig = plot_calibration({"calibrated": result(0.86, 0.04), "paper": result(0.4, None)})
    (ax,) = fig.axes
    bands = [c for c in ax.collections if isinstance(c, PolyCollection)]
    assert len(bands) == 1  # the paper result has no interval: nothing drawn for it
    ys = bands[0].get_paths()[0].vertices[:, 1]
    assert ys.min() == pytest.approx(0.82) and ys.max() == pytest.approx(0.90)


# --- walls and the robot's heading -----------------------------------------------------------


def _map() -> Any:
    from probavoid.world import StaticMap

    return StaticMap(
        segments=np.array([[[2.0, 4.0], [4.0, 6.0]], [[6.0, 3.0], [8.0, 3.0]]]),
        polygons=(np.array([[1.0, 8.0], [2.0, 8.0], [1.5, 9.0]]),),
        circles=np.array([[7.0, 5.5, 0.4]]),
    )


def _unicycle_episode(static: Any = None) -> EpisodeResult:
    from probavoid.robot import make_robot_model

    sc = dataclasses.replace(
        paper_scenario("random", 40), stop_on_collision=False, static=static,
        robot_model=make_robot_model("unicycle", v_max=0.5, w_max=0.6),
        robot_heading=-1.0,  # facing away from the goal: it turns on its way
    )  # fmt: skip
    return simulate(sc, "paper", seed=0)


def _artists(ax: Any, gid: str) -> list[Any]:
    return [a for a in ax.get_children() if a.get_gid() == gid]


def _assert_draws_the_map(ax: Any, static: Any) -> None:
    walls = [a for a in ax.get_lines() if a.get_gid() == P.GID_WALL]
    assert len(walls) == len(static.segments)
    for line, seg in zip(walls, static.segments, strict=True):
        np.testing.assert_array_equal(line.get_xydata(), seg)
        assert line.get_linewidth() >= 3.0  # a thick line
    solids = [p for p in ax.patches if p.get_gid() == P.GID_STATIC]
    assert len(solids) == len(static.polygons) + len(static.circles)
    np.testing.assert_array_equal(solids[0].get_xy()[:3], static.polygons[0])
    assert tuple(solids[1].center) == tuple(static.circles[0, :2])
    assert solids[1].radius == static.circles[0, 2]
    for patch in solids:  # filled grey
        r, g, b, _ = patch.get_facecolor()
        assert r == g == b and 0.3 < r < 0.9


@pytest.mark.parametrize("figure", ["episode", "comparison", "frame"])
def test_a_plot_with_a_map_draws_its_walls_and_solids(figure: str) -> None:
    static = _map()
    res = _unicycle_episode(static)
    if figure == "episode":
        axes = P.plot_episode(res, static=static).axes  # the map and the close-up
    elif figure == "comparison":
        axes = P.plot_comparison({"paper": res, "again": res}, static=static).axes
    else:
        fig = P.episode_figure()
        P.draw_episode_frame(fig.axes[0], res, 7, static=static)
        axes = fig.axes
    for ax in axes:
        _assert_draws_the_map(ax, static)


def test_without_a_map_nothing_static_is_drawn(linear: EpisodeResult) -> None:
    fig = P.plot_episode(linear)
    assert not _artists(fig.axes[0], P.GID_WALL) and not _artists(fig.axes[0], P.GID_STATIC)


def test_heading_arrows_point_along_the_states_heading() -> None:
    res = _unicycle_episode()
    assert res.states is not None
    theta = res.states[:, 2]
    assert np.ptp(theta) > 0.8  # the robot turned: the arrows are not all parallel
    fig = P.plot_episode(res, robot_radius=0.3)
    (quiver,) = _artists(fig.axes[0], P.GID_HEADING)
    tails = np.column_stack([quiver.X, quiver.Y])
    steps = [int(np.flatnonzero(np.all(res.robot == t, axis=1))[0]) for t in tails]
    assert steps[0] == 0 and steps[-1] == res.steps and len(steps) == P.PATH_HEADINGS
    np.testing.assert_allclose(np.arctan2(quiver.V, quiver.U), theta[steps], atol=1e-12)
    np.testing.assert_allclose(np.hypot(quiver.U, quiver.V), P.HEADING_RADII * 0.3)

    frame = P.episode_figure()
    for step in (0, 9, res.steps):
        P.draw_episode_frame(frame.axes[0], res, step, robot_radius=0.3)
        (arrow,) = _artists(frame.axes[0], P.GID_HEADING)
        np.testing.assert_array_equal(np.column_stack([arrow.X, arrow.Y]), res.robot[[step]])
        assert np.arctan2(arrow.V[0], arrow.U[0]) == pytest.approx(theta[step], abs=1e-12)


def test_a_holonomic_episode_has_no_heading_arrow(linear: EpisodeResult) -> None:
    assert linear.states is None
    assert not _artists(P.plot_episode(linear).axes[0], P.GID_HEADING)
    fig = P.episode_figure()
    P.draw_episode_frame(fig.axes[0], linear, 5)
    assert not _artists(fig.axes[0], P.GID_HEADING)


def test_the_animations_draw_the_map_on_every_frame(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    static = _map()
    res = _unicycle_episode(static)
    short = dataclasses.replace(res, steps=4, robot=res.robot[:5], states=res.states[:5])
    drawn: list[Any] = []
    real = P.draw_episode_frame

    def spy(ax: Any, result: EpisodeResult, step: int, **kw: Any) -> None:
        real(ax, result, step, **kw)
        drawn.append((len(_artists(ax, P.GID_WALL)), len(_artists(ax, P.GID_HEADING))))

    monkeypatch.setattr(P, "draw_episode_frame", spy)
    with Image.open(P.animate_episode(short, tmp_path / "e.gif", static=static, dpi=30)) as im:
        assert im.n_frames == 5
    assert set(drawn) == {(2, 1)}
    out = P.animate_comparison({"a": short, "b": short}, tmp_path / "c.gif", static=static,
                               dpi=30)
    with Image.open(out) as im:
        assert im.n_frames == 5


def test_a_crowd_is_one_legend_entry_not_one_per_person() -> None:
    from probavoid.sim import ObstacleTracks

    n, t = P.LEGEND_OBSTACLES + 30, 5
    rng = np.random.default_rng(0)
    pos = np.cumsum(rng.normal(0, 0.1, (t, n, 2)), axis=0) + rng.uniform(-5, 5, (1, n, 2))
    tracks = ObstacleTracks(pos, np.ones((t, n), dtype=bool), np.full(n, 0.2))
    fig = matplotlib.figure.Figure()
    ax = fig.add_subplot()
    P._draw_tracks(ax, tracks)
    labels = [a.get_label() for a in ax.get_lines() if not a.get_label().startswith("_")]
    assert labels == [f"obstacles ({n})"]
    few = ObstacleTracks(pos[:, :3], np.ones((t, 3), dtype=bool), np.full(3, 0.2))
    ax2 = fig.add_subplot()
    P._draw_tracks(ax2, few)
    assert [a.get_label() for a in ax2.get_lines()][:2] == ["obstacle 0 path", "obstacle 0 start"]
