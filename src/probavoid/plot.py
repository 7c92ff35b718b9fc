"""Figures of the paper (Section IV) and of any episode — headless, never a screen.

Every function builds a :class:`matplotlib.figure.Figure` directly (no ``pyplot``, no
global figure state, no ``show``) and returns it; :func:`save` writes it. Every map axes is
in metres on both axes, with equal aspect, a legend and a grid.

==============================  ==========================================================
function                        paper figure
==============================  ==========================================================
:func:`plot_density`            Fig. 1: the density of eq (2), side view and top view
:func:`plot_obstacle_paths`     Figs. 5–8: the obstacle's trajectory
:func:`plot_episode`            Figs. 9–12: robot and obstacle trajectories
:func:`plot_region_at_closest`  Figs. 13–14: the prediction region at the closest approach
:func:`animate_episode`         a GIF of an episode with the paper's regions per step
==============================  ==========================================================

For benchmarks (``probavoid bench --out``): :func:`plot_outcomes`, :func:`plot_clearances`
(per-planner outcome fractions and minimum clearances of an episode table),
:func:`plot_comparison` and :func:`animate_comparison` (several planners on one episode).

Sizes: the paper plans for points, the metrics use discs (robot 0.3 m, obstacle 0.3 m).
:func:`plot_episode` draws both discs to scale where the two came closest, so the reader
sees at once whether they overlapped.

A zero-variance region (uniform linear motion, the paper's Fig. 9/13 case) is a point, or a
segment when ``|rho| = 1``: it is drawn as a marker / thick line and the annotation gives
its semi-axes in metres — an ellipse of 1e-16 m cannot be seen.

Walls and the robot's heading. The episode figures and animations take ``static`` (a
:class:`probavoid.world.StaticMap`, e.g. ``scenario.static``): its segments are drawn as
thick dark lines (``gid`` :data:`GID_WALL`), its polygons and circles filled grey
(:data:`GID_STATIC`); the view stays the episode's (walls beyond it are cut off). A result
with ``states`` (a robot with a motion model) also shows the robot's heading
``states[:, 2]`` as arrows (:data:`GID_HEADING`): along the path on the maps, on the robot
disc in the frames. A holonomic robot's heading is the direction of its path, already
drawn, so it gets no arrow.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter
from matplotlib.axes import Axes
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon
from numpy.typing import ArrayLike, NDArray

from probavoid.region import POINT_AXIS, DegenerateRegionError, PredictionRegion, predict_region
from probavoid.scenarios.paper import PATTERNS, paper_scenario
from probavoid.sim.engine import EpisodeResult, observe_histories
from probavoid.sim.scenario import ObstacleTracks
from probavoid.world import StaticMap

__all__ = [
    "ClosestApproach",
    "GID_HEADING",
    "GID_REGION",
    "GID_STATIC",
    "GID_WALL",
    "animate_comparison",
    "animate_episode",
    "closest_approach",
    "plot_clearances",
    "plot_comparison",
    "plot_density",
    "plot_episode",
    "plot_obstacle_paths",
    "plot_outcomes",
    "plot_region_at_closest",
    "plot_side_by_side",
    "region_at_step",
    "save",
]

FloatArray = NDArray[np.float64]

ROBOT_COLOR = "tab:blue"
OBSTACLE_COLORS = ("tab:red", "tab:orange", "tab:purple", "tab:brown", "tab:pink")
REGION_COLOR = "tab:green"
#: A region whose major semi-axis is below this fraction of the view's span is also
#: marked at ``mu`` and flagged as too small to see.
VISIBLE_FRACTION = 0.01
#: ``gid`` of the artist that draws a prediction region (ellipse line, segment or point).
GID_REGION = "prediction-region"
#: ``gid`` of a wall segment's line (one ``Line2D`` per segment of the map, in its order).
GID_WALL = "wall"
#: ``gid`` of a solid static obstacle's patch (a ``Polygon`` per polygon, then a ``Circle``
#: per circle of the map).
GID_STATIC = "static-obstacle"
#: ``gid`` of the ``Quiver`` of the robot's heading arrows.
GID_HEADING = "robot-heading"
WALL_COLOR = "0.15"
STATIC_FILL = "0.62"
#: A heading arrow starts at the robot's centre and is this many robot radii long (it
#: sticks out of the disc by one radius).
HEADING_RADII = 2.0
#: At most this many heading arrows along a path on a map.
PATH_HEADINGS = 12


def save(fig: Figure, path: str | Path, dpi: int = 120) -> Path:
    """Write ``fig`` to ``path`` (format from the suffix), creating the parent folder."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    return out


# --- helpers -----------------------------------------------------------------------------


def _obstacle_color(j: int) -> str:
    return OBSTACLE_COLORS[j % len(OBSTACLE_COLORS)]


def _finish_axes(ax: Axes, title: str | None = None, legend: str = "inside") -> None:
    """Metres on both axes, equal aspect, grid, title and legend.

    ``legend``: ``"inside"`` (best place in the axes), ``"outside"`` (right of the figure)
    or ``"below"`` (under it) — for maps whose every corner holds a path; the outside
    placements need the constrained layout. ``"none"``: the caller places it.
    """
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="box")
    ax.grid(True, alpha=0.35)
    if title:
        ax.set_title(title, fontsize=9.5)
    if legend in ("outside", "below"):
        handles, labels = ax.get_legend_handles_labels()
        fig = cast(Figure, ax.get_figure(root=True))
        if legend == "outside":
            fig.legend(handles, labels, loc="outside right upper", fontsize=8)
        else:
            fig.legend(handles, labels, loc="outside lower center", fontsize=8, ncols=4)
    elif legend == "inside":
        ax.legend(loc="best", fontsize=8, framealpha=0.85)


