"""The batch engine: many episodes stepped together — observe, plan, move, swept collision
check, metrics (SPEC §4).

Episodes may differ in start, goal, speed, radii, time limit and number of obstacles; they
share ``dt``. Every array is shaped ``(episodes, ...)``:

- obstacle tracks ``positions (E, S+1, N, 2)``, ``present (E, S+1, N)`` (padding is absent)
  and ``runs (E, S+1, N)``: how many consecutive samples up to ``t`` each obstacle has been
  present, capped at :data:`MAX_HISTORY` — so its observed history "since it last appeared"
  (:func:`observe_histories`) is the window ``positions[e, t-runs+1 : t+1, j]``;
- the robots ``x (E, 2)`` and their metrics, updated in place for the episodes still
  running.

A planner with a :meth:`~probavoid.planners.Planner.kernel` (``straight``, ``apf``,
``paper``) plans every running episode in one call of :func:`probavoid.kernel.plan_tracks`;
any other planner (``orca``, ``social-force``, ``human``, ``predictive``) runs one instance
per episode through :meth:`~probavoid.planners.Planner.plan`. The collision check and the
metrics always run batched, compiled or in numpy (:mod:`probavoid.kernel` chooses).
:func:`probavoid.simulate` and the Gymnasium environments are this engine with one episode,
so the same seed gives the same episode whatever the batch size.

Obstacles that describe themselves as a :class:`~probavoid.sim.scenario.RandomWalk` are
drawn by the compiled kernel as the episodes run (:class:`probavoid.kernel.Walk`): an
episode draws only the steps it lives, the rest of its motion when its tracks are asked
for — numpy's numbers either way. :func:`simulate_batch` returns :class:`EpisodeResults`:
the scores computed for all episodes at once (:meth:`EpisodeResults.columns`), each
:class:`EpisodeResult` built when first read.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, Literal, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from probavoid import kernel
from probavoid._checks import positive_int
from probavoid.planners.base import EpisodeInfo, Planner, make_planner
from probavoid.robot import chord_samples_each
from probavoid.sim.collision import swept_min_distance
from probavoid.sim.perception import PerceptionState
from probavoid.sim.scenario import (
    BatchTracks,
    LiveObstacles,
    ObstacleTracks,
    RandomWalk,
    Scenario,
)
from probavoid.tracker import MAX_HISTORY

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "MAX_HISTORY",
    "STATUSES",
    "BatchEpisodes",
    "EpisodeResult",
    "EpisodeResults",
    "StudySummary",
    "episode_info",
    "observe_histories",
    "run_study",
    "simulate_batch",
]

FloatArray = NDArray[np.float64]
Status = Literal["success", "collision", "timeout", "stuck"]
STATUSES: tuple[Status, ...] = ("success", "collision", "timeout", "stuck")

#: Episodes simulated together by default (bounds the memory of the padded tracks).
DEFAULT_CHUNK = 4096


@dataclass(frozen=True)
class EpisodeResult:
    """One episode: what happened and the metrics of SPEC §4.

    ``status`` is exactly one of ``success`` (goal reached, no collision, in time),
    ``collision``, ``timeout`` or ``stuck``. ``min_distance`` is the smallest centre
    distance (swept over each step), ``min_clearance`` the same less both radii.
    ``discomfort_frequency`` is the fraction of steps whose clearance fell below the
    scenario's ``discomfort_dist``; ``mean_discomfort_clearance`` their mean clearance
    (NaN-free: 0.0 when there were none). With walls, ``wall_collided`` says whether the
    robot touched one (it counts as a collision) and ``min_wall_clearance`` is its least
    clearance from them. A robot with a motion model (``kinematics`` other than
    ``holonomic``) also has its ``states (steps + 1, 5)`` ``[x, y, theta, v, omega]`` and the
    ``commands (steps, 2)`` its planner asked for, before they were clipped to the limits.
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
    wall_collided: bool = False
    min_wall_clearance: float = float("inf")
    kinematics: str = "holonomic"
    dt: float = field(default=0.0, repr=False)
    states: FloatArray | None = field(default=None, repr=False, compare=False)
    commands: FloatArray | None = field(default=None, repr=False, compare=False)
    commands_within_limits: bool = True

    @property
    def success(self) -> bool:
        return self.status == "success"

    @cached_property
    def collision_at_first_sight(self) -> bool:
        """Whether the first collision was with an obstacle the robot had seen fewer than
        two times when it planned that step: no velocity to predict with. In a replay
        that is a pedestrian entering the scene on (or next to) the robot, which no
        planner that reacts to what it sees can avoid. False without a collision.

        The obstacle collided with is the one of least clearance over that step, swept
        as the engine measures it. (Computed once; :func:`simulate_batch` computes it for
        all its episodes together.)"""
        s = -1 if self.first_collision_step is None else self.first_collision_step
        if s < 1:
            return False
        tr = self.tracks
        return bool(
            first_sight_collisions(
                self.robot[None], tr.positions[None], tr.present[None], tr.radius[None],
                np.array([s]),
            )[0]
        )  # fmt: skip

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
            **self.wall_metrics(),
            **self.kinematic_maxima(),
        }

    def wall_metrics(self) -> dict[str, Any]:
        """With walls: ``wall_collided`` and ``min_wall_clearance``; empty in open space."""
        if not math.isfinite(self.min_wall_clearance):
            return {}
        return {"wall_collided": self.wall_collided,
                "min_wall_clearance": self.min_wall_clearance}

    def kinematic_maxima(self) -> dict[str, Any]:
        """For a robot with a motion model: ``kinematics``, the largest |v| (m/s), |omega|
        (rad/s) and their largest changes per second over the episode (as applied), and
        ``commands_within_limits`` — whether every command the planner asked for was within
        the model's limits (the engine clips one that is not). Empty for a holonomic robot."""
        if self.kinematics == "holonomic" or self.states is None:
            return {}
        from probavoid.robot import limits_report

        report = limits_report(self.states, self.dt).to_dict() if self.dt > 0 else {}
        return {
            "kinematics": self.kinematics,
            **report,
            "commands_within_limits": self.commands_within_limits,
        }


def first_sight_collisions(
    robot: FloatArray,
    positions: FloatArray,
    present: NDArray[np.bool_],
    radii: FloatArray,
    first: NDArray[np.int64],
) -> NDArray[np.bool_]:
    """``(E,)``: whether each episode's first collision (step ``first``, -1 for none) was
    with an obstacle seen fewer than two times when that step was planned (see
    :attr:`EpisodeResult.collision_at_first_sight`). ``robot (E, >s, 2)``, ``positions
    (E, >s, N, 2)``, ``present (E, >s, N)``, ``radii (E, N)`` (the robot's radius may be
    added: it does not change which obstacle is nearest)."""
    out = np.zeros(first.shape[0], dtype=bool)
    e = np.flatnonzero(first >= 1)
    if e.size == 0:
        return out
    s = first[e]
    now, before = present[e, s], present[e, s - 1]  # (Ec, N)
    b0, b1 = positions[e, s - 1], positions[e, s]  # (Ec, N, 2)
    a0, a1 = robot[e, s - 1][:, None, :], robot[e, s][:, None, :]
    swept = swept_min_distance(a0, a1, b0, b1)
    end = np.hypot(*np.moveaxis(b1 - a1, -1, 0))
    clearance = np.where(now, np.where(before, swept, end) - radii[e], np.inf)
    j = np.argmin(clearance, axis=1)
    hit = np.isfinite(clearance[np.arange(e.size), j])
    seen_1 = before[np.arange(e.size), j]
    seen_2 = (s >= 2) & present[e, np.maximum(s - 2, 0), j]
    out[e] = hit & ~(seen_1 & seen_2)
    return out


