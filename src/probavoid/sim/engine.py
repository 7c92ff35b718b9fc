"""The episode loop: observe, plan, move, check the swept collision, score (SPEC §4)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from probavoid.planners.base import EpisodeInfo, Planner, make_planner
from probavoid.sim.collision import swept_min_distance
from probavoid.sim.scenario import ObstacleTracks, Scenario

__all__ = ["EpisodeResult", "simulate", "observe_histories", "MAX_HISTORY"]

FloatArray = NDArray[np.float64]
Status = Literal["success", "collision", "timeout", "stuck"]

#: Positions of each obstacle handed to the planner per step (most recent last).
MAX_HISTORY = 20


@dataclass(frozen=True)
class EpisodeResult:
    """One episode: what happened and the metrics of SPEC §4.

    ``status`` is exactly one of ``success`` (goal reached, no collision, in time),
    ``collision``, ``timeout`` or ``stuck``. ``min_distance`` is the smallest centre
    distance (swept over each step), ``min_clearance`` the same less both radii.
    ``discomfort_frequency`` is the fraction of steps whose clearance fell below the
    scenario's ``discomfort_dist``; ``mean_discomfort_clearance`` their mean clearance
    (NaN-free: 0.0 when there were none).
    """

    scenario: str
    planner: str
    seed: int
    status: Status
    steps: int
    time_s: float
    path_length: float
    min_distance: float
    min_clearance: float
    discomfort_frequency: float
    mean_discomfort_clearance: float
    reached_goal: bool
    collided: bool
    first_collision_step: int | None
    robot: FloatArray = field(repr=False)  # (steps + 1, 2)
    tracks: ObstacleTracks = field(repr=False)
    step_clearance: FloatArray = field(repr=False)  # (steps,) min over obstacles

    @property
    def success(self) -> bool:
        return self.status == "success"

    def metrics(self) -> dict[str, Any]:
        """The scalar metrics as plain Python values (the CLI's ``--json`` object)."""
        return {
            "scenario": self.scenario,
            "planner": self.planner,
            "seed": self.seed,
            "status": self.status,
            "reached_goal": self.reached_goal,
            "collided": self.collided,
            "steps": self.steps,
            "time_s": self.time_s,
            "path_length": self.path_length,
            "min_distance": self.min_distance,
            "min_clearance": self.min_clearance,
            "discomfort_frequency": self.discomfort_frequency,
            "mean_discomfort_clearance": self.mean_discomfort_clearance,
            "first_collision_step": self.first_collision_step,
        }


def observe_histories(
    tracks: ObstacleTracks, step: int, max_history: int = MAX_HISTORY
) -> tuple[list[FloatArray], NDArray[np.intp]]:
    """What the robot sees at ``step``: each present obstacle's positions since it last
    appeared (at most ``max_history``), and the obstacles' indices."""
    lo = max(0, step + 1 - max_history)
    present = tracks.present[lo : step + 1]
    visible = np.flatnonzero(present[-1])
    histories = []
    for j in visible:
        col = present[:, j]
        absent = np.flatnonzero(~col)
        first = absent[-1] + 1 if absent.size else 0
        histories.append(tracks.positions[lo + first : step + 1, j])
    return histories, visible


def simulate(
    scenario: Scenario,
    planner: str | Planner = "paper",
    seed: int = 0,
    **params: Any,
) -> EpisodeResult:
    """Run one seeded episode of ``scenario`` with ``planner`` (a name or an instance).

    The same seed gives the same obstacle motion for every planner. ``params`` are passed
    to :func:`~probavoid.planners.make_planner` when ``planner`` is a name.
    """
    if isinstance(planner, str):
        plan = make_planner(planner, **params)
    else:
        if params:
            raise ValueError("params: only allowed when planner is given by name")
        plan = planner
    tracks = scenario.obstacles(int(seed))
    if tracks.n_samples < scenario.max_steps + 1:
        raise ValueError(
            f"obstacles: {tracks.n_samples} samples, need max_steps + 1 = {scenario.max_steps + 1}"
        )
    plan.reset(
        EpisodeInfo(
            dt=scenario.dt,
            speed=scenario.robot_speed,
            robot_radius=scenario.robot_radius,
            obstacle_radius=float(tracks.radius.max()) if tracks.n_obstacles else 0.0,
            reference=scenario.reference,
        )
    )
    radii = scenario.robot_radius + tracks.radius
    goal = scenario.goal
    x = scenario.start.copy()
    robot = [x.copy()]
    clear_steps: list[float] = []
    min_dist = np.inf
    min_clear = np.inf
    first_collision: int | None = None
    best_goal_dist = float(np.linalg.norm(goal - x))
    best_at = 0
    status: Status = "timeout"
    reached = best_goal_dist <= scenario.goal_tolerance

    # Distances at t = 0, before anyone moves.
    p0 = tracks.present[0]
    if np.any(p0):
        d0 = np.linalg.norm(tracks.positions[0, p0] - x, axis=-1)
        min_dist = float(d0.min())
        min_clear = float((d0 - radii[p0]).min())
        if min_clear < 0:
            first_collision = 0

    steps = 0
    if reached:
        status = "success"
    for i in range(scenario.max_steps):
        if reached or (first_collision is not None and scenario.stop_on_collision):
            break
        histories, _ = observe_histories(tracks, i)
        x_next = np.asarray(plan.plan(x, goal, histories, scenario.dt), dtype=np.float64)
        if x_next.shape != (2,) or not np.all(np.isfinite(x_next)):
            raise RuntimeError(f"planner {plan.name!r} returned {x_next!r} at step {i}")
        steps = i + 1
        now, nxt = tracks.present[i], tracks.present[i + 1]
        step_clear = np.inf
        if np.any(nxt):
            both = now & nxt
            d = np.full(tracks.n_obstacles, np.inf)
            d[both] = swept_min_distance(
                x, x_next, tracks.positions[i, both], tracks.positions[i + 1, both]
            )
            appear = nxt & ~now  # seen only at the end of the step
            d[appear] = np.linalg.norm(tracks.positions[i + 1, appear] - x_next, axis=-1)
            c = d - radii
            step_clear = float(c[nxt].min())
            min_dist = min(min_dist, float(d[nxt].min()))
            min_clear = min(min_clear, step_clear)
            if step_clear < 0 and first_collision is None:
                first_collision = steps
        clear_steps.append(step_clear)
        x = x_next
        robot.append(x.copy())
        gd = float(np.linalg.norm(goal - x))
        if gd <= scenario.goal_tolerance:
            reached = True
        if gd < best_goal_dist - scenario.stuck_progress:
            best_goal_dist, best_at = gd, steps
        elif steps - best_at >= scenario.stuck_steps and not reached:
            status = "stuck"
            break
    if first_collision is not None:
        status = "collision"
    elif reached:
        status = "success"

    traj = np.array(robot)
    path = float(np.linalg.norm(np.diff(traj, axis=0), axis=-1).sum())
    cs = np.array(clear_steps, dtype=np.float64)
    disc = cs < scenario.discomfort_dist
    return EpisodeResult(
        scenario=scenario.name,
        planner=plan.name,
        seed=int(seed),
        status=status,
        steps=steps,
        time_s=steps * scenario.dt,
        path_length=path,
        min_distance=float(min_dist) if np.isfinite(min_dist) else float("inf"),
        min_clearance=float(min_clear) if np.isfinite(min_clear) else float("inf"),
        discomfort_frequency=float(disc.mean()) if cs.size else 0.0,
        mean_discomfort_clearance=float(cs[disc].mean()) if np.any(disc) else 0.0,
        reached_goal=bool(reached),
        collided=first_collision is not None,
        first_collision_step=first_collision,
        robot=traj,
        tracks=tracks,
        step_clearance=cs,
    )