def _set_limits(ax: Axes, points: ArrayLike, margin: float) -> float:
    """Square limits around ``points (M, 2)`` plus ``margin``; returns the span in metres."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    lo = p.min(axis=0) - margin
    hi = p.max(axis=0) + margin
    centre = 0.5 * (lo + hi)
    span = float(max(hi - lo))
    ax.set_xlim(centre[0] - span / 2, centre[0] + span / 2)
    ax.set_ylim(centre[1] - span / 2, centre[1] + span / 2)
    return span


def _fmt_m(value: float) -> str:
    """A length in metres, readable from 1e-16 m to 10 m."""
    if value == 0.0:
        return "0 m"
    if abs(value) < 1e-3:
        return f"{value:.1e} m"
    return f"{value:.3f} m"


def _goal_of(result: EpisodeResult, goal: ArrayLike | None) -> FloatArray | None:
    """The goal to draw: given, else the paper suite's, else the end of a successful path."""
    if goal is not None:
        return np.asarray(goal, dtype=np.float64)
    if result.scenario in PATTERNS:
        return paper_scenario(result.scenario).goal
    if result.reached_goal:
        return result.robot[-1]
    return None


# --- regions -----------------------------------------------------------------------------


def _draw_region(
    ax: Axes,
    region: PredictionRegion,
    span: float,
    *,
    label: str | None,
    color: str = REGION_COLOR,
    lw: float = 1.8,
    alpha: float = 0.18,
) -> str:
    """Draw one (unbatched) region; return a one-line description of what was drawn.

    Ellipse: its boundary line (``gid`` :data:`GID_REGION`, the points of
    :meth:`PredictionRegion.boundary`) over a light fill. Segment (one zero semi-axis) or
    point (both zero): a thick line / a diamond marker with that ``gid``. A region too small
    to see at this scale is additionally marked at ``mu``.
    """
    a_arr, b_arr, ang_arr = region.semi_axes()
    a, b, ang = float(a_arr), float(b_arr), float(ang_arr)
    mu = region.mean
    axes_txt = f"semi-axes a = {_fmt_m(a)}, b = {_fmt_m(b)}"
    if a <= POINT_AXIS:
        ax.plot(
            [mu[0]], [mu[1]], marker="D", ms=9, ls="none", mfc="none", mec=color, mew=2.2,
            label=None if label is None else f"{label}: the point μ (zero variance)",
            gid=GID_REGION, zorder=5,
        )
        return f"degenerate region (zero variance): the point μ, {axes_txt}"
    if b <= 0.0:
        u = np.array([np.cos(ang), np.sin(ang)])
        seg = np.stack([mu - a * u, mu + a * u])
        ax.plot(
            seg[:, 0], seg[:, 1], color=color, lw=lw + 1.5, solid_capstyle="butt",
            label=None if label is None else f"{label}: a segment (|ρ| = 1)",
            gid=GID_REGION, zorder=4,
        )
        desc = f"degenerate region (|ρ| = 1): a segment, {axes_txt}"
    else:
        bnd = region.boundary(200)
        ax.fill(bnd[:, 0], bnd[:, 1], color=color, alpha=alpha, lw=0, zorder=2)
        ax.plot(bnd[:, 0], bnd[:, 1], color=color, lw=lw, label=label, gid=GID_REGION, zorder=4)
        desc = f"ellipse, {axes_txt}"
    if a < VISIBLE_FRACTION * span:
        ax.plot([mu[0]], [mu[1]], marker="D", ms=9, ls="none", mfc="none", mec=color, mew=2.2,
                zorder=5)
        desc += " (too small to see: marked ◇)"
    return desc


def region_at_step(
    tracks: ObstacleTracks, step: int, obstacle: int, window: int = 5, k: float = 2.0
) -> tuple[PredictionRegion, FloatArray]:
    """The region a planner computes at ``step`` for ``obstacle``, and the history it used.

    The history is what the simulator shows the planner at ``step``
    (:func:`~probavoid.sim.engine.observe_histories`), ``(T, 2)`` oldest first; the region
    predicts the obstacle's position at ``step + 1`` (eq 1, 7–14).
    """
    histories, visible = observe_histories(tracks, int(step))
    where = np.flatnonzero(visible == obstacle)
    if where.size == 0:
        raise ValueError(f"obstacle: {obstacle} is not visible at step {step}")
    hist = histories[int(where[0])]
    return predict_region(hist, window=window, k=k), hist


# --- closest approach --------------------------------------------------------------------


@dataclass(frozen=True)
class ClosestApproach:
    """Where robot and obstacle came closest in an episode (swept inside each step).

    Attributes
    ----------
    step : the interval ``[step, step + 1]`` in which it happened (0 for an episode of
        no step).
    obstacle : index of the obstacle.
    t : fraction of that interval, in ``[0, 1]``.
    robot, obstacle_pos : (2,) the two centres at that instant, metres.
    distance : their centre distance, metres (the episode's ``min_distance``).
    """

    step: int
    obstacle: int
    t: float
    robot: FloatArray
    obstacle_pos: FloatArray
    distance: float


def closest_approach(result: EpisodeResult) -> ClosestApproach:
    """The instant of the episode's smallest robot–obstacle centre distance.

    As in the swept collision check, both move linearly inside an interval, so the instant
    has a closed form per interval: ``t = clip(-p0·Δp / |Δp|², 0, 1)``.
    """
    tr = result.tracks
    if tr.n_obstacles == 0:
        raise ValueError("result: the episode has no obstacles")
    n = result.steps
    if n == 0:
        d0 = np.where(tr.present[0], np.linalg.norm(tr.positions[0] - result.robot[0], axis=-1),
                      np.inf)
        j0 = int(np.argmin(d0))
        return ClosestApproach(0, j0, 0.0, result.robot[0].copy(), tr.positions[0, j0].copy(),
                               float(d0[j0]))
    x0, x1 = result.robot[:n, None], result.robot[1 : n + 1, None]  # (n, 1, 2)
    o0, o1 = tr.positions[:n], tr.positions[1 : n + 1]  # (n, N, 2)
    p0 = x0 - o0
    dp = (x1 - x0) - (o1 - o0)
    den = np.einsum("...i,...i->...", dp, dp)
    num = -np.einsum("...i,...i->...", p0, dp)
    t = np.clip(np.divide(num, den, out=np.zeros_like(den), where=den > 0), 0.0, 1.0)
    dist = np.linalg.norm(p0 + t[..., None] * dp, axis=-1)
    dist = np.where(tr.present[:n] & tr.present[1 : n + 1], dist, np.inf)
    i, j = (int(v) for v in np.unravel_index(int(np.argmin(dist)), dist.shape))
    ti = float(t[i, j])
    robot = result.robot[i] + ti * (result.robot[i + 1] - result.robot[i])
    obst = tr.positions[i, j] + ti * (tr.positions[i + 1, j] - tr.positions[i, j])
    return ClosestApproach(i, j, ti, robot, obst, float(dist[i, j]))