def observe_histories(
    tracks: ObstacleTracks,
    step: int,
    max_history: int = MAX_HISTORY,
    seen: NDArray[np.bool_] | None = None,
) -> tuple[list[FloatArray], NDArray[np.intp]]:
    """What the robot sees at ``step``: each present obstacle's positions since it last
    appeared (at most ``max_history``), and the obstacles' indices.

    ``seen``: ``(samples, N)`` which obstacles the robot saw at the last ``samples`` steps
    up to ``step`` (a sensor range); default every present one. An obstacle out of sight
    is not observed, and its history starts afresh when it comes back."""
    lo = max(0, step + 1 - max_history)
    present = tracks.present[lo : step + 1]
    if seen is not None:
        present = present & seen[-present.shape[0] :]
    visible = np.flatnonzero(present[-1])
    histories = []
    for j in visible:
        col = present[:, j]
        absent = np.flatnonzero(~col)
        first = absent[-1] + 1 if absent.size else 0
        histories.append(tracks.positions[lo + first : step + 1, j])
    return histories, visible


@dataclass(frozen=True, eq=False)
class LiveStart:
    """A live episode's obstacles before it runs (:class:`~probavoid.sim.scenario.
    LiveObstacles`): the engine steps ``world`` as the episode goes."""

    world: LiveObstacles

    def tracks(self, samples: int) -> ObstacleTracks:
        """Tracks of ``samples`` samples with the first one filled (nothing present later)."""
        w = self.world
        pos = np.zeros((samples, w.capacity, 2))
        present = np.zeros((samples, w.capacity), dtype=bool)
        pos[0], present[0] = w.sample()
        return ObstacleTracks._trusted(pos, present, np.array(w.radius, dtype=np.float64))


def episode_info(scenario: Scenario, tracks: ObstacleTracks) -> EpisodeInfo:
    """What a planner is told at the start of an episode of ``scenario`` with ``tracks``."""
    return EpisodeInfo(
        dt=scenario.dt,
        speed=scenario.robot_speed,
        robot_radius=scenario.robot_radius,
        obstacle_radius=float(tracks.radius.max()) if tracks.n_obstacles else 0.0,
        reference=scenario.reference,
        robot_model=scenario.robot_model,
        static=scenario.static,
        position_noise=scenario.perception.noise if scenario.perception is not None else 0.0,
    )


def _run_lengths(present: NDArray[np.bool_], cap: int) -> NDArray[np.int16]:
    """``runs[e, t, j]``: consecutive samples up to ``t`` with obstacle ``j`` present,
    capped at ``cap``."""
    runs = np.zeros(present.shape, dtype=np.int16)
    if present.shape[1] == 0:
        return runs
    runs[:, 0] = present[:, 0]
    for t in range(1, present.shape[1]):
        np.multiply(np.minimum(runs[:, t - 1] + 1, cap), present[:, t], out=runs[:, t])
    return runs


