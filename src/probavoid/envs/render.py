"""Frames of an episode: the environments' ``render()`` and the HTML episode viewer.

One frame shows the paths so far, robot and obstacles as discs of their true radii, and
the prediction region each obstacle has at that step (the one the planner computed there,
predicting the next sample) with its point ``X_d`` nearest the robot. The drawing pieces
are :mod:`probavoid.plot`'s; nothing here needs a screen.
"""

from __future__ import annotations

import html
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import rc_context
from matplotlib.animation import FuncAnimation
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from numpy.typing import ArrayLike, NDArray

from probavoid.plot import (
    ROBOT_COLOR,
    _draw_regions,
    _draw_robot_path,
    _draw_tracks,
    _episode_points,
    _finish_axes,
    _goal_of,
    _obstacle_color,
    _set_limits,
)
from probavoid.region import predict_region
from probavoid.sim.engine import EpisodeResult, observe_histories

__all__ = [
    "AXES_BOX",
    "FRAME_SIZE",
    "draw_episode_frame",
    "episode_figure",
    "frame_rgb",
    "write_episode_html",
]

FloatArray = NDArray[np.float64]

#: Size of a frame, inches, and the axes' share of it (the legend sits on the right).
FRAME_SIZE = (8.2, 5.6)
AXES_BOX = {"left": 0.08, "right": 0.64, "bottom": 0.1, "top": 0.92}


def episode_figure(dpi: int = 80) -> Figure:
    """An empty frame figure with one axes (fixed layout: no per-frame re-layout)."""
    fig = Figure(figsize=FRAME_SIZE, dpi=dpi)
    fig.subplots_adjust(**AXES_BOX)
    fig.add_subplot()
    return fig


def draw_episode_frame(
    ax: Axes,
    result: EpisodeResult,
    step: int,
    *,
    goal: ArrayLike | None = None,
    view: ArrayLike | None = None,
    window: int = 5,
    k: float = 2.0,
    robot_radius: float = 0.3,
    title: str | None = None,
) -> None:
    """Draw sample ``step`` of ``result`` (an episode, finished or so far) on ``ax``.

    ``view``: points ``(M, 2)`` the axes must show (default: the whole episode).
    """
    ax.clear()
    g = None if goal is None else np.asarray(goal, dtype=np.float64)
    pts = _episode_points(result, g) if view is None else np.asarray(view, dtype=np.float64)
    span = _set_limits(ax, pts, margin=0.8)
    tr = result.tracks
    x = result.robot[step]
    if step < tr.n_samples and np.any(tr.present[step]):
        _draw_regions(ax, tr, [step], span, window, k)
        histories, _ = observe_histories(tr, step)
        for n, h in enumerate(histories):
            x_d = predict_region(h, window=window, k=k).nearest_point(x)
            ax.plot([x_d[0]], [x_d[1]], marker="+", color="black", ms=10, mew=2, ls="none",
                    zorder=6, label="X_d" if n == 0 else None)
    _draw_tracks(ax, tr, upto=step)
    _draw_robot_path(ax, result.robot[: step + 1], g)
    ax.add_patch(Circle((float(x[0]), float(x[1])), robot_radius, fc=ROBOT_COLOR, alpha=0.35,
                        label=f"robot (r = {robot_radius:g} m)"))
    for j in np.flatnonzero(tr.present[step]):
        ax.add_patch(Circle((float(tr.positions[step, j, 0]), float(tr.positions[step, j, 1])),
                            float(tr.radius[j]), fc=_obstacle_color(int(j)), alpha=0.35))
    _set_limits(ax, pts, margin=0.8)
    _finish_axes(ax, title or _frame_title(result, step), legend="none")
    ax.legend(loc="upper left", bbox_to_anchor=(1.03, 1.0), fontsize=7, borderaxespad=0.0)


def _frame_title(result: EpisodeResult, step: int) -> str:
    return (f"{result.scenario} / {result.planner}, seed {result.seed}: step {step} "
            f"of {result.steps} (episode: {result.status})")


def frame_rgb(fig: Figure) -> NDArray[np.uint8]:
    """The figure rendered off-screen as an ``(H, W, 3)`` uint8 image."""
    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def write_episode_html(
    result: EpisodeResult,
    path: str | Path,
    *,
    window: int = 5,
    k: float = 2.0,
    fps: int = 4,
    dpi: int = 80,
    robot_radius: float = 0.3,
    goal: ArrayLike | None = None,
) -> Path:
    """Write a self-contained HTML page that plays the episode, one frame per step.

    The player is matplotlib's JavaScript animation (``to_jshtml``) with every frame
    embedded as a PNG, so the file needs no other file and no network. Below it, the
    episode's metrics. Returns the path written.
    """
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    g = _goal_of(result, goal)
    view = _episode_points(result, g)
    fig = episode_figure(dpi)
    ax = fig.axes[0]

    def draw(i: int) -> list[Any]:
        draw_episode_frame(ax, result, i, goal=g, view=view, window=window, k=k,
                           robot_radius=robot_radius)
        return []

    anim = FuncAnimation(fig, draw, frames=result.steps + 1, blit=False)
    # Every frame embedded: lift matplotlib's 20 MB cap on embedded animations.
    with rc_context({"animation.embed_limit": 1024.0}):
        player = anim.to_jshtml(fps=fps, embed_frames=True, default_mode="once")
    player = _CDN_STYLESHEET.sub("", player)
    title = html.escape(f"{result.scenario} / {result.planner}, seed {result.seed}")
    rows = "".join(
        f"<tr><th>{html.escape(str(key))}</th><td>{html.escape(_fmt(value))}</td></tr>"
        for key, value in result.metrics().items()
    )
    out.write_text(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        f"<title>{title}</title>\n"
        "<style>body{font-family:sans-serif;margin:1.5em}"
        "table{border-collapse:collapse}th,td{padding:2px 10px;text-align:left;"
        "border-bottom:1px solid #ddd}" + _ICONS + "</style>\n</head>\n<body>\n"
        f"<h2>{title}: {html.escape(result.status)}</h2>\n"
        f"<p>Prediction regions: k = {k:g}, window = {window} movements; "
        "X_d is each region's point nearest the robot.</p>\n"
        f"{player}\n<h3>Metrics</h3>\n<table>{rows}</table>\n</body>\n</html>\n",
        encoding="utf-8",
    )
    return out


#: The player's buttons use Font Awesome from a CDN; the page draws them with plain
#: characters instead, so it needs no network.
_CDN_STYLESHEET = re.compile(r"<link[^>]*font-awesome[^>]*>", re.IGNORECASE)
_ICON_TEXT = {
    "fa-minus": "\u2212",
    "fa-plus": "+",
    "fa-fast-backward": "\u23ee",
    "fa-fast-forward": "\u23ed",
    "fa-step-backward": "\u25c0|",
    "fa-step-forward": "|\u25b6",
    "fa-play": "\u25b6",
    "fa-pause": "\u23f8",
}
_ICONS = (
    ".fa{font-style:normal}"
    + "".join(f'.{name}::before{{content:"{text}"}}' for name, text in _ICON_TEXT.items())
    + ".fa-flip-horizontal{display:inline-block;transform:scaleX(-1)}"
)


def _fmt(value: object) -> str:
    if isinstance(value, float):
        return "inf" if math.isinf(value) else f"{value:.4g}"
    return str(value)