# --- drawing pieces shared by the episode figures ----------------------------------------


#: Obstacles named one by one in a figure's legend; more are a crowd under one entry.
LEGEND_OBSTACLES = 12


def _draw_tracks(
    ax: Axes, tracks: ObstacleTracks, upto: int | None = None, labels: bool = True
) -> None:
    """Each obstacle's path (dots at the samples) up to sample ``upto``, start as a square.
    Up to :data:`LEGEND_OBSTACLES` obstacles are named in the legend one by one; a crowd
    (a dense recording has hundreds) is drawn thinner, under one legend entry."""
    last = tracks.n_samples if upto is None else upto + 1
    multi = tracks.n_obstacles > 1
    crowd = tracks.n_obstacles > LEGEND_OBSTACLES
    named = False
    for j in range(tracks.n_obstacles):
        pos = tracks.positions[:last, j][tracks.present[:last, j]]
        if len(pos) == 0:
            continue
        c = _obstacle_color(j)
        if crowd:
            label = None if named or not labels else f"obstacles ({tracks.n_obstacles})"
            named = True
            ax.plot(pos[:, 0], pos[:, 1], color=c, lw=0.8, alpha=0.6, label=label)
            ax.plot([pos[0, 0]], [pos[0, 1]], marker="s", color=c, ms=4, ls="none", alpha=0.6)
            continue
        name = f"obstacle {j}" if multi else "obstacle"
        ax.plot(pos[:, 0], pos[:, 1], color=c, lw=1.4, marker=".", ms=4,
                label=f"{name} path" if labels else None)
        ax.plot([pos[0, 0]], [pos[0, 1]], marker="s", color=c, ms=8, ls="none",
                label=f"{name} start" if labels else None)


def _draw_robot_path(ax: Axes, robot: FloatArray, goal: FloatArray | None) -> None:
    ax.plot(robot[:, 0], robot[:, 1], color=ROBOT_COLOR, lw=1.6, marker=".", ms=4,
            label="robot path")
    ax.plot([robot[0, 0]], [robot[0, 1]], marker="o", color=ROBOT_COLOR, ms=9, ls="none",
            label="robot start")
    if goal is not None:
        ax.plot([goal[0]], [goal[1]], marker="*", color="gold", mec="black", ms=16, ls="none",
                label="goal")


def _draw_static(ax: Axes, static: StaticMap | None, labels: bool = True) -> None:
    """The map's walls as thick dark lines (:data:`GID_WALL`), its polygons and circles
    filled grey (:data:`GID_STATIC`), under the paths."""
    if static is None:
        return
    for i, seg in enumerate(static.segments):
        ax.plot(seg[:, 0], seg[:, 1], color=WALL_COLOR, lw=3.5, solid_capstyle="round",
                gid=GID_WALL, zorder=2.5, label="wall" if labels and i == 0 else None)
    solids: list[Any] = [Polygon(np.asarray(v), closed=True) for v in static.polygons]
    solids += [Circle((float(c[0]), float(c[1])), float(c[2])) for c in static.circles]
    for i, patch in enumerate(solids):
        patch.set(facecolor=STATIC_FILL, edgecolor=WALL_COLOR, lw=1.0, gid=GID_STATIC,
                  zorder=2.4, label="static obstacle" if labels and i == 0 else None)
        ax.add_patch(patch)


def _headings(result: EpisodeResult) -> FloatArray | None:
    """``(steps + 1,)`` the robot's heading at each sample, radians; ``None`` for a robot
    without a motion model (no ``states``)."""
    if result.states is None:
        return None
    return np.asarray(result.states[: result.steps + 1, 2], dtype=np.float64)


def _draw_headings(
    ax: Axes,
    positions: FloatArray,
    theta: FloatArray,
    robot_radius: float,
    *,
    color: str = "black",
    label: str | None = None,
) -> None:
    """Arrows from ``positions (M, 2)`` along ``theta (M,)``, :data:`HEADING_RADII` robot
    radii long in data units (one ``Quiver``, :data:`GID_HEADING`)."""
    length = HEADING_RADII * max(robot_radius, 0.05)
    ax.quiver(positions[:, 0], positions[:, 1], length * np.cos(theta), length * np.sin(theta),
              angles="xy", scale_units="xy", scale=1.0, color=color, width=0.004,
              headwidth=4.0, headlength=4.5, headaxislength=4.0, zorder=7, gid=GID_HEADING,
              label=label)


def _draw_path_headings(
    ax: Axes, robot: FloatArray, theta: FloatArray | None, robot_radius: float,
    *, color: str = "black", label: str | None = "robot heading",
) -> None:
    """Heading arrows along a path: at most :data:`PATH_HEADINGS` evenly spaced samples,
    the first and the last among them."""
    if theta is None:
        return
    n = len(theta)
    idx = np.unique(np.round(np.linspace(0, n - 1, min(n, PATH_HEADINGS))).astype(np.intp))
    _draw_headings(ax, robot[idx], theta[idx], robot_radius, color=color, label=label)


def _draw_discs(
    ax: Axes, ca: ClosestApproach, robot_radius: float, obstacle_radius: float,
    labels: bool = True,
) -> None:
    """Both bodies as discs of their true radii at the closest approach (the obstacle's
    outline dashed, so two nearly coincident discs both show)."""
    tag = "overlap" if ca.distance < robot_radius + obstacle_radius else "no overlap"
    ax.add_patch(Circle((float(ca.robot[0]), float(ca.robot[1])), robot_radius,
                        fc=(0.12, 0.47, 0.71, 0.3), ec="navy", lw=1.5, zorder=3,
                        label=f"robot at closest approach (r = {robot_radius:g} m)"
                        if labels else None))
    c = _obstacle_color(ca.obstacle)
    ax.add_patch(Circle((float(ca.obstacle_pos[0]), float(ca.obstacle_pos[1])), obstacle_radius,
                        fc=(*to_rgb(c), 0.3), ec="darkred", lw=1.5, ls="--", zorder=3,
                        label=f"obstacle at closest approach (r = {obstacle_radius:g} m): {tag}"
                        if labels else None))