class BatchEpisodes:
    """``E`` episodes of a common ``dt``, stepped together.

    ``active()`` lists the episodes still running (all at step :attr:`t`); ``advance(
    x_next)`` moves each of them to its ``x_next`` row, checks the swept collision against
    the obstacles' motion over the step and updates the metrics; ``result(e)`` scores
    episode ``e`` (SPEC §4). The rules are those of a single episode
    (:class:`probavoid.sim.engine.EpisodeStepper` is this class with ``E = 1``).

    Parameters
    ----------
    scenarios : ``E`` scenarios (or one, for every episode); they must share ``dt``.
    tracks : the obstacles' motion: ``E`` :class:`ObstacleTracks`, one
        :class:`BatchTracks`, or a :class:`probavoid.kernel.Walk` (drawn as the episodes
        run, see :meth:`run_compiled`); each episode needs at least ``max_steps + 1``
        samples.
    seeds : recorded in the results.
    planner : name recorded in the results and in error messages.
    """

    def __init__(
        self,
        scenarios: Scenario | Sequence[Scenario],
        tracks: Sequence[ObstacleTracks | LiveStart] | BatchTracks | kernel.Walk,
        seeds: Sequence[int],
        planner: str = "planner",
    ) -> None:
        E = len(seeds)
        sc = [scenarios] * E if isinstance(scenarios, Scenario) else list(scenarios)
        if len(sc) != E:
            raise ValueError(f"scenarios: {len(sc)} given for {E} seeds")
        if E == 0:
            raise ValueError("seeds: at least one episode")
        dt = sc[0].dt
        if any(s.dt != dt for s in sc):
            raise ValueError("scenarios: a batch shares dt (simulate_batch groups by dt)")
        self.scenarios = sc
        self.seeds = [int(s) for s in seeds]
        self.planner = planner
        self.dt = float(dt)
        self.max_steps = np.array([s.max_steps for s in sc], dtype=np.int64)
        S = int(self.max_steps.max())
        self._walk: kernel.Walk | None = None
        self._batch: BatchTracks | None = None
        self._tracks: list[ObstacleTracks] | None = None
        #: Live obstacles (stepped with the episode), per episode; None: drawn up front.
        self._live: list[LiveObstacles | None] = [None] * E
        if isinstance(tracks, kernel.Walk):
            if tracks.n_episodes != E:
                raise ValueError(f"tracks: {tracks.n_episodes} episodes for {E} seeds")
            if tracks.n_samples < S + 1:
                raise ValueError(
                    f"obstacles: {tracks.n_samples} samples, need max_steps + 1 = {S + 1}"
                )
            self._walk = tracks
            positions = tracks.positions[:, : S + 1]  # a view: the kernel draws into it
            present = np.ones(positions.shape[:3], dtype=bool)
            radius = np.tile(tracks.walk.radius, (E, 1))
        elif isinstance(tracks, BatchTracks):
            if tracks.n_episodes != E:
                raise ValueError(f"tracks: {tracks.n_episodes} episodes for {E} seeds")
            if tracks.n_samples < S + 1:
                raise ValueError(
                    f"obstacles: {tracks.n_samples} samples, need max_steps + 1 = {S + 1}"
                )
            self._batch = tracks
            positions = tracks.positions[:, : S + 1]
            present = tracks.present[:, : S + 1]
            radius = tracks.radius
        else:
            given = list(tracks)
            if len(given) != E:
                raise ValueError(f"tracks: {len(given)} given for {E} seeds")
            tr: list[ObstacleTracks] = []
            for e, t in enumerate(given):
                if isinstance(t, LiveStart):
                    self._live[e] = t.world
                    t = t.tracks(S + 1)
                tr.append(t)
            for t, s in zip(tr, sc, strict=True):
                if t.n_samples < s.max_steps + 1:
                    raise ValueError(
                        f"obstacles: {t.n_samples} samples, need max_steps + 1 = {s.max_steps + 1}"
                    )
            self._tracks = tr
            stacked = BatchTracks.stack(tr, S + 1)
            positions, present, radius = stacked.positions, stacked.present, stacked.radius
        masked = bool(np.any(self.max_steps < S))
        if masked:  # samples past an episode's end are never seen
            present = present.copy()
            present[np.arange(S + 1)[None, :] > self.max_steps[:, None]] = False
        self.positions = positions if self._walk is not None else np.ascontiguousarray(positions)
        # A drawn motion's obstacles are always there: its tracks can share this array
        # unless samples past some episode's end were masked, or it has more samples.
        self._walk_present_is_present = (
            self._walk is not None and not masked and S + 1 == self._walk.n_samples
        )
        self.present = np.ascontiguousarray(present)
        self.radius = np.ascontiguousarray(radius, dtype=np.float64)  # (E, N) the obstacles'
        self._runs: NDArray[np.int16] | None = None
        one = all(s is sc[0] for s in sc)

        def per(name: str, dtype: type = np.float64) -> NDArray[Any]:
            if one:  # one scenario for every episode: no list of E values
                return np.full(E, getattr(sc[0], name), dtype=dtype)
            return np.array([getattr(s, name) for s in sc], dtype=dtype)

        def point(name: str) -> FloatArray:
            if one:
                return np.tile(np.asarray(getattr(sc[0], name), dtype=np.float64), (E, 1))
            return np.array([getattr(s, name) for s in sc], dtype=np.float64).reshape(E, 2)

        self.robot_radius = per("robot_radius")
        self.radii = self.robot_radius[:, None] + radius  # (E, N)
        self.start = point("start")
        self.goal = point("goal")
        self.speed = per("robot_speed")
        self.tol = per("goal_tolerance")
        self.progress = per("stuck_progress")
        self.stuck_steps = per("stuck_steps", np.int64)
        self.discomfort = per("discomfort_dist")
        self.stop_on_collision = per("stop_on_collision", bool)
        sensor = [s.sensor_range for s in sc]
        #: (E,) the sensor's range, metres edge to edge (inf: it sees everything).
        self.sensor_range = np.array([np.inf if r is None else r for r in sensor])
        #: Per episode, its perception (:mod:`probavoid.sim.perception`) once it has
        #: observed; ``None`` where it sees the truth.
        self._perceive: list[PerceptionState | None] = [None] * E

        self.t = 0
        self.x = self.start.copy()
        self.robot = np.full((E, S + 1, 2), np.nan)
        self.robot[:, 0] = self.x
        self.clear = np.full((E, S), np.inf)
        self.steps = np.zeros(E, dtype=np.int64)
        self.first_collision = np.full(E, -1, dtype=np.int64)
        g = self.goal - self.x
        self.best_goal_dist = np.sqrt(g[:, 0] * g[:, 0] + g[:, 1] * g[:, 1])
        self.best_at = np.zeros(E, dtype=np.int64)
        self.stuck = np.zeros(E, dtype=bool)
        self.reached = self.best_goal_dist <= self.tol
        # Distances at t = 0, before anyone moves.
        p0 = self.present[:, 0]
        rel = self.positions[:, 0] - self.x[:, None, :]
        d0 = np.where(p0, np.sqrt(rel[..., 0] * rel[..., 0] + rel[..., 1] * rel[..., 1]), np.inf)
        self.min_distance = d0.min(axis=1, initial=np.inf)
        self.min_clearance = np.where(p0, d0 - self.radii, np.inf).min(axis=1, initial=np.inf)
        self.first_collision[self.min_clearance < 0] = 0

        # The robot's state [x, y, theta, v, omega] and its motion model (None: holonomic,
        # the planner gives the next position); the walls.
        models = {s.robot_model for s in sc}
        if len(models) > 1:
            raise ValueError("scenarios: a batch shares one robot model (simulate_batch groups)")
        self.model = models.pop()
        self.state = np.zeros((E, 5))
        self.state[:, :2] = self.x
        self.state[:, 2] = per("initial_heading")
        #: (E, S + 1, 5) the states along the way (a holonomic robot's are its positions:
        #: this stays NaN after the start, see :meth:`robot_states`).
        self.states = np.full((E, S + 1, 5), np.nan)
        self.states[:, 0] = self.state
        #: (E, S, 2) the commands the planner asked for (before they were clipped).
        self.commands = np.full((E, S, 2), np.nan)
        self.static = [s.static if s.static is not None and not s.static.is_empty else None
                       for s in sc]  # fmt: skip
        #: (E,) the least clearance from the walls (robot disc to wall), inf without walls.
        self.wall_clearance = np.full(E, np.inf)
        #: (E,) the step of the first wall contact, -1 for none.
        self.wall_collision = np.full(E, -1, dtype=np.int64)
        for e, m in enumerate(self.static):
            if m is not None:
                c0 = float(m.distance(self.x[e])) - self.robot_radius[e]
                self.wall_clearance[e] = c0
                if c0 < 0:
                    self.wall_collision[e] = 0
                    if self.first_collision[e] < 0:
                        self.first_collision[e] = 0

    # --- state ---------------------------------------------------------------------------

    @property
    def n_episodes(self) -> int:
        return len(self.seeds)

    @property
    def plain(self) -> bool:
        """Whether every episode is a holonomic robot among obstacles drawn up front, in
        open space, seeing everything: what the batched planners' kernels plan for."""
        return not (
            any(w is not None for w in self._live)
            or np.isfinite(self.sensor_range).any()
            or any(s.perception is not None for s in self.scenarios)
            or any(m is not None for m in self.static)
            or self.model is not None
        )

    @property
    def runs(self) -> NDArray[np.int16]:
        """(E, S+1, N) run lengths of the obstacles' presence, capped at
        :data:`MAX_HISTORY` (computed on first use: the compiled engine keeps its own)."""
        if self._runs is None:
            self._runs = _run_lengths(self.present, MAX_HISTORY)
        return self._runs

    @property
    def done(self) -> NDArray[np.bool_]:
        """(E,) over: goal reached, a collision (if the scenario stops there), stuck or
        time up."""
        return (
            self.reached
            | ((self.first_collision >= 0) & self.stop_on_collision)
            | self.stuck
            | (self.steps >= self.max_steps)
        )

    def active(self) -> NDArray[np.intp]:
        """Indices of the episodes still running (each at step :attr:`t`)."""
        return np.flatnonzero(~self.done)

    def status(self, e: int) -> Status:
        """Episode ``e``'s status so far (final once done): a collision overrides reaching
        the goal; ``timeout`` until something else happened."""
        if self.first_collision[e] >= 0:
            return "collision"
        if self.reached[e]:
            return "success"
        if self.stuck[e]:
            return "stuck"
        return "timeout"

    def status_codes(self) -> NDArray[np.int64]:
        """(E,) index into :data:`STATUSES` of every episode's status."""
        return np.select(
            [self.first_collision >= 0, self.reached, self.stuck], [1, 0, 3], default=2
        )

    def tracks(self, e: int) -> ObstacleTracks:
        """Episode ``e``'s obstacle tracks (a drawn motion: drawn to its end when its
        positions are first read)."""
        if self._live[e] is not None:  # filled as the episode went: the batch's arrays
            return ObstacleTracks._trusted(
                self.positions[e], self.present[e], self.radius[e].copy()
            )
        if self._tracks is not None:
            return self._tracks[e]
        if self._walk is not None:
            w = self._walk

            def draw() -> FloatArray:
                w.fill(np.array([e], dtype=np.intp))
                return w.positions[e]

            if self._walk_present_is_present:
                present = self.present[e]  # all present, as a batch's view
            else:
                present = np.ones((w.n_samples, w.walk.n_obstacles), dtype=bool)
            return ObstacleTracks._deferred(draw, present, w.walk.radius.copy())
        assert self._batch is not None
        return self._batch.episode(e)

    @property
    def _kernel_positions(self) -> FloatArray:
        """The positions the compiled kernels read and draw into (C-contiguous)."""
        return self._walk.positions if self._walk is not None else self.positions

    def observe(
        self, e: int, max_history: int = MAX_HISTORY
    ) -> tuple[list[FloatArray], NDArray[np.intp]]:
        """What the robot of episode ``e`` sees now (:func:`observe_histories`): within its
        sensor's range (edge to edge) at each step, when it has one; with a perception
        (:attr:`Scenario.perception`), what its tracker makes of the faulty frames
        (:class:`~probavoid.sim.perception.PerceptionState`; the indices are the ids the
        tracks are reported under, -1 for a false detection)."""
        step = int(self.steps[e])
        perception = self.scenarios[e].perception
        if perception is not None:
            state = self._perceive[e]
            if state is None:
                state = self._perceive[e] = PerceptionState(perception, self.seeds[e],
                                                            self.dt, max_history)  # fmt: skip
            return state.observe(step, self.positions[e], self.present[e], self.radius[e],
                                 self.robot[e], float(self.robot_radius[e]),
                                 float(self.sensor_range[e]))  # fmt: skip
        seen = None
        if np.isfinite(self.sensor_range[e]):
            lo = max(0, step + 1 - max_history)
            rel = self.positions[e, lo : step + 1] - self.robot[e, lo : step + 1, None, :]
            gap = np.hypot(rel[..., 0], rel[..., 1]) - self.radii[e]
            seen = gap <= self.sensor_range[e]
        return observe_histories(self.tracks(e), step, max_history, seen)

    def info(self, e: int) -> EpisodeInfo:
        return episode_info(self.scenarios[e], self.tracks(e))

    # --- one step ------------------------------------------------------------------------

    def advance(self, x_next: ArrayLike) -> NDArray[np.float64]:
        """Move every running episode (``active()``, in order) to its row of ``x_next``;
        returns their step clearances (the smallest over the obstacles, swept; ``inf``
        with none present)."""
        idx = self.active()
        xn = np.ascontiguousarray(x_next, dtype=np.float64).reshape(idx.size, 2)
        t = self.t
        if self.model is not None:
            raise RuntimeError(
                f"advance: the robot is a {self.model.name}; give commands (advance_commands)"
            )
        if self._walk is not None:  # the step's end, drawn
            self._walk.fill(idx, t + 2)
        self._step_live(idx)
        x_prev = self.x[idx].copy()
        if kernel.backend() == "numba":
            kernel.jit().advance(
                t, self._kernel_positions, self.present, self.radii, idx, self.x, xn, self.goal,
                self.tol, self.progress, self.stuck_steps, self.robot, self.clear,
                self.min_distance, self.min_clearance, self.first_collision,
                self.best_goal_dist, self.best_at, self.reached, self.stuck,
            )
        else:
            self._advance_numpy(idx, xn)
        if any(self.static[e] is not None for e in idx):
            self._check_walls(idx, np.stack([x_prev, xn], axis=1))
        self.steps[idx] = t + 1
        self.t = t + 1
        return self.clear[idx, t]

    def advance_commands(self, commands: ArrayLike) -> NDArray[np.float64]:
        """Apply every running episode's command (``active()``, in order; ``(n, 2)``, the
        robot model's: e.g. ``(v, omega)``) over one step: the command is clipped to the
        model's limits, the robot moves exactly along its path (an arc for a unicycle),
        and the collision check is swept along that path, in chords within 1 mm of it
        (:func:`probavoid.robot.chord_samples`). Returns the step clearances."""
        model = self.model
        if model is None:
            raise RuntimeError("advance_commands: a holonomic robot; give positions (advance)")
        idx = self.active()
        u = np.ascontiguousarray(commands, dtype=np.float64).reshape(idx.size, 2)
        if not np.isfinite(u).all():
            raise RuntimeError(f"planner {self.planner!r} returned a non-finite command")
        t = self.t
        self._step_live(idx)
        state = self.state[idx]
        self.commands[idx, t] = u
        applied = model.clip(state, u, self.dt)
        new = model.step(state, applied, self.dt)
        # Each episode's path in its own number of chords: as it would be alone.
        ks = chord_samples_each(model, applied, self.dt)
        swept = np.empty((idx.size, self.positions.shape[2]))
        paths = []
        for k in np.unique(ks):
            rows = np.flatnonzero(ks == k)
            path = model.positions(state[rows], applied[rows], self.dt, int(k))  # (m, k+1, 2)
            swept[rows] = self._swept_along(idx[rows], path)
            paths.append((rows, path))
        self._advance_numpy(idx, new[:, :2].copy(), swept)
        self.state[idx] = new
        self.states[idx, t + 1] = new
        for rows, path in paths:
            self._check_walls(idx[rows], path)
        self.steps[idx] = t + 1
        self.t = t + 1
        return self.clear[idx, t]

    def _swept_along(self, idx: NDArray[np.intp], path: FloatArray) -> FloatArray:
        """``(n, N)`` the least centre distance between the robot moving along ``path
        (n, k + 1, 2)`` (chords, uniform in time over the step) and each obstacle moving
        straight over the step."""
        t = self.t
        b0, b1 = self.positions[idx, t], self.positions[idx, t + 1]  # (n, N, 2)
        k = path.shape[1] - 1
        out = np.full(b0.shape[:2], np.inf)
        for j in range(k):
            f0, f1 = j / k, (j + 1) / k
            c0 = b0 + (b1 - b0) * f0
            c1 = b0 + (b1 - b0) * f1
            d = swept_min_distance(path[:, j][:, None, :], path[:, j + 1][:, None, :], c0, c1)
            out = np.minimum(out, d)
        return out

    def _check_walls(self, idx: NDArray[np.intp], path: FloatArray) -> None:
        """The robot's clearance from the walls along its step's ``path (n, k + 1, 2)``
        (a contact is a collision)."""
        t = self.t
        for e_local, e in enumerate(idx):
            walls = self.static[e]
            if walls is None:
                continue
            c = float(walls.path_clearance(path[e_local])) - self.robot_radius[e]
            if c < self.wall_clearance[e]:
                self.wall_clearance[e] = c
            if c < 0 and self.wall_collision[e] < 0:
                self.wall_collision[e] = t + 1
                if self.first_collision[e] < 0:
                    self.first_collision[e] = t + 1

    def _step_live(self, idx: NDArray[np.intp]) -> None:
        """The next sample of the live obstacles of episodes ``idx``: they move seeing the
        robot where it is now, at its velocity over the last step."""
        t = self.t
        for e in idx:
            world = self._live[e]
            if world is None:
                continue
            v = (self.x[e] - self.robot[e, t - 1]) / self.dt if t > 0 else np.zeros(2)
            pos, present = world.step(self.x[e].copy(), v)
            self.positions[e, t + 1] = pos
            self.present[e, t + 1] = present
            self.radius[e] = world.radius  # a newcomer's radius, once it has come
            self.radii[e] = self.robot_radius[e] + self.radius[e]

    def run_compiled(self, spec: kernel.FieldKernel, reach: FloatArray) -> None:
        """Every running episode to its end in one call of the compiled kernel, episode
        after episode (each episode's tracks stay in cache; :func:`kernel.threads` > 1
        spreads the episodes over threads). The same arithmetic as stepping them together
        with :func:`kernel.plan_tracks` and :meth:`advance`. A drawn motion
        (:class:`kernel.Walk`) is drawn in the same loop, one sample ahead of the robot."""
        idx = self.active()
        if idx.size == 0:
            return
        if self.t != 0:
            raise RuntimeError("run_compiled: the episodes must start from their first step")
        jit = kernel.jit()
        run = jit.run_episodes_parallel if kernel.threads() > 1 else jit.run_episodes
        scratch = np.zeros((self.n_episodes, 1, self.positions.shape[2]), dtype=np.int16)
        w = self._walk
        if w is not None:
            walk = (True, (w.params, w.start, w.heading, w.rng, w.cum, w.made))
        else:  # not read, typed alike
            walk = (False, (spec.params, self.start, self.speed, np.zeros((1, 6), np.uint64),
                            np.zeros((1, 1, 2)), self.steps))
        run(
            idx, spec.code, spec.params, min(spec.positions, MAX_HISTORY),
            self._kernel_positions, scratch, self.present, self.radii,
            np.ascontiguousarray(reach), self.max_steps, self.stop_on_collision, self.steps,
            self.x, self.goal, self.tol, self.progress, self.stuck_steps, self.robot,
            self.clear, self.min_distance, self.min_clearance, self.first_collision,
            self.best_goal_dist, self.best_at, self.reached, self.stuck,
            np.zeros(self.radii.shape), *walk,
        )
        self.t = int(self.steps.max())

    def _advance_numpy(
        self, idx: NDArray[np.intp], xn: FloatArray, swept: FloatArray | None = None
    ) -> None:
        t, steps = self.t, self.t + 1
        now, nxt = self.present[idx, t], self.present[idx, steps]
        b0, b1 = self.positions[idx, t], self.positions[idx, steps]
        a0, a1 = self.x[idx][:, None, :], xn[:, None, :]
        if swept is None:  # a straight step (else the robot's path, in chords)
            swept = swept_min_distance(a0, a1, b0, b1)
        rel = b1 - a1  # seen only at the end of the step
        end = np.sqrt(rel[..., 0] * rel[..., 0] + rel[..., 1] * rel[..., 1])
        d = np.where(nxt, np.where(now, swept, end), np.inf)
        c = np.where(nxt, d - self.radii[idx], np.inf)
        step_clear = c.min(axis=1, initial=np.inf)
        self.min_distance[idx] = np.minimum(self.min_distance[idx], d.min(axis=1, initial=np.inf))
        self.min_clearance[idx] = np.minimum(self.min_clearance[idx], step_clear)
        hit = (step_clear < 0) & (self.first_collision[idx] < 0)
        self.first_collision[idx[hit]] = steps
        self.clear[idx, t] = step_clear
        self.x[idx] = xn
        self.robot[idx, steps] = xn
        g = self.goal[idx] - xn
        gd = np.sqrt(g[:, 0] * g[:, 0] + g[:, 1] * g[:, 1])
        self.reached[idx] |= gd <= self.tol[idx]
        better = gd < self.best_goal_dist[idx] - self.progress[idx]
        self.best_goal_dist[idx[better]] = gd[better]
        self.best_at[idx[better]] = steps
        pinned = ~better & (steps - self.best_at[idx] >= self.stuck_steps[idx])
        self.stuck[idx[pinned & ~self.reached[idx]]] = True

    # --- scoring -------------------------------------------------------------------------

    def _sums(self, idx: NDArray[np.intp]) -> tuple[FloatArray, NDArray[np.int64], FloatArray]:
        """``(len(idx),)`` each: the path lengths, the discomfort steps and the sum of their
        clearances of episodes ``idx`` as of now — numpy's sums of
        :meth:`result`'s definitions, compiled (the same bits) or per episode."""
        k = idx.size
        if kernel.backend() == "numba":
            path, n_disc, sum_disc = np.empty(k), np.empty(k, dtype=np.int64), np.empty(k)
            kernel.jit().score_episodes(
                np.ascontiguousarray(idx, dtype=np.intp), self.steps, self.robot, self.clear,
                self.discomfort, np.empty((1, self.clear.shape[1])),
                np.empty((64, 3), dtype=np.int64), np.empty(64), path, n_disc, sum_disc,
            )
            return path, n_disc, sum_disc
        path, n_disc, sum_disc = np.zeros(k), np.zeros(k, np.int64), np.zeros(k)
        for i, e in enumerate(idx):
            n = self.steps[e]
            path[i] = np.linalg.norm(np.diff(self.robot[e, : n + 1], axis=0), axis=-1).sum()
            cs = self.clear[e, :n]
            disc = cs < self.discomfort[e]
            n_disc[i] = int(disc.sum())
            sum_disc[i] = cs[disc].sum()
        return path, n_disc, sum_disc

    def columns(self, idx: NDArray[np.intp] | None = None) -> dict[str, NDArray[Any]]:
        """The scalar scores of episodes ``idx`` (default all), as of now: the fields of
        :class:`EpisodeResult` (``first_collision_step`` -1 for none), plus
        ``collision_at_first_sight``, each ``(len(idx),)`` — the values :meth:`result`
        gives, computed for all the episodes at once."""
        idx = np.arange(self.n_episodes) if idx is None else np.asarray(idx, dtype=np.intp)
        steps = self.steps[idx]
        path, n_disc, sum_disc = self._sums(idx)
        with np.errstate(divide="ignore", invalid="ignore"):
            freq = np.where(steps > 0, n_disc / steps, 0.0)  # disc.mean(): count / n
            mean_disc = np.where(n_disc > 0, sum_disc / n_disc, 0.0)
        md, mc = self.min_distance[idx], self.min_clearance[idx]
        fc = self.first_collision[idx]
        asked = np.full(self.n_episodes, -1, dtype=np.int64)  # -1: not computed (False)
        asked[idx] = fc
        first_sight = first_sight_collisions(
            self.robot, self.positions, self.present, self.radius, asked
        )[idx]  # with the tracks' radii, as EpisodeResult computes it
        return {
            "status": np.array(STATUSES)[self.status_codes()[idx]],
            "steps": steps,
            "time_s": steps * self.dt,
            "path_length": path,
            "min_distance": np.where(np.isfinite(md), md, np.inf),
            "min_clearance": np.where(np.isfinite(mc), mc, np.inf),
            "discomfort_frequency": freq,
            "mean_discomfort_clearance": mean_disc,
            "reached_goal": self.reached[idx],
            "collided": fc >= 0,
            "first_collision_step": fc,
            "collision_at_first_sight": first_sight,
            "wall_collided": self.wall_collision[idx] >= 0,
            "min_wall_clearance": self.wall_clearance[idx],
        }

    def kinematic_record(self, e: int) -> dict[str, Any]:
        """Episode ``e``'s robot model, states and asked-for commands (their admissibility
        checked), for its result; empty for a holonomic robot."""
        model = self.model
        if model is None:
            return {}
        n = int(self.steps[e])
        states, commands = self.states[e, : n + 1].copy(), self.commands[e, :n].copy()
        within = bool(np.all(model.admissible(states[:-1], commands, self.dt))) if n else True
        return {"kinematics": model.name, "states": states, "commands": commands,
                "commands_within_limits": within}

    def result(self, e: int) -> EpisodeResult:
        """Episode ``e`` scored (SPEC §4); final once it is done."""
        return _Scored(self, np.array([e], dtype=np.intp)).result(0, e)


