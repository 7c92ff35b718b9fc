"""An episode as a Foxglove MCAP file: the robot, people, regions and walls as scene
entities on one timeline (the ``foxglove`` extra, ``foxglove-sdk``).

:func:`write_episode_mcap` writes one ``foxglove.SceneUpdate`` on :data:`SCENE_TOPIC` per
sample ``i = 0..steps``, logged at ``t = i * dt`` seconds (from 0), all in the frame
``odom``. Each update holds the whole scene at that sample, so any point of the timeline
shows it alone:

=====================  ===========================================================
entity id              what
=====================  ===========================================================
``goal``               a green disc at the goal
``walls``              the static map (only with walls): segments as lines, polygons
                       as closed outlines, circles as grey cylinders
``robot``              a blue cylinder of the robot's radius (and, for a robot model,
                       an arrow along its heading)
``robot_path``         the robot's path up to the sample
``person/<j>``         each obstacle present at the sample, a cylinder of its radius
``region/<j>``         the ``k``-sigma region the planner plans with for obstacle
                       ``j`` (a flat orange elliptic cylinder), for a planner with
                       regions
=====================  ===========================================================

An obstacle (or its region) that was in the previous update and is gone is deleted by id.
Open the file in Foxglove and add a 3D panel (the display frame ``odom``).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from probavoid.ros.bag import to_ns
from probavoid.ros.messages import ellipse_axes

if TYPE_CHECKING:
    from probavoid.planners.base import Planner
    from probavoid.sim.batch import EpisodeResult
    from probavoid.sim.scenario import Scenario

__all__ = ["FRAME_ID", "SCENE_TOPIC", "write_episode_mcap"]

#: The topic of the scene updates.
SCENE_TOPIC = "/scene"
#: The frame every entity is in.
FRAME_ID = "odom"

_HEIGHT = 1.0  # m, how tall robot and people are drawn
_ROBOT = (0.12, 0.35, 0.85, 0.8)
_PERSON = (0.85, 0.2, 0.2, 0.8)
_REGION = (1.0, 0.45, 0.1, 0.35)
_WALL = (0.25, 0.25, 0.25, 1.0)
_GOAL = (0.1, 0.7, 0.2, 0.8)


def write_episode_mcap(
    path: str | Path,
    result: EpisodeResult,
    scenario: Scenario,
    planner: Planner | None = None,
) -> int:
    """Write ``result`` (an episode of ``scenario``) as the Foxglove MCAP file ``path``
    (which must not exist; its directory is made if need be); the number of scene updates
    written (``steps + 1``). ``planner``: one of the name and parameters that ran, reset
    with the episode's :class:`~probavoid.planners.base.EpisodeInfo`, for the regions
    (``None``: none)."""
    import foxglove
    from foxglove import messages as fm
    from foxglove.channels import SceneUpdateChannel

    from probavoid.envs.render import step_regions

    p = Path(path)
    if p.exists():
        raise ValueError(f"{p}: exists already (not overwritten)")
    p.parent.mkdir(parents=True, exist_ok=True)

    def color(rgba: tuple[float, float, float, float]) -> Any:
        return fm.Color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])

    def pose(x: float, y: float, z: float = 0.0, yaw: float = 0.0) -> Any:
        return fm.Pose(position=fm.Vector3(x=float(x), y=float(y), z=float(z)),
                       orientation=fm.Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2),
                                                 w=math.cos(yaw / 2)))

    def disc(x: float, y: float, dx: float, dy: float, h: float, rgba: Any,
             yaw: float = 0.0) -> Any:
        return fm.CylinderPrimitive(pose=pose(x, y, h / 2, yaw),
                                    size=fm.Vector3(x=float(dx), y=float(dy), z=float(h)),
                                    bottom_scale=1.0, top_scale=1.0, color=color(rgba))

    def line(points: Any, kind: Any, rgba: Any, thickness: float = 0.05) -> Any:
        return fm.LinePrimitive(type=kind, pose=pose(0.0, 0.0), thickness=thickness,
                                points=[fm.Point3(x=float(a), y=float(b), z=0.0)
                                        for a, b in np.asarray(points).reshape(-1, 2)],
                                color=color(rgba))

    line_list = fm.LinePrimitiveLineType.LineList
    line_loop = fm.LinePrimitiveLineType.LineLoop
    line_strip = fm.LinePrimitiveLineType.LineStrip
    dt = float(scenario.dt)
    tr = result.tracks
    regions = step_regions(result, planner) if planner is not None else [None] * (
        result.steps + 1)
    g = np.asarray(scenario.goal, dtype=np.float64)
    static = scenario.static
    rr = float(scenario.robot_radius)

    def entity(stamp: Any, eid: str, **prims: Any) -> Any:
        return fm.SceneEntity(timestamp=stamp, frame_id=FRAME_ID, id=eid, **prims)

    walls: dict[str, Any] = {}
    if static is not None and not static.is_empty:
        lines = []
        if static.segments.shape[0]:
            lines.append(line(static.segments.reshape(-1, 2), line_list, _WALL))
        lines += [line(v, line_loop, _WALL) for v in static.polygons]
        cyl = [disc(c[0], c[1], 2 * c[2], 2 * c[2], _HEIGHT, _WALL) for c in static.circles]
        walls = {"lines": lines, "cylinders": cyl}

    ctx = foxglove.Context()  # its own: nothing logged elsewhere lands in this file
    before: set[str] = set()
    with foxglove.open_mcap(p, context=ctx):
        channel = SceneUpdateChannel(SCENE_TOPIC, context=ctx)
        for i in range(result.steps + 1):
            t = i * dt
            ns = to_ns(t)
            stamp = fm.Timestamp(int(ns // 1_000_000_000), int(ns % 1_000_000_000))
            x = result.robot[i]
            robot: dict[str, Any] = {"cylinders": [disc(x[0], x[1], 2 * rr, 2 * rr, _HEIGHT,
                                                        _ROBOT)]}
            if result.states is not None:
                theta = float(result.states[i, 2])
                robot["arrows"] = [fm.ArrowPrimitive(
                    pose=pose(x[0], x[1], _HEIGHT + 0.05, theta), shaft_length=rr,
                    shaft_diameter=0.05, head_length=0.15, head_diameter=0.12,
                    color=color(_ROBOT))]
            ents = [
                entity(stamp, "goal", cylinders=[disc(g[0], g[1], 0.3, 0.3, 0.02, _GOAL)]),
                entity(stamp, "robot", **robot),
                entity(stamp, "robot_path",
                       lines=[line(result.robot[: i + 1], line_strip, _ROBOT, 0.03)]),
            ]
            if walls:
                ents.append(entity(stamp, "walls", **walls))
            now: set[str] = set()
            if i < tr.n_samples:
                for j in np.flatnonzero(tr.present[i]):
                    q, r = tr.positions[i, j], float(tr.radius[j])
                    ents.append(entity(stamp, f"person/{j}",
                                       cylinders=[disc(q[0], q[1], 2 * r, 2 * r, _HEIGHT,
                                                       _PERSON)]))
                    now.add(f"person/{j}")
            reg = regions[i]
            if reg is not None and i < tr.n_samples:
                _, seen = _observed(tr, i)
                for n, j in enumerate(seen):
                    d1, d2, yaw = ellipse_axes(reg.covs[n], reg.k)
                    ents.append(entity(stamp, f"region/{j}", cylinders=[disc(
                        reg.means[n, 0], reg.means[n, 1], max(d1, 1e-3), max(d2, 1e-3), 0.02,
                        _REGION, yaw)]))
                    now.add(f"region/{j}")
            gone = [fm.SceneEntityDeletion(timestamp=stamp,
                                           type=fm.SceneEntityDeletionType.MatchingId, id=e)
                    for e in sorted(before - now)]
            channel.log(fm.SceneUpdate(deletions=gone, entities=ents), log_time=ns)
            before = now
    return result.steps + 1


def _observed(tracks: Any, step: int) -> tuple[list[Any], Any]:
    """The histories and obstacle indices the simulator showed the planner at ``step``
    (the order of :func:`~probavoid.envs.render.step_regions`' regions)."""
    from probavoid.sim.batch import observe_histories

    return observe_histories(tracks, step)