def _draw_regions(
    ax: Axes, tracks: ObstacleTracks, steps: Sequence[int], span: float, window: int, k: float
) -> None:
    labelled = False
    for s in steps:
        _, visible = observe_histories(tracks, int(s))
        for j in visible:
            reg, _ = region_at_step(tracks, int(s), int(j), window, k)
            _draw_region(ax, reg, span, lw=1.0, alpha=0.10,
                         label=None if labelled else f"prediction region (k = {k:g})")
            labelled = True


def _episode_title(result: EpisodeResult, robot_radius: float) -> str:
    r_obs = float(result.tracks.radius.max()) if result.tracks.n_obstacles else 0.0
    coll = "collided" if result.collided else "no collision"
    return (
        f"{result.scenario} / {result.planner}, seed {result.seed}: {result.status} "
        f"({coll}, radii {robot_radius:g} + {r_obs:g} m)\n"
        f"min centre distance {result.min_distance:.3f} m, "
        f"min clearance {result.min_clearance:.3f} m, path {result.path_length:.2f} m, "
        f"{result.steps} steps"
    )


# --- Fig. 1 ------------------------------------------------------------------------------


def plot_density(
    region: PredictionRegion,
    *,
    grid: int = 161,
    extent_sigma: float | None = None,
    title: str | None = None,
) -> Figure:
    """Fig. 1: the density of eq (2) as (a) a 3-D surface and (b) a top view with the
    k-sigma ellipse (the level ``f_max exp(-k²/2)``).

    Parameters
    ----------
    region : one (unbatched), non-degenerate region.
    grid : samples per axis.
    extent_sigma : half-width of the square view, in standard deviations along the major
        axis (default ``k + 1.5``).

    Raises
    ------
    DegenerateRegionError
        For a degenerate region: its density has no finite value to draw.
    ValueError
        For a batched region.
    """
    if region.batch_shape != ():
        raise ValueError(f"region: expected one region, got batch shape {region.batch_shape}")
    a_arr, b_arr, _ = region.semi_axes()
    a, b = float(a_arr), float(b_arr)
    if b <= 0.0:
        raise DegenerateRegionError(
            "region: degenerate (zero variance or |rho| = 1), eq (2) has no density to draw"
        )
    k = region.k
    sigma_major = float(np.sqrt(np.linalg.eigvalsh(region.cov)[-1]))
    half = (k + 1.5 if extent_sigma is None else extent_sigma) * sigma_major
    mu = region.mean
    xs = np.linspace(mu[0] - half, mu[0] + half, grid)
    ys = np.linspace(mu[1] - half, mu[1] + half, grid)
    gx, gy = np.meshgrid(xs, ys)
    z = region.pdf(np.stack([gx, gy], axis=-1))
    f_max = float(region.pdf(mu))
    level = f_max * np.exp(-(k**2) / 2.0)
    bnd = region.boundary(200)
    sx, sy = float(np.sqrt(region.cov[0, 0])), float(np.sqrt(region.cov[1, 1]))
    rho = float(region.cov[0, 1]) / (sx * sy)

    fig = Figure(figsize=(12.5, 5.6), layout="constrained")
    ax3 = cast(Any, fig.add_subplot(1, 2, 1, projection="3d"))
    ax3.plot_surface(gx, gy, z, cmap="viridis", linewidth=0, antialiased=False,
                     rcount=grid, ccount=grid)
    ax3.plot(bnd[:, 0], bnd[:, 1], np.full(len(bnd), level), color="red", lw=2.0, zorder=10,
             label=f"k = {k:g} region boundary, f = f_max·exp(-k²/2)")
    ax3.plot([mu[0]], [mu[1]], [f_max], marker="o", color="black", ls="none", zorder=10,
             label="μ, the prediction of eq (1)")
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("f(x, y) [1/m²]")
    ax3.set_xlim(xs[0], xs[-1])
    ax3.set_ylim(ys[0], ys[-1])
    ax3.set_box_aspect((1.0, 1.0, 0.75))  # square extent: equal x/y scale
    ax3.view_init(elev=22, azim=-60)
    ax3.grid(True)
    ax3.legend(loc="upper left", fontsize=8)
    ax3.set_title("(a) side view", fontsize=10)

    ax = fig.add_subplot(1, 2, 2)
    cf = ax.contourf(gx, gy, z, levels=20, cmap="viridis")
    fig.colorbar(cf, ax=ax, label="f(x, y) [1/m²]", shrink=0.9)
    ax.plot(bnd[:, 0], bnd[:, 1], color="red", lw=2.0, gid=GID_REGION,
            label=f"k = {k:g} region (ellipse)")
    ax.plot([mu[0]], [mu[1]], marker="o", color="black", ls="none", label="μ (eq 1)")
    ax.set_xlim(xs[0], xs[-1])
    ax.set_ylim(ys[0], ys[-1])
    ax.text(
        0.02, 0.02,
        f"σx = {sx:.3f} m, σy = {sy:.3f} m, ρ = {rho:.2f}\n"
        f"semi-axes a = {a:.3f} m, b = {b:.3f} m",
        transform=ax.transAxes, fontsize=8, color="white", va="bottom",
    )
    _finish_axes(ax, "(b) view from above")
    fig.suptitle(title or "Prediction density, eq (2)", fontsize=11)
    return fig


# --- Figs. 5-8 ---------------------------------------------------------------------------


def plot_obstacle_paths(
    tracks: ObstacleTracks,
    *,
    upto: int | None = None,
    title: str | None = None,
    start: ArrayLike | None = None,
    goal: ArrayLike | None = None,
) -> Figure:
    """Figs. 5–8: the obstacle path(s), a dot per sample, the start a square.

    Parameters
    ----------
    upto : last sample drawn (default: all); e.g. an episode's step count, so the figure
        covers the time the robot is on its way.
    start, goal : the robot's, drawn in grey for orientation when given.
    """
    fig = Figure(figsize=(7.6, 5.8), layout="constrained")
    ax = fig.add_subplot()
    _draw_tracks(ax, tracks, upto=upto)
    last = tracks.n_samples if upto is None else upto + 1
    pts = [tracks.positions[:last][tracks.present[:last]]]
    for p, marker, lab in ((start, "o", "robot start"), (goal, "*", "robot goal")):
        if p is not None:
            q = np.asarray(p, dtype=np.float64)
            ax.plot([q[0]], [q[1]], marker=marker, color="grey", ms=10, ls="none", label=lab)
            pts.append(q[None])
    _set_limits(ax, np.concatenate(pts), margin=0.8)
    _finish_axes(ax, title or "Obstacle trajectory", legend="outside")
    return fig