class _Scored:
    """The columns of a batch's episodes ``idx`` (:meth:`BatchEpisodes.columns`), and as
    Python values, to build their :class:`EpisodeResult` one by one."""

    def __init__(self, batch: BatchEpisodes, idx: NDArray[np.intp]) -> None:
        self.batch = batch
        self.arrays = batch.columns(idx)
        # One tuple of Python values per episode, in _ROW's order.
        self.rows = list(zip(*(self.arrays[k].tolist() for k in _ROW), strict=True))

    def result(self, i: int, e: int) -> EpisodeResult:
        """The result of episode ``e`` of the batch, row ``i`` of the columns."""
        b = self.batch
        status, n, time_s, path, md, mc, freq, mean_disc, reached, collided, fc, seen = (
            self.rows[i]
        )
        r = EpisodeResult(
            scenario=b.scenarios[e].name,
            planner=b.planner,
            seed=b.seeds[e],
            status=status,
            steps=n,
            time_s=time_s,
            path_length=path,
            min_distance=md,
            min_clearance=mc,
            discomfort_frequency=freq,
            mean_discomfort_clearance=mean_disc,
            reached_goal=reached,
            collided=collided,
            first_collision_step=fc if fc >= 0 else None,
            robot=b.robot[e, : n + 1].copy(),
            tracks=b.tracks(e),
            step_clearance=b.clear[e, :n].copy(),
            wall_collided=bool(b.wall_collision[e] >= 0),
            min_wall_clearance=float(b.wall_clearance[e]),
            dt=b.dt,
            **b.kinematic_record(e),
        )
        # Computed with the others (EpisodeResult's cached property, the same value).
        r.__dict__["collision_at_first_sight"] = seen
        return r


