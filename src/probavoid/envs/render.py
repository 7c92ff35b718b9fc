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
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import ArrayLike, NDArray

from probavoid.plot import (
    AXES_BOX,
    FRAME_SIZE,
    _episode_points,
    _goal_of,
    draw_episode_frame,
    episode_figure,
)
from probavoid.sim.engine import EpisodeResult

__all__ = [
    "AXES_BOX",
    "FRAME_SIZE",
    "draw_episode_frame",
    "episode_figure",
    "frame_rgb",
    "write_episode_html",
]

FloatArray = NDArray[np.float64]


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