# --- Figs. 9-12 --------------------------------------------------------------------------


def _episode_points(result: EpisodeResult, goal: FloatArray | None) -> FloatArray:
    """Everything an episode map must show: the robot path, the obstacles during the
    episode, the goal."""
    last = result.steps + 1
    tr = result.tracks
    pts = [result.robot, tr.positions[:last][tr.present[:last]]]
    if goal is not None:
        pts.append(goal[None])
    return np.concatenate(pts)


def plot_episode(
    result: EpisodeResult,
    regions_at: Sequence[int] | None = None,
    *,
    window: int = 5,
    k: float = 2.0,
    robot_radius: float = 0.3,
    goal: ArrayLike | None = None,
    close_up: float = 2.4,
    title: str | None = None,
    static: StaticMap | None = None,
) -> Figure:
    """Figs. 9–12: robot and obstacle paths, start and goal, and the closest approach.

    Left, the map of the episode (obstacles drawn for the episode's duration). Right, a
    close-up of the closest approach (swept, :func:`closest_approach`), where both bodies
    are drawn as discs of their true radii — the robot ``robot_radius``, the obstacle its
    radius in the tracks — so an overlap shows; the discs are also on the map.

    Parameters
    ----------
    regions_at : steps at which to draw every obstacle's prediction region, the one the
        planner computed there (:func:`region_at_step`); ``None``: none.
    goal : the goal to mark; default the paper suite's goal for its patterns, otherwise the
        end of a successful path.
    close_up : side of the close-up view, metres.
    static : the walls and furniture to draw (e.g. ``scenario.static``); ``None``: none.

    With ``states`` (a robot model) the robot's heading is drawn along the path (at most
    :data:`PATH_HEADINGS` arrows on the map; in the close-up at both ends of the step of
    the closest approach).
    """
    g = _goal_of(result, goal)
    tr = result.tracks
    has_obstacles = tr.n_obstacles > 0
    fig = Figure(figsize=(12.8 if has_obstacles else 8.4, 6.2), layout="constrained")
    ax = fig.add_subplot(1, 2, 1) if has_obstacles else fig.add_subplot()
    pts = _episode_points(result, g)
    span = _set_limits(ax, pts, margin=0.8)
    if regions_at:
        _draw_regions(ax, tr, regions_at, span, window, k)
    _draw_static(ax, static)
    _draw_tracks(ax, tr, upto=result.steps)
    _draw_robot_path(ax, result.robot, g)
    theta = _headings(result)
    _draw_path_headings(ax, result.robot, theta, robot_radius)
    if has_obstacles:
        ca = closest_approach(result)
        r_obs = float(tr.radius[ca.obstacle])
        _draw_discs(ax, ca, robot_radius, r_obs)
        _set_limits(ax, pts, margin=0.8)
        _finish_axes(ax, title or _episode_title(result, robot_radius), legend="below")

        cx = fig.add_subplot(1, 2, 2)
        centre = 0.5 * (ca.robot + ca.obstacle_pos)
        overlap = ca.distance < robot_radius + r_obs
        half = max(close_up / 2, 0.5 * ca.distance + max(robot_radius, r_obs) + 0.2)
        if regions_at:
            _draw_regions(cx, tr, regions_at, 2 * half, window, k)
        _draw_static(cx, static, labels=False)
        _draw_tracks(cx, tr, upto=result.steps, labels=False)
        cx.plot(result.robot[:, 0], result.robot[:, 1], color=ROBOT_COLOR, lw=1.6, marker=".",
                ms=5)
        if theta is not None:  # at both ends of the interval of the closest approach
            ends = np.arange(ca.step, min(ca.step + 2, result.steps + 1))
            _draw_headings(cx, result.robot[ends], theta[ends], robot_radius)
        _draw_discs(cx, ca, robot_radius, r_obs, labels=False)
        cx.plot(*np.stack([ca.robot, ca.obstacle_pos]).T, color="black", lw=1.0, ls=":",
                label=f"centre distance {ca.distance:.3f} m "
                      f"{'<' if overlap else '≥'} {robot_radius:g} + {r_obs:g} m:\n"
                      f"{'the discs overlap' if overlap else 'no overlap'}")
        cx.set_xlim(centre[0] - half, centre[0] + half)
        cx.set_ylim(centre[1] - half, centre[1] + half)
        _finish_axes(cx, f"close-up: closest approach in step {ca.step}→{ca.step + 1}")
    else:
        _set_limits(ax, pts, margin=0.8)
        _finish_axes(ax, title or _episode_title(result, robot_radius), legend="outside")
    return fig


# --- Figs. 13-14 -------------------------------------------------------------------------