#: The columns of a result's row (_Scored.rows).
_ROW = (
    "status", "steps", "time_s", "path_length", "min_distance", "min_clearance",
    "discomfort_frequency", "mean_discomfort_clearance", "reached_goal", "collided",
    "first_collision_step", "collision_at_first_sight",
)


class EpisodeResults(Sequence[EpisodeResult]):
    """What :func:`simulate_batch` returns: one :class:`EpisodeResult` per seed, in order,
    as a read-only list (indexing, slices, iteration, ``len``, ``==`` with a list).

    The scores of all episodes are computed together when the batch ends
    (:meth:`columns`, :meth:`to_frame`); each :class:`EpisodeResult` is built when first
    read, then kept (so ``results[i] is results[i]``) — with its robot path, step
    clearances and obstacle tracks (of a motion the engine drew only as far as the
    episode went, the rest is drawn when the tracks' positions are first read). Pickled
    or added to a list, it is the plain list of its results.
    """

    def __init__(self, n: int) -> None:
        self._items: list[EpisodeResult | None] = [None] * n
        self._parts: list[tuple[_Scored, NDArray[np.intp]]] = []
        self._part = np.full(n, -1, dtype=np.intp)  # item -> (part, row)
        self._row = np.zeros(n, dtype=np.intp)

    def _add(self, batch: BatchEpisodes, where: NDArray[np.intp]) -> None:
        """The finished ``batch``'s episodes are items ``where`` (in the batch's order)."""
        self._part[where] = len(self._parts)
        self._row[where] = np.arange(where.size)
        self._parts.append((_Scored(batch, np.arange(batch.n_episodes)), where))

    def __len__(self) -> int:
        return len(self._items)

    def _item(self, i: int) -> EpisodeResult:
        r = self._items[i]
        if r is None:
            scored, _ = self._parts[self._part[i]]
            k = int(self._row[i])
            r = self._items[i] = scored.result(k, k)
        return r

    @overload
    def __getitem__(self, i: int) -> EpisodeResult: ...

    @overload
    def __getitem__(self, i: slice) -> list[EpisodeResult]: ...

    def __getitem__(self, i: int | slice) -> EpisodeResult | list[EpisodeResult]:
        if isinstance(i, slice):
            return [self._item(k) for k in range(*i.indices(len(self)))]
        n = len(self)
        k = i.__index__()
        if not -n <= k < n:
            raise IndexError("EpisodeResults index out of range")
        return self._item(k % n)

    def __iter__(self) -> Iterator[EpisodeResult]:
        return (self._item(k) for k in range(len(self)))

    def __eq__(self, other: object) -> bool:
        if isinstance(other, EpisodeResults | list):
            return list(self) == list(other)
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]  # mutable-like, as a list

    def __add__(self, other: Sequence[EpisodeResult]) -> list[EpisodeResult]:
        return list(self) + list(other)

    def __radd__(self, other: Sequence[EpisodeResult]) -> list[EpisodeResult]:
        return list(other) + list(self)

    def __repr__(self) -> str:
        return f"EpisodeResults({len(self)} episodes)"

    def __reduce__(self) -> tuple[Any, ...]:
        return (list, (list(self),))  # pickles as the list it stands for

    def columns(self) -> dict[str, NDArray[Any]]:
        """Every scalar field of the results as an array ``(len,)`` in seed order
        (``scenario``, ``planner``, ``seed``, ``status``, ..., ``first_collision_step`` -1
        for none, ``collision_at_first_sight``), without building the results."""
        out: dict[str, NDArray[Any]] = {}
        for scored, where in self._parts:
            b = scored.batch
            part = {
                "scenario": np.array([s.name for s in b.scenarios], dtype=object),
                "planner": np.full(b.n_episodes, b.planner, dtype=object),
                "seed": np.array(b.seeds),
                **scored.arrays,
            }
            for key, values in part.items():
                if key not in out:
                    out[key] = np.empty(len(self), dtype=values.dtype)
                elif out[key].dtype != values.dtype:  # e.g. status strings of two lengths
                    out[key] = out[key].astype(np.result_type(out[key], values))
                out[key][where] = values
        return out

    def to_frame(self) -> pd.DataFrame:
        """The results as a table, one row per episode: :meth:`EpisodeResult.metrics`'s
        columns (``first_collision_step`` NaN for none) and ``collision_at_first_sight``."""
        import pandas as pd

        cols = self.columns()
        first = cols["first_collision_step"].astype(np.float64)
        first[first < 0] = np.nan
        cols["first_collision_step"] = first
        cols["status"] = cols["status"].astype(object)
        return pd.DataFrame({k: cols[k] for k in _FRAME_COLUMNS})


