"""The episode loop: observe, plan, move, check the swept collision, score (SPEC §4)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from probavoid._checks import positive_int
from probavoid.planners.base import EpisodeInfo, Planner, make_planner
from probavoid.sim.collision import swept_min_distance
from probavoid.sim.scenario import ObstacleTracks, Scenario

__all__ = [
    "EpisodeResult",
    "EpisodeStepper",
    "MAX_HISTORY",
    "episode_info",
    "observe_histories",
    "simulate",
]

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


def episode_info(scenario: Scenario, tracks: ObstacleTracks) -> EpisodeInfo:
    """What a planner is told at the start of an episode of ``scenario`` with ``tracks``."""
    return EpisodeInfo(
        dt=scenario.dt,
        speed=scenario.robot_speed,
        robot_radius=scenario.robot_radius,
        obstacle_radius=float(tracks.radius.max()) if tracks.n_obstacles else 0.0,
        reference=scenario.reference,
    )


class EpisodeStepper:
    """One episode, one step at a time: the body of :func:`simulate`'s loop.

    ``observe()`` gives what the robot sees now; ``advance(x_next)`` moves the robot there,
    checks the swept collision against the obstacles' motion over the step and updates
    the metrics; ``done`` says when the episode is over (goal, collision, stuck or time
    limit) and ``result()`` scores it. :func:`simulate` and the Gymnasium environments
    (:mod:`probavoid.envs`) both drive this, so an episode is the same whoever drives it.

    Parameters
    ----------
    scenario : the task.
    tracks : the obstacles' motion, at least ``max_steps + 1`` samples.
    seed : recorded in the result.
    planner : name recorded in the result and in error messages.
    """

    def __init__(
        self, scenario: Scenario, tracks: ObstacleTracks, seed: int = 0, planner: str = "planner"
    ) -> None:
        if tracks.n_samples < scenario.max_steps + 1:
            raise ValueError(
                f"obstacles: {tracks.n_samples} samples, "
                f"need max_steps + 1 = {scenario.max_steps + 1}"
            )
        self.scenario = scenario
        self.tracks = tracks
        self.seed = int(seed)
        self.planner = planner
        self._radii = scenario.robot_radius + tracks.radius
        self.x = scenario.start.copy()
        self._robot = [self.x.copy()]
        self._clear_steps: list[float] = []
        self.min_distance = np.inf
        self.min_clearance = np.inf
        self.first_collision: int | None = None
        self._best_goal_dist = float(np.linalg.norm(scenario.goal - self.x))
        self._best_at = 0
        self._stuck = False
        self.reached = self._best_goal_dist <= scenario.goal_tolerance
        self.steps = 0

        # Distances at t = 0, before anyone moves.
        p0 = tracks.present[0]
        if np.any(p0):
            d0 = np.linalg.norm(tracks.positions[0, p0] - self.x, axis=-1)
            self.min_distance = float(d0.min())
            self.min_clearance = float((d0 - self._radii[p0]).min())
            if self.min_clearance < 0:
                self.first_collision = 0

    @property
    def done(self) -> bool:
        """Goal reached, a collision (when the scenario stops there), stuck or time up."""
        return (
            self.reached
            or (self.first_collision is not None and self.scenario.stop_on_collision)
            or self._stuck
            or self.steps >= self.scenario.max_steps
        )

    @property
    def status(self) -> Status:
        """The episode's status so far (final once ``done``): a collision overrides
        reaching the goal; ``timeout`` until something else happened."""
        if self.first_collision is not None:
            return "collision"
        if self.reached:
            return "success"
        if self._stuck:
            return "stuck"
        return "timeout"

    @property
    def robot(self) -> FloatArray:
        """(steps + 1, 2) the robot's positions so far."""
        return np.array(self._robot)

    def observe(self, max_history: int = MAX_HISTORY) -> tuple[list[FloatArray], NDArray[np.intp]]:
        """What the robot sees now (:func:`observe_histories` at the current step)."""
        return observe_histories(self.tracks, self.steps, max_history)

    def advance(self, x_next: ArrayLike) -> float:
        """Move the robot to ``x_next`` over one step; return the step's clearance (the
        smallest over the obstacles, swept; ``inf`` with none present)."""
        if self.done:
            raise RuntimeError("episode: already over, start a new one")
        i = self.steps
        x_next = np.asarray(x_next, dtype=np.float64)
        if x_next.shape != (2,) or not np.all(np.isfinite(x_next)):
            raise RuntimeError(f"planner {self.planner!r} returned {x_next!r} at step {i}")
        scenario, tracks, x = self.scenario, self.tracks, self.x
        steps = i + 1
        self.steps = steps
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
            c = d - self._radii
            step_clear = float(c[nxt].min())
            self.min_distance = min(self.min_distance, float(d[nxt].min()))
            self.min_clearance = min(self.min_clearance, step_clear)
            if step_clear < 0 and self.first_collision is None:
                self.first_collision = steps
        self._clear_steps.append(step_clear)
        self.x = x_next
        self._robot.append(x_next.copy())
        gd = float(np.linalg.norm(scenario.goal - x_next))
        if gd <= scenario.goal_tolerance:
            self.reached = True
        if gd < self._best_goal_dist - scenario.stuck_progress:
            self._best_goal_dist, self._best_at = gd, steps
        elif steps - self._best_at >= scenario.stuck_steps and not self.reached:
            self._stuck = True
        return step_clear

    def result(self) -> EpisodeResult:
        """The episode scored (SPEC §4); call it once ``done``, or to score it so far."""
        traj = self.robot
        path = float(np.linalg.norm(np.diff(traj, axis=0), axis=-1).sum())
        cs = np.array(self._clear_steps, dtype=np.float64)
        disc = cs < self.scenario.discomfort_dist
        min_dist, min_clear = self.min_distance, self.min_clearance
        return EpisodeResult(
            scenario=self.scenario.name,
            planner=self.planner,
            seed=self.seed,
            status=self.status,
            steps=self.steps,
            time_s=self.steps * self.scenario.dt,
            path_length=path,
            min_distance=float(min_dist) if np.isfinite(min_dist) else float("inf"),
            min_clearance=float(min_clear) if np.isfinite(min_clear) else float("inf"),
            discomfort_frequency=float(disc.mean()) if cs.size else 0.0,
            mean_discomfort_clearance=float(cs[disc].mean()) if np.any(disc) else 0.0,
            reached_goal=bool(self.reached),
            collided=self.first_collision is not None,
            first_collision_step=self.first_collision,
            robot=traj,
            tracks=self.tracks,
            step_clearance=cs,
        )