def plot_region_at_closest(
    result: EpisodeResult,
    window: int = 5,
    k: float = 2.0,
    *,
    p0: float = 1.0,
    robot_radius: float = 0.3,
    title: str | None = None,
) -> Figure:
    """Figs. 13–14: the prediction region at the step of closest approach.

    With ``i`` the interval of the closest approach, this draws what the planner saw when
    it planned that step: the robot at ``X_i``, the closest obstacle's observed history up
    to sample ``i``, its prediction region (``predict_region`` of that history: centre μ
    predicts sample ``i + 1``), ``X_d`` (the region's point nearest ``X_i``) and the
    repulsion's reach ``p0`` (Table I) around the robot; also where the obstacle really was
    at ``i + 1`` and the two discs at the closest approach. A degenerate region is drawn
    as a point / segment and the annotation says so, with its semi-axes in metres.
    """
    ca = closest_approach(result)
    i = ca.step
    region, hist = region_at_step(result.tracks, i, ca.obstacle, window, k)
    x_i = result.robot[i]
    x_d = region.nearest_point(x_i)
    actual = result.tracks.positions[min(i + 1, result.tracks.n_samples - 1), ca.obstacle]
    used = hist[-(window + 1) :]
    r_obs = float(result.tracks.radius[ca.obstacle])
    lo = max(0, i - 3 * window)
    robot_seg = result.robot[lo : i + 2]

    fig = Figure(figsize=(11.0, 7.0), layout="constrained")
    ax = fig.add_subplot()
    view = np.concatenate([used, region.boundary(64), x_i[None], region.mean[None],
                           actual[None], x_d[None], ca.robot[None], ca.obstacle_pos[None]])
    span = _set_limits(ax, view, margin=0.7)
    desc = _draw_region(ax, region, span, label=f"prediction region (k = {k:g})")

    c = _obstacle_color(ca.obstacle)
    top: dict[str, Any] = {"zorder": 6, "ls": "none"}
    ax.plot(robot_seg[:, 0], robot_seg[:, 1], color=ROBOT_COLOR, lw=1.0, alpha=0.6, marker=".",
            ms=4, label="robot path")
    ax.plot(hist[:, 0], hist[:, 1], color=c, lw=1.0, alpha=0.5, marker=".", ms=4)
    ax.plot(used[:, 0], used[:, 1], color=c, lw=1.8, marker="o", ms=5,
            label=f"obstacle history used (last {len(used) - 1} movements)")
    ax.plot([used[-1, 0]], [used[-1, 1]], marker="s", color=c, ms=8, **top,
            label=f"obstacle r_i at step {i} (its current position)")
    ax.plot([actual[0]], [actual[1]], marker="o", mfc="none", mec=c, ms=12, mew=1.5, **top,
            label=f"obstacle's actual position at step {i + 1}")
    ax.plot([region.mean[0]], [region.mean[1]], marker="x", color="black", ms=9, mew=2, **top,
            label="μ: predicted position, eq (1)")
    ax.add_patch(Circle((float(x_i[0]), float(x_i[1])), p0, fill=False, ls="--", ec="grey",
                        label=f"repulsion reach p0 = {p0:g} m around X"))
    ax.plot([x_i[0]], [x_i[1]], marker="o", color=ROBOT_COLOR, mec="white", ms=9, **top,
            label=f"robot X at step {i}")
    ax.plot([x_i[0], x_d[0]], [x_i[1], x_d[1]], color="black", lw=0.9, ls=":")
    ax.plot([x_d[0]], [x_d[1]], marker="+", color="black", ms=14, mew=2, **top,
            label="X_d: the region's point nearest X")
    _draw_discs(ax, ca, robot_radius, r_obs)

    dist_xd = float(np.linalg.norm(x_i - x_d))
    err = float(np.linalg.norm(region.mean - actual))
    text = (
        f"{desc}\n"
        f"|X − X_d| = {_fmt_m(dist_xd)} ({'inside' if dist_xd <= p0 else 'outside'} "
        f"p0 = {p0:g} m), |X − r_i| = {_fmt_m(float(np.linalg.norm(x_i - used[-1])))}\n"
        f"prediction error |μ − r_(i+1)| = {_fmt_m(err)}\n"
        f"closest approach in step {i}→{i + 1}: centre distance {ca.distance:.3f} m "
        f"(radii {robot_radius:g} + {r_obs:g} m)"
    )
    ring = np.stack([np.cos(np.linspace(0, 2 * np.pi, 48)),
                     np.sin(np.linspace(0, 2 * np.pi, 48))], axis=-1)
    pts = np.concatenate([view, robot_seg, hist, x_i + p0 * ring, ca.robot + robot_radius * ring,
                          ca.obstacle_pos + r_obs * ring])
    x, y, ha, va = _emptiest_corner(ax, pts)
    ax.text(x, y, text, transform=ax.transAxes, fontsize=7.5, ha=ha, va=va, zorder=10,
            multialignment="left",
            bbox={"boxstyle": "round", "fc": "white", "alpha": 0.9})
    _set_limits(ax, view, margin=0.7)
    _finish_axes(
        ax,
        title or (f"{result.scenario} / {result.planner}, seed {result.seed}: "
                  f"prediction region at the closest approach (step {i})"),
        legend="outside",
    )
    return fig


def _emptiest_corner(ax: Axes, points: FloatArray) -> tuple[float, float, str, str]:
    """Axes coordinates and alignment of the corner with the fewest ``points`` near it."""
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    u = (points[:, 0] - x0) / (x1 - x0)
    v = (points[:, 1] - y0) / (y1 - y0)
    corners = [(0.02, 0.02, "left", "bottom"), (0.98, 0.02, "right", "bottom"),
               (0.02, 0.98, "left", "top"), (0.98, 0.98, "right", "top")]
    counts = [
        int(np.sum((np.abs(u - cx) < 0.6) & (np.abs(v - cy) < 0.3))) for cx, cy, _, _ in corners
    ]
    return corners[int(np.argmin(counts))]


# --- animation ---------------------------------------------------------------------------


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
    static: StaticMap | None = None,
) -> None:
    """Draw sample ``step`` of ``result`` (an episode, finished or so far) on ``ax``.

    ``view``: points ``(M, 2)`` the axes must show (default: the whole episode).
    ``static``: the walls and furniture to draw. With ``states`` (a robot model), an arrow
    on the robot's disc shows its heading.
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
    _draw_static(ax, static)
    _draw_tracks(ax, tr, upto=step)
    _draw_robot_path(ax, result.robot[: step + 1], g)
    ax.add_patch(Circle((float(x[0]), float(x[1])), robot_radius, fc=ROBOT_COLOR, alpha=0.35,
                        label=f"robot (r = {robot_radius:g} m)"))
    _draw_frame_heading(ax, result, step, robot_radius, label="robot heading")
    for j in np.flatnonzero(tr.present[step]):
        ax.add_patch(Circle((float(tr.positions[step, j, 0]), float(tr.positions[step, j, 1])),
                            float(tr.radius[j]), fc=_obstacle_color(int(j)), alpha=0.35))
    _set_limits(ax, pts, margin=0.8)
    _finish_axes(ax, title or _frame_title(result, step), legend="none")
    ax.legend(loc="upper left", bbox_to_anchor=(1.03, 1.0), fontsize=7, borderaxespad=0.0)


def _draw_frame_heading(
    ax: Axes, result: EpisodeResult, step: int, robot_radius: float, *,
    color: str = "black", label: str | None = None,
) -> None:
    """The heading arrow on the robot's disc at sample ``step`` (nothing without states)."""
    theta = _headings(result)
    if theta is not None:
        _draw_headings(ax, result.robot[step][None], theta[step : step + 1], robot_radius,
                       color=color, label=label)