#: EpisodeResult.metrics()'s keys, then the first-sight flag.
_FRAME_COLUMNS = (
    "scenario", "planner", "seed", "status", "reached_goal", "collided", "steps", "time_s",
    "path_length", "min_distance", "min_clearance", "discomfort_frequency",
    "mean_discomfort_clearance", "first_collision_step", "collision_at_first_sight",
)


# --- running episodes ----------------------------------------------------------------------


def _checked_step(x_next: object, planner: str, step: int) -> FloatArray:
    xn = np.asarray(x_next, dtype=np.float64)
    if xn.shape != (2,) or not np.isfinite(xn).all():
        raise RuntimeError(f"planner {planner!r} returned {x_next!r} at step {step}")
    return xn


def run_batch(batch: BatchEpisodes, planner: Planner | Sequence[Planner]) -> BatchEpisodes:
    """Step ``batch`` to the end. ``planner``: one planner with a kernel (all episodes in
    one call per step), or one planner per episode (each reset and asked in turn).

    The kernel's batched paths serve the plain case (:attr:`BatchEpisodes.plain`). Among
    live obstacles, walls, a sensor's range or with a robot model, a stateless planner is
    asked for each episode in turn (one instance, told that episode's info first)."""
    spec = planner.kernel() if isinstance(planner, Planner) else None
    if spec is not None and batch.plain:
        reach = spec.reach(batch.speed, batch.dt)
        if kernel.backend() == "numba":
            batch.run_compiled(spec, reach)
            return batch
        while (idx := batch.active()).size:
            x_next = kernel.plan_tracks(
                spec, batch.x, batch.goal, batch.positions, batch.runs, batch.t, reach, idx,
                MAX_HISTORY,
            )
            batch.advance(x_next)
        return batch
    if spec is not None:
        assert isinstance(planner, Planner)
        infos = [batch.info(e) for e in range(batch.n_episodes)]
        _run_each(batch, [planner] * batch.n_episodes, infos)
        return batch
    if isinstance(planner, Planner) and batch.n_episodes > 1:
        raise ValueError(
            f"planner: {planner.name!r} keeps state per episode; give one instance per episode"
        )
    planners = [planner] if isinstance(planner, Planner) else list(planner)
    if len(planners) != batch.n_episodes:
        raise ValueError(f"planner: {len(planners)} planners for {batch.n_episodes} episodes")
    for e, p in enumerate(planners):
        p.reset(batch.info(e))
    _run_each(batch, planners)
    return batch