def simulate(
    scenario: Scenario,
    planner: str | Planner = "paper",
    seed: int = 0,
    **params: Any,
) -> EpisodeResult:
    """Run one seeded episode of ``scenario`` with ``planner`` (a name or an instance).

    The same seed gives the same obstacle motion for every planner. ``params`` are passed
    to :func:`~probavoid.planners.make_planner` when ``planner`` is a name.

    Every episode ends: at the goal, at a collision (``stop_on_collision``), when stuck
    (``scenario.stuck_steps`` steps without progress, see :class:`Scenario`) or at
    ``scenario.max_steps``. A wrong argument is a ``ValueError`` naming it.
    """
    if not isinstance(scenario, Scenario):
        raise ValueError(f"scenario: expected a Scenario, got {type(scenario).__name__}")
    seed = positive_int(seed, "seed", allow_zero=True)
    if isinstance(planner, str):
        plan = make_planner(planner, **params)
    else:
        if params:
            raise ValueError("params: only allowed when planner is given by name")
        if not isinstance(planner, Planner):
            raise ValueError(f"planner: expected a name or a Planner, got {planner!r}")
        plan = planner
    tracks = scenario.obstacles(seed)
    if not isinstance(tracks, ObstacleTracks):
        raise ValueError(f"scenario.obstacles: returned {type(tracks).__name__}, not tracks")
    episode = EpisodeStepper(scenario, tracks, int(seed), plan.name)
    plan.reset(episode_info(scenario, tracks))
    goal = scenario.goal
    while not episode.done:
        histories, _ = episode.observe()
        episode.advance(plan.plan(episode.x, goal, histories, scenario.dt))
    return episode.result()