def _frame_title(result: EpisodeResult, step: int) -> str:
    return (f"{result.scenario} / {result.planner}, seed {result.seed}: step {step} "
            f"of {result.steps} (episode: {result.status})")


def animate_episode(
    result: EpisodeResult,
    path_gif: str | Path,
    window: int = 5,
    k: float = 2.0,
    *,
    fps: int = 4,
    dpi: int = 80,
    robot_radius: float = 0.3,
    goal: ArrayLike | None = None,
    static: StaticMap | None = None,
) -> Path:
    """Write a GIF of the episode: one frame per step with each obstacle's paper region.

    Frame ``i`` shows the paths up to sample ``i``, both bodies as discs of their true
    radii, and the paper's regions (eq 1–14, ``window``, ``k``) at step ``i`` (predicting
    ``i + 1``) with their ``X_d`` — the regions the ``paper`` planner plans with. For the
    regions of any planner, :func:`probavoid.envs.render.write_episode_gif`. ``static``:
    the walls and furniture to draw (:func:`draw_episode_frame`). Returns the path written.
    """
    out = Path(path_gif)
    out.parent.mkdir(parents=True, exist_ok=True)
    g = _goal_of(result, goal)
    allpts = _episode_points(result, g)
    fig = episode_figure()
    ax = fig.axes[0]

    def draw(i: int) -> list[Any]:
        draw_episode_frame(ax, result, i, goal=g, view=allpts, window=window, k=k,
                           robot_radius=robot_radius, static=static)
        return []

    anim = FuncAnimation(fig, draw, frames=result.steps + 1, blit=False)
    anim.save(str(out), writer=PillowWriter(fps=fps), dpi=dpi)
    return out


# --- benchmark figures (the CLI's ``bench --out``) ----------------------------------------

#: Colours of the episode statuses in :func:`plot_outcomes`.
STATUS_COLORS = {"success": "tab:green", "collision": "tab:red", "timeout": "tab:orange",
                 "stuck": "tab:grey"}
_PLANNER_COLORS = ("tab:blue", "tab:green", "tab:purple", "tab:cyan", "tab:olive", "tab:brown",
                   "black")


def plot_outcomes(df: Any, *, title: str | None = None) -> Figure:
    """Fraction of episodes per status, a stacked bar per planner.

    ``df``: one row per episode with columns ``planner`` and ``status`` (the table of
    :func:`probavoid.bench.run_bench`).
    """
    planners = list(dict.fromkeys(df["planner"]))
    fig = Figure(figsize=(max(5.0, 1.1 * len(planners) + 3.0), 4.4), layout="constrained")
    ax = fig.add_subplot()
    bottom = np.zeros(len(planners))
    x = np.arange(len(planners))
    for status, color in STATUS_COLORS.items():
        frac = np.array([float((df[df["planner"] == p]["status"] == status).mean())
                         for p in planners])
        ax.bar(x, frac, bottom=bottom, color=color, label=status, width=0.65)
        bottom += frac
    counts = [int((df["planner"] == p).sum()) for p in planners]
    ax.set_xticks(x, [f"{p}\n(n = {n})" for p, n in zip(planners, counts, strict=True)])
    ax.set_ylim(0.0, 1.0)
    ax.set_ylabel("fraction of episodes")
    ax.grid(True, axis="y", alpha=0.35)
    ax.set_title(f"{title + ': ' if title else ''}episode outcomes", fontsize=10)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside right upper", fontsize=8)
    return fig


def plot_clearances(df: Any, *, title: str | None = None, collision_at: float = 0.0) -> Figure:
    """Distribution of the per-episode minimum clearance (metres) per planner, as box plots
    with every episode as a dot; the line at ``collision_at`` separates collisions."""
    planners = list(dict.fromkeys(df["planner"]))
    fig = Figure(figsize=(max(5.0, 1.1 * len(planners) + 3.0), 4.4), layout="constrained")
    ax = fig.add_subplot()
    data = []
    for p in planners:
        v = np.asarray(df[df["planner"] == p]["min_clearance"], dtype=np.float64)
        data.append(v[np.isfinite(v)])
    ax.boxplot(data, positions=np.arange(len(planners)), widths=0.5, showfliers=False)
    rng = np.random.default_rng(0)  # jitter only, fixed for reproducible figures
    for i, v in enumerate(data):
        ax.plot(i + rng.uniform(-0.18, 0.18, v.size), v, ".", ms=5, alpha=0.7,
                color=_PLANNER_COLORS[i % len(_PLANNER_COLORS)])
    ax.axhline(collision_at, color="tab:red", lw=1.0, ls="--", label="contact (clearance 0)")
    ax.set_xticks(np.arange(len(planners)), planners)
    ax.set_ylabel("minimum clearance [m]")
    ax.grid(True, axis="y", alpha=0.35)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(f"{title + ': ' if title else ''}minimum clearance per episode", fontsize=10)
    return fig


def _comparison_points(results: dict[str, EpisodeResult]) -> FloatArray:
    return np.concatenate([_episode_points(r, _goal_of(r, None)) for r in results.values()])


def _draw_planner_path(
    ax: Axes, result: EpisodeResult, color: str, robot_radius: float, label: str | None = None
) -> None:
    """One planner's robot path in ``color``, an open circle where it ended and, with a
    robot model, its heading along the way."""
    robot = result.robot
    ax.plot(robot[:, 0], robot[:, 1], color=color, lw=1.6, marker=".", ms=3, label=label)
    ax.plot([robot[-1, 0]], [robot[-1, 1]], marker="o", mfc="none", mec=color, ms=8, ls="none")
    _draw_path_headings(ax, robot, _headings(result), robot_radius, color=color, label=None)


def _check_comparison(results: dict[str, EpisodeResult]) -> EpisodeResult:
    if not results:
        raise ValueError("results: no episodes to compare")
    return next(iter(results.values()))