def _run_each(
    batch: BatchEpisodes, planners: Sequence[Planner], infos: Sequence[EpisodeInfo] | None = None
) -> None:
    """Step ``batch`` to the end asking ``planners[e]`` for episode ``e`` (reset with
    ``infos[e]`` before each call when given: one stateless instance shared): the next
    position of a holonomic robot, else the model's command."""
    holonomic = batch.model is None
    while (idx := batch.active()).size:
        out = np.empty((idx.size, 2))
        for i, e in enumerate(idx):
            p = planners[e]
            if infos is not None:
                p.reset(infos[e])
            histories, _ = batch.observe(int(e))
            goal = batch.scenarios[e].goal
            if holonomic:
                nxt = p.plan(batch.x[e].copy(), goal, histories, batch.dt)
                out[i] = _checked_step(nxt, batch.planner, batch.t)
            else:
                u = p.command(batch.state[e].copy(), goal, histories, batch.dt)
                out[i] = _checked_step(u, batch.planner, batch.t)
        if holonomic:
            batch.advance(out)
        else:
            batch.advance_commands(out)


def _resolve_planner(planner: str | Planner, params: dict[str, Any]) -> Planner:
    if isinstance(planner, str):
        return make_planner(planner, **params)
    if params:
        raise ValueError("params: only allowed when planner is given by name")
    if not isinstance(planner, Planner):
        raise ValueError(f"planner: expected a name or a Planner, got {planner!r}")
    return planner


def _episode_tracks(
    scenarios: list[Scenario], seeds: list[int]
) -> Sequence[ObstacleTracks | LiveStart] | BatchTracks | kernel.Walk:
    """The obstacles of the episodes. When they share a scenario: a random walk drawn by
    the compiled kernel as the episodes run, or batched when its obstacles have a
    ``batch`` method; else one seed at a time."""
    first = scenarios[0]
    if any(s.is_live for s in scenarios):
        return [_one_episode_tracks(s, seed) for s, seed in zip(scenarios, seeds, strict=True)]
    shared = all(s is first for s in scenarios)
    walk = getattr(first.obstacles, "random_walk", None)
    if shared and isinstance(walk, RandomWalk) and kernel.compiled_walk():
        return kernel.Walk(walk, seeds)
    gen = getattr(first.obstacles, "batch", None)
    if gen is not None and len(seeds) > 1 and shared:
        out = gen(seeds)
        if not isinstance(out, BatchTracks):
            raise ValueError(f"scenario.obstacles.batch: returned {type(out).__name__}")
        return out
    tracks: list[ObstacleTracks | LiveStart] = []
    for s, seed in zip(scenarios, seeds, strict=True):
        t = s.tracks(seed)
        if not isinstance(t, ObstacleTracks):
            raise ValueError(f"scenario.obstacles: returned {type(t).__name__}, not tracks")
        tracks.append(t)
    return tracks


def _one_episode_tracks(scenario: Scenario, seed: int) -> ObstacleTracks | LiveStart:
    if scenario.live is not None:
        return LiveStart(scenario.live(seed))
    return scenario.tracks(seed)


def _batches(
    scenarios: list[Scenario], chunk: int
) -> list[NDArray[np.intp]]:
    """Episode indices grouped by ``dt`` and robot model, in chunks of at most ``chunk``,
    in order."""
    groups: dict[tuple[float, object], list[int]] = {}
    if scenarios and all(s is scenarios[0] for s in scenarios):
        groups[(0.0, None)] = list(range(len(scenarios)))
    else:
        for i, s in enumerate(scenarios):
            groups.setdefault((float(s.dt), s.robot_model), []).append(i)
    out = []
    for idx in groups.values():
        arr = np.array(idx, dtype=np.intp)
        out += [arr[i : i + chunk] for i in range(0, arr.size, chunk)]
    return out


#: Integers up to here are their own float: positive_int returns them unchanged.
_EXACT = 2**53


def _seed_list(seeds: Sequence[int] | int) -> list[int]:
    """The seeds as non-negative ints (``positive_int`` of each; the common cases, a
    ``range`` or a list of small ints, without a call per seed)."""
    if isinstance(seeds, int | np.integer):
        return [positive_int(int(seeds), "seed", allow_zero=True)]
    if isinstance(seeds, range) and seeds.step > 0 and seeds.start >= 0 and seeds.stop <= _EXACT:
        return list(seeds)
    out = list(seeds)
    if all(type(s) is int and 0 <= s < _EXACT for s in out):
        return out
    return [positive_int(s, "seed", allow_zero=True) for s in out]


def _scenarios_and_seeds(
    scenario: Scenario | Sequence[Scenario], seeds: Sequence[int] | int
) -> tuple[list[Scenario], list[int]]:
    seed_list = _seed_list(seeds)
    if isinstance(scenario, Scenario):
        scenarios = [scenario] * len(seed_list)
    else:
        scenarios = list(scenario)
        if len(scenarios) != len(seed_list):
            raise ValueError(f"scenario: {len(scenarios)} scenarios for {len(seed_list)} seeds")
    for s in scenarios:
        if not isinstance(s, Scenario):
            raise ValueError(f"scenario: expected a Scenario, got {type(s).__name__}")
    return scenarios, seed_list


def simulate_batch(
    scenario: Scenario | Sequence[Scenario],
    planner: str | Planner = "paper",
    seeds: Sequence[int] | int = 0,
    *,
    tracks: Sequence[ObstacleTracks | None] | None = None,
    chunk: int = DEFAULT_CHUNK,
    **params: Any,
) -> EpisodeResults:
    """Run seeded episodes together; one :class:`EpisodeResult` per seed, in order (an
    :class:`EpisodeResults`: a read-only list whose items are built when read, with the
    scores of all episodes as arrays, :meth:`EpisodeResults.columns`).

    Parameters
    ----------
    scenario : one scenario for every seed, or one per seed (any mix; episodes are grouped
        by ``dt``).
    planner : a registered name (``params`` go to :func:`~probavoid.planners.make_planner`)
        or an instance. A planner with a :meth:`~probavoid.planners.Planner.kernel` plans
        all episodes in one call per step; any other is copied once per episode (with one
        episode, the instance itself is used, as :func:`probavoid.simulate` does).
    seeds : the episodes' seeds (one int: one episode).
    tracks : the episodes' obstacle motion, if already generated (one per seed; ``None``
        for an episode whose obstacles are to be made, as live ones always are).
    chunk : at most this many episodes in memory at once.

    The results equal :func:`probavoid.simulate` of each seed alone, to the last bit for
    the batched planners (``tests/test_batch.py``), whatever the batch size.
    """
    scenarios, seed_list = _scenarios_and_seeds(scenario, seeds)
    chunk = positive_int(chunk, "chunk")
    proto = _resolve_planner(planner, params)
    if tracks is not None and len(tracks) != len(seed_list):
        raise ValueError(f"tracks: {len(tracks)} given for {len(seed_list)} seeds")
    results = EpisodeResults(len(seed_list))
    for idx in _batches(scenarios, chunk):
        sc = [scenarios[i] for i in idx]
        seeds_i = [seed_list[i] for i in idx]
        if tracks is None:
            tr: Any = _episode_tracks(sc, seeds_i)
        else:  # None: an episode to generate (live obstacles cannot be shared)
            tr = [
                tracks[i] if tracks[i] is not None else _one_episode_tracks(s, seed)
                for i, s, seed in zip(idx, sc, seeds_i, strict=True)
            ]
        batch = BatchEpisodes(sc, tr, seeds_i, proto.name)
        if proto.kernel() is not None:
            if len(seed_list) == 1:
                proto.reset(batch.info(0))  # as the loop would (its info, its speed)
            run_batch(batch, proto)
        elif len(seed_list) == 1 and not isinstance(planner, str):
            run_batch(batch, [proto])
        elif isinstance(planner, str):
            run_batch(batch, [make_planner(planner, **params) for _ in idx])
        else:
            run_batch(batch, [copy.deepcopy(proto) for _ in idx])
        results._add(batch, idx)
    return results


# --- studies: many episodes, aggregated on the fly -----------------------------------------


@dataclass
class StudySummary:
    """The bench metrics (SPEC §5) of a study, accumulated chunk by chunk.

    Rates over all episodes; ``mean_time_s``, ``mean_path_length`` over the successful
    ones; ``mean_min_clearance`` over all (finite values); ``discomfort_frequency`` =
    discomfort steps / all steps — as :func:`probavoid.bench.summarize`.
    """

    episodes: int = 0
    counts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(STATUSES, 0))
    steps: int = 0
    obstacle_steps: int = 0
    discomfort_steps: int = 0
    first_sight: int = 0
    _time_sum: float = 0.0
    _path_sum: float = 0.0
    _clear_sum: float = 0.0
    _clear_n: int = 0

    def add(self, batch: BatchEpisodes) -> None:
        """Fold a finished batch in."""
        codes = batch.status_codes()
        for i, name in enumerate(STATUSES):
            self.counts[name] += int((codes == i).sum())
        steps = batch.steps
        self.episodes += batch.n_episodes
        self.steps += int(steps.sum())
        alive = np.arange(batch.clear.shape[1])[None, :] < steps[:, None]
        n_obs = batch.present[:, :-1].sum(axis=2)  # obstacles seen at the start of a step
        self.obstacle_steps += int((n_obs * alive).sum())
        disc = (batch.clear < batch.discomfort[:, None]) & alive
        self.discomfort_steps += int(disc.sum())
        ok = codes == 0
        self._time_sum += float((steps[ok] * batch.dt).sum())
        moves = np.diff(batch.robot, axis=1)
        lengths = np.where(alive, np.linalg.norm(np.nan_to_num(moves), axis=-1), 0.0)
        self._path_sum += float(lengths.sum(axis=1)[ok].sum())
        self.first_sight += int(
            first_sight_collisions(
                batch.robot, batch.positions, batch.present, batch.radii, batch.first_collision
            ).sum()
        )
        finite = np.isfinite(batch.min_clearance)
        self._clear_sum += float(batch.min_clearance[finite].sum())
        self._clear_n += int(finite.sum())

    def rate(self, status: Status) -> float:
        return self.counts[status] / self.episodes if self.episodes else 0.0

    def as_dict(self) -> dict[str, Any]:
        """The keys of ``probavoid bench --json`` (SPEC §5), plus step counts."""
        from probavoid.stats import rate_interval  # scipy: loaded only when needed

        ok = self.counts["success"]
        return {
            "episodes": self.episodes,
            "success_rate": self.rate("success"),
            "collision_rate": self.rate("collision"),
            "first_sight_collision_rate": (
                self.first_sight / self.episodes if self.episodes else 0.0
            ),
            **{f"{s}_rate": self.rate(s) for s in STATUSES[2:]},
            "mean_time_s": self._time_sum / ok if ok else None,
            "mean_path_length": self._path_sum / ok if ok else None,
            "mean_min_clearance": self._clear_sum / self._clear_n if self._clear_n else None,
            "discomfort_frequency": self.discomfort_steps / self.steps if self.steps else 0.0,
            **{f"{s}_ci95": rate_interval(self.counts[s], self.episodes) for s in STATUSES},
            "steps": self.steps,
            "obstacle_steps": self.obstacle_steps,
        }


def run_study(
    scenario: Scenario,
    planner: str | Planner,
    seeds: Sequence[int],
    *,
    chunk: int = 10_000,
    on_chunk: Callable[[int, int], None] | None = None,
    **params: Any,
) -> StudySummary:
    """Every seed of ``seeds`` run and folded into one :class:`StudySummary`, ``chunk``
    episodes at a time: memory stays bounded by one chunk whatever the number of episodes
    (no per-episode results are kept). ``on_chunk(done, total)`` reports progress.

    A planner without a kernel works too (one instance per episode), slowly.
    """
    if not isinstance(scenario, Scenario):
        raise ValueError(f"scenario: expected a Scenario, got {type(scenario).__name__}")
    chunk = positive_int(chunk, "chunk")
    proto = _resolve_planner(planner, params)
    seed_list = seeds if isinstance(seeds, range) else list(seeds)
    total = len(seed_list)
    summary = StudySummary()
    for lo in range(0, total, chunk):
        part = [int(s) for s in seed_list[lo : lo + chunk]]
        sc = [scenario] * len(part)
        batch = BatchEpisodes(scenario, _episode_tracks(sc, part), part, proto.name)
        if proto.kernel() is not None:
            run_batch(batch, proto)
        else:
            run_batch(batch, [copy.deepcopy(proto) for _ in part])
        summary.add(batch)
        del batch
        if on_chunk is not None:
            on_chunk(min(lo + chunk, total), total)
    return summary