def plot_comparison(
    results: dict[str, EpisodeResult],
    *,
    title: str | None = None,
    goal: ArrayLike | None = None,
    static: StaticMap | None = None,
    robot_radius: float = 0.3,
) -> Figure:
    """Several planners on the same episode: every robot path over the shared obstacle
    paths (drawn for the longest episode), each planner's outcome in the legend.

    ``static``: the walls and furniture to draw. A result with ``states`` (a robot model)
    gets heading arrows along its path in its colour (``robot_radius`` sets their length).
    """
    first = _check_comparison(results)
    longest = max(results.values(), key=lambda r: r.steps)
    g = _goal_of(first, goal)
    fig = Figure(figsize=(9.4, 6.4), layout="constrained")
    ax = fig.add_subplot()
    pts = _comparison_points(results)
    _draw_static(ax, static)
    _draw_tracks(ax, longest.tracks, upto=longest.steps)
    for n, (name, r) in enumerate(results.items()):
        _draw_planner_path(ax, r, _PLANNER_COLORS[n % len(_PLANNER_COLORS)], robot_radius,
                           label=f"{name}: {r.status}, min clearance {r.min_clearance:.2f} m")
    ax.plot([first.robot[0, 0]], [first.robot[0, 1]], marker="o", color="black", ms=9,
            ls="none", label="robot start")
    if g is not None:
        ax.plot([g[0]], [g[1]], marker="*", color="gold", mec="black", ms=16, ls="none",
                label="goal")
    _set_limits(ax, pts, margin=0.8)
    _finish_axes(ax, title or f"{first.scenario}, seed {first.seed}: planners compared",
                 legend="outside")
    return fig


#: Panels per row of :func:`plot_side_by_side`.
SIDE_BY_SIDE_COLUMNS = 4


def plot_side_by_side(
    results: dict[str, EpisodeResult],
    *,
    title: str | None = None,
    goal: ArrayLike | None = None,
    static: StaticMap | None = None,
    robot_radius: float = 0.3,
) -> Figure:
    """Several planners on the same seed of a suite whose humans react to the robot (live
    obstacles: doorway, dense, ``--visible``): one panel per planner, each with the humans of
    its own episode, the walls, the robot's path and heading, its outcome in the title.
    (:func:`plot_comparison` draws one set of obstacle paths for all, right only when the
    obstacles do not depend on the robot.)"""
    first = _check_comparison(results)
    g = _goal_of(first, goal)
    pts = np.concatenate([_comparison_points(results)]
                         + [r.tracks.positions[: r.steps + 1][r.tracks.present[: r.steps + 1]]
                            for r in results.values()])  # fmt: skip
    n = len(results)
    cols = min(n, SIDE_BY_SIDE_COLUMNS)
    rows = -(-n // cols)
    fig = Figure(figsize=(3.6 * cols + 0.4, 4.6 * rows + 0.6), layout="constrained")
    grid = fig.subplots(rows, cols, sharex=True, sharey=True, squeeze=False).ravel()
    for ax in grid[n:]:
        ax.set_visible(False)
    for ax, (name, r) in zip(grid[:n], results.items(), strict=True):
        _draw_static(ax, static, labels=False)
        _draw_tracks(ax, r.tracks, upto=r.steps, labels=False)
        _draw_planner_path(ax, r, ROBOT_COLOR, robot_radius)
        ax.plot([r.robot[0, 0]], [r.robot[0, 1]], marker="o", color=ROBOT_COLOR, ms=8,
                ls="none")
        if g is not None:
            ax.plot([g[0]], [g[1]], marker="*", color="gold", mec="black", ms=14, ls="none")
        _set_limits(ax, pts, margin=0.5)
        _finish_axes(ax, f"{name}: {r.status}, {r.time_s:.1f} s", legend="none")
    fig.suptitle(title or f"{first.scenario}, seed {first.seed}: each planner's own episode "
                 "(robot blue, humans in colour, squares their starts)")
    return fig


def animate_comparison(
    results: dict[str, EpisodeResult],
    path_gif: str | Path,
    *,
    fps: int = 4,
    dpi: int = 80,
    robot_radius: float = 0.3,
    goal: ArrayLike | None = None,
    static: StaticMap | None = None,
) -> Path:
    """A GIF of several planners on the same episode: one frame per step, each robot as a
    disc of its true radius (a finished robot stays where it ended), with its heading
    when the result has ``states``; ``static``: the walls and furniture to draw."""
    first = _check_comparison(results)
    longest = max(results.values(), key=lambda r: r.steps)
    tr = longest.tracks
    g = _goal_of(first, goal)
    pts = _comparison_points(results)
    out = Path(path_gif)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig = Figure(figsize=(8.6, 5.6))
    fig.subplots_adjust(left=0.08, right=0.6, bottom=0.1, top=0.92)
    ax = fig.add_subplot()

    def draw(i: int) -> list[Any]:
        ax.clear()
        _draw_static(ax, static)
        _draw_tracks(ax, tr, upto=i)
        for j in np.flatnonzero(tr.present[i]):
            ax.add_patch(Circle((float(tr.positions[i, j, 0]), float(tr.positions[i, j, 1])),
                                float(tr.radius[j]), fc=_obstacle_color(int(j)), alpha=0.35))
        for n, (name, r) in enumerate(results.items()):
            c = _PLANNER_COLORS[n % len(_PLANNER_COLORS)]
            s = min(i, r.steps)
            ax.plot(r.robot[: s + 1, 0], r.robot[: s + 1, 1], color=c, lw=1.4,
                    label=f"{name} ({r.status})")
            ax.add_patch(Circle((float(r.robot[s, 0]), float(r.robot[s, 1])), robot_radius,
                                fc=c, alpha=0.35))
            _draw_frame_heading(ax, r, s, robot_radius, color=c)
        if g is not None:
            ax.plot([g[0]], [g[1]], marker="*", color="gold", mec="black", ms=14, ls="none",
                    label="goal")
        _set_limits(ax, pts, margin=0.8)
        _finish_axes(ax, f"{first.scenario}, seed {first.seed}: step {i}", legend="none")
        ax.legend(loc="upper left", bbox_to_anchor=(1.03, 1.0), fontsize=7, borderaxespad=0.0)
        return []

    anim = FuncAnimation(fig, draw, frames=longest.steps + 1, blit=False)
    anim.save(str(out), writer=PillowWriter(fps=fps), dpi=dpi)
    return out
