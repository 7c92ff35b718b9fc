"""What an episode is: the robot's task and the obstacles' motion.

Where the obstacles do not react to the robot (the paper's obstacle follows its random
pattern, CrowdSim's humans do not see the invisible robot, recorded pedestrians are
replayed), a seeded episode's obstacle motion is generated up front as
:class:`ObstacleTracks` and the robot is simulated against it. Where they do (a visible
robot, people respawned away from it), they are :class:`LiveObstacles`, stepped with the
episode.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import NDArray

from probavoid._checks import as_points, positive

if TYPE_CHECKING:
    from probavoid.robot import RobotModel
    from probavoid.sim.perception import Perception
    from probavoid.world import StaticMap

__all__ = ["BatchTracks", "LiveObstacles", "ObstacleTracks", "RandomWalk", "Scenario"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ObstacleTracks:
    """Obstacle positions at every observation time.

    Attributes
    ----------
    positions : (S + 1, N, 2) metres, sample ``i`` at time ``i * dt``.
    present : (S + 1, N) bool; an absent obstacle is neither seen nor collided with.
    radius : (N,) metres.
    """

    positions: FloatArray
    present: NDArray[np.bool_]
    radius: FloatArray

    def __post_init__(self) -> None:
        pos = np.asarray(self.positions, dtype=np.float64)
        if pos.ndim != 3 or pos.shape[-1] != 2:
            raise ValueError(f"positions: expected (S+1, N, 2), got {pos.shape}")
        pres = np.asarray(self.present, dtype=bool)
        if pres.shape != pos.shape[:2]:
            raise ValueError(f"present: expected {pos.shape[:2]}, got {pres.shape}")
        if not np.isfinite(pos[pres]).all():
            raise ValueError("positions: NaN or infinite value where an obstacle is present")
        rad = np.broadcast_to(np.asarray(self.radius, dtype=np.float64), (pos.shape[1],))
        if np.any(~np.isfinite(rad)) or np.any(rad < 0):
            raise ValueError("radius: must be finite and >= 0")
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "present", pres)
        object.__setattr__(self, "radius", rad.copy())

    @classmethod
    def _trusted(
        cls, positions: FloatArray, present: NDArray[np.bool_], radius: FloatArray
    ) -> ObstacleTracks:
        """Tracks from arrays the engine made and checked already (float64, bool and
        ``(N,)`` float64 of the right shapes): the checks of ``__init__`` cost ~100 µs,
        more than building a result."""
        out = cls.__new__(cls)
        object.__setattr__(out, "positions", positions)
        object.__setattr__(out, "present", present)
        object.__setattr__(out, "radius", radius)
        return out

    @classmethod
    def _deferred(
        cls, draw: Callable[[], FloatArray], present: NDArray[np.bool_], radius: FloatArray
    ) -> ObstacleTracks:
        """Tracks whose ``positions`` are ``draw()``, called when first read (an episode
        whose motion the compiled engine drew only as far as the episode went: the rest
        costs more than the episode, and most readers of a result never look)."""
        out = _DeferredTracks.__new__(_DeferredTracks)
        out.__dict__["_draw"] = draw
        object.__setattr__(out, "present", present)
        object.__setattr__(out, "radius", radius)
        return out

    @property
    def n_obstacles(self) -> int:
        return int(self.radius.shape[0])

    @property
    def n_samples(self) -> int:
        return int(self.present.shape[0])


class _DrawnOnRead:
    """The ``positions`` of :class:`_DeferredTracks`: drawn on first read, then kept."""

    def __get__(self, obj: Any, objtype: Any = None) -> Any:
        if obj is None:
            return self
        d = obj.__dict__
        if "positions" not in d:
            d["positions"] = d.pop("_draw")()
        return d["positions"]

    def __set__(self, obj: Any, value: Any) -> None:
        obj.__dict__["positions"] = value


class _DeferredTracks(ObstacleTracks):
    """:class:`ObstacleTracks` whose positions are drawn when first read
    (:meth:`ObstacleTracks._deferred`); otherwise the same (it pickles and copies as plain
    tracks)."""

    positions = _DrawnOnRead()

    def __reduce__(self) -> tuple[Any, ...]:
        return (ObstacleTracks, (self.positions, self.present, self.radius))


@dataclass(frozen=True)
class BatchTracks:
    """The obstacle motion of ``E`` episodes at once, padded to common sizes.

    Attributes
    ----------
    positions : (E, S + 1, N, 2) metres; anything where an obstacle is absent.
    present : (E, S + 1, N) bool; padding (an episode with fewer obstacles or samples) is
        absent.
    radius : (E, N) metres.
    """

    positions: FloatArray
    present: NDArray[np.bool_]
    radius: FloatArray

    def __post_init__(self) -> None:
        pos = np.asarray(self.positions, dtype=np.float64)
        if pos.ndim != 4 or pos.shape[-1] != 2:
            raise ValueError(f"positions: expected (E, S+1, N, 2), got {pos.shape}")
        pres = np.asarray(self.present, dtype=bool)
        if pres.shape != pos.shape[:3]:
            raise ValueError(f"present: expected {pos.shape[:3]}, got {pres.shape}")
        rad = np.broadcast_to(np.asarray(self.radius, dtype=np.float64),
                              (pos.shape[0], pos.shape[2]))
        if np.any(~np.isfinite(rad)) or np.any(rad < 0):
            raise ValueError("radius: must be finite and >= 0")
        if np.any(pres & ~np.isfinite(pos).all(axis=-1)):  # no copy of the positions
            raise ValueError("positions: NaN or infinite value where an obstacle is present")
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "present", pres)
        object.__setattr__(self, "radius", np.ascontiguousarray(rad))

    @classmethod
    def _trusted(
        cls, positions: FloatArray, present: NDArray[np.bool_], radius: FloatArray
    ) -> BatchTracks:
        """A batch from arrays its generator made finite, of the right dtypes and shapes
        (``radius (E, N)`` contiguous): the checks of ``__init__`` read every position."""
        out = cls.__new__(cls)
        object.__setattr__(out, "positions", positions)
        object.__setattr__(out, "present", present)
        object.__setattr__(out, "radius", radius)
        return out

    @property
    def n_episodes(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n_samples(self) -> int:
        return int(self.positions.shape[1])

    @property
    def n_obstacles(self) -> int:
        return int(self.positions.shape[2])

    def episode(self, e: int) -> ObstacleTracks:
        """Episode ``e``'s tracks (views of the batch; the radii copied). Not checked again:
        the batch was."""
        return ObstacleTracks._trusted(
            self.positions[e], self.present[e], self.radius[e].copy()
        )

    @classmethod
    def stack(cls, tracks: Sequence[ObstacleTracks], samples: int | None = None) -> BatchTracks:
        """Pad and stack episodes' tracks (to ``samples`` samples, default the longest)."""
        n_e = len(tracks)
        s = max((t.n_samples for t in tracks), default=1) if samples is None else samples
        n = max((t.n_obstacles for t in tracks), default=0)
        if n_e and all(t.n_obstacles == n and t.n_samples >= s for t in tracks):
            # Nothing to pad (a suite's episodes): one copy each, in C.
            return cls._trusted(
                np.stack([t.positions[:s] for t in tracks]),
                np.stack([t.present[:s] for t in tracks]),
                np.stack([t.radius for t in tracks]),
            )
        pos = np.zeros((n_e, s, n, 2))
        pres = np.zeros((n_e, s, n), dtype=bool)
        rad = np.zeros((n_e, n))
        for e, t in enumerate(tracks):
            m = min(s, t.n_samples)
            pos[e, :m, : t.n_obstacles] = t.positions[:m]
            pres[e, :m, : t.n_obstacles] = t.present[:m]
            rad[e, : t.n_obstacles] = t.radius
        return cls._trusted(pos, pres, rad)  # from checked tracks


@dataclass(frozen=True, eq=False)
class RandomWalk:
    """Obstacles that draw, every step and each on its own, a speed and a heading offset
    (the paper suite's patterns, the crossing scenario): the description the compiled
    engine needs to draw the motion itself, one sample ahead of the robot, so that an
    episode draws only the steps it lives (:mod:`probavoid._jit`).

    Obstacle ``j`` starts at ``start[j]``; over step ``t`` it moves ``speed dt`` metres
    along ``deg2rad(heading_deg[j] + offset)``; its position is ``start + cumsum(moves)``.
    ``speed`` and ``turn_deg`` (the offset) are a constant or a range ``(low, high)`` drawn
    uniformly. Random draws: ``numpy.random.default_rng(seed)``, the random speeds
    ``(steps, N)`` first, then the random offsets ``(steps, N)`` — as the generators that
    describe themselves so (``CrossingObstacles``, ``PaperObstacles``), to the last bit.

    Attributes
    ----------
    start : (N, 2) metres.
    heading_deg : (N,) nominal headings, degrees.
    speed : m/s, a constant or ``(low, high)``.
    turn_deg : heading offset, degrees, a constant or ``(low, high)``.
    radius : (N,) metres.
    dt : seconds per step.
    steps : moves drawn per episode (``steps + 1`` samples).
    """

    start: FloatArray
    heading_deg: FloatArray
    speed: float | tuple[float, float]
    turn_deg: float | tuple[float, float]
    radius: FloatArray
    dt: float
    steps: int

    def __post_init__(self) -> None:
        start = np.asarray(self.start, dtype=np.float64)
        n = start.shape[0] if start.ndim == 2 and start.shape[1] == 2 else -1
        if n < 0 or not np.isfinite(start).all():
            raise ValueError(f"start: expected finite (N, 2), got shape {start.shape}")
        heading = np.asarray(self.heading_deg, dtype=np.float64).reshape(-1)
        radius = np.asarray(self.radius, dtype=np.float64).reshape(-1)
        if heading.shape != (n,) or not np.isfinite(heading).all():
            raise ValueError(f"heading_deg: expected {n} finite values")
        if radius.shape != (n,) or not np.isfinite(radius).all() or np.any(radius < 0):
            raise ValueError(f"radius: expected {n} finite values >= 0")
        for name in ("speed", "turn_deg"):
            value = getattr(self, name)
            values = value if isinstance(value, tuple) else (value,)
            if len(values) not in (1, 2) or not all(np.isfinite(values)):
                raise ValueError(f"{name}: a finite number or a (low, high) pair")
        if int(self.steps) != self.steps or self.steps < 1:
            raise ValueError(f"steps: must be a positive integer, got {self.steps!r}")
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "heading_deg", heading)
        object.__setattr__(self, "radius", radius)
        object.__setattr__(self, "steps", int(self.steps))

    @property
    def n_obstacles(self) -> int:
        return int(self.start.shape[0])

    def params(self) -> FloatArray:
        """The parameter vector of the compiled walk (layout: ``probavoid._jit.W_*``):
        ``dt``, the speed's low, range, whether drawn, the offset's low, range, whether
        drawn, and where the offsets start in the stream of draws."""
        n = self.n_obstacles

        def law(value: float | tuple[float, float]) -> tuple[float, float, float]:
            if isinstance(value, tuple):
                low, high = (float(v) for v in value)
                return low, high - low, 1.0  # Generator.uniform's (low, high - low)
            return float(value), 0.0, 0.0

        speed, turn = law(self.speed), law(self.turn_deg)
        turn_at = self.steps * n if speed[2] else 0
        return np.array([self.dt, *speed, *turn, float(turn_at)], dtype=np.float64)


class LiveObstacles(Protocol):
    """Obstacles that move as the episode runs, and may react to the robot.

    Each obstacle lives in a slot of its own (a column of the episode's tracks); slots are
    preallocated (:attr:`capacity`) and :attr:`radius` holds every slot's radius once it
    is taken (0 before). The engine reads :meth:`sample` at the start and calls
    :meth:`step` once per step, before the robot's move is checked, with the robot's
    position at the start of the step and its actual velocity over the step before.
    """

    capacity: int
    radius: FloatArray

    def sample(self) -> tuple[FloatArray, NDArray[np.bool_]]:
        """Positions ``(capacity, 2)`` and presence ``(capacity,)`` now."""
        ...

    def step(
        self, robot_position: FloatArray, robot_velocity: FloatArray
    ) -> tuple[FloatArray, NDArray[np.bool_]]:
        """Move one step; the next sample's positions and presence."""
        ...


@dataclass(frozen=True)
class Scenario:
    """A navigation task.

    Attributes
    ----------
    name : label used in tables.
    start, goal : (2,) metres.
    robot_radius : metres (used by metrics; the paper's planner ignores it).
    robot_speed : m/s; the robot's step is ``robot_speed * dt``.
    dt : observation interval, seconds.
    max_steps : time limit in steps (timeout after it).
    goal_tolerance : the episode succeeds when the robot is within this distance of the
        goal (the paper suite: the robot steps exactly onto the goal; CrowdSim: its radius).
    obstacles : ``seed -> ObstacleTracks`` with at least ``max_steps + 1`` samples; or
        ``None`` with ``live``.
    live : ``seed -> LiveObstacles``: obstacles stepped with the episode (they may react
        to the robot); ``None`` (default) for ``obstacles``.
    stuck_time_s : seconds without progress towards the goal that end the episode as
        ``stuck`` (progress: the best distance to the goal so far improves by at least
        ``stuck_progress`` metres).
    discomfort_dist : clearance (metres) under which a step counts as discomfort.
    stop_on_collision : end the episode at the first collision (default, as CrowdSim).
    reference : (T, 2) a recorded path for the task, if any (ETH/UCY: the replaced
        pedestrian's); the ``human`` planner replays it.
    static : the walls and furniture (:class:`probavoid.world.StaticMap`), known to the
        planner; ``None``: open space.
    sensor_range : metres, edge to edge: the robot sees an obstacle only within it (an
        obstacle out of range is not observed, and its history starts afresh when it comes
        back); ``None``: everything.
    robot_model : the robot's motion model (:mod:`probavoid.robot`); ``None``: holonomic,
        the planner's output is the next position.
    robot_heading : the robot's heading at the start, radians; ``None`` (default): facing
        the goal.
    perception : what the robot's tracker reports instead of the truth
        (:class:`probavoid.sim.perception.Perception`: noise, misses, latency, range,
        occlusion, id switches, false detections); ``None`` (default): the true positions.
        The metrics use the truth either way.

    ``obstacles`` may also have a method ``batch(seeds) -> BatchTracks``: the motion of
    many seeds at once (vectorised), episode ``e`` equal to ``obstacles(seeds[e])``; the
    batch engine uses it when present (it travels with ``obstacles``, so replacing
    ``obstacles`` cannot leave a stale one behind). And an attribute ``random_walk``: a
    :class:`RandomWalk` equal to ``obstacles``, with which the compiled engine draws the
    motion itself as the episodes run.
    """

    name: str
    start: FloatArray
    goal: FloatArray
    obstacles: Callable[[int], ObstacleTracks] | None = field(repr=False)
    robot_radius: float = 0.3
    robot_speed: float = 0.5
    dt: float = 1.0
    max_steps: int = 100
    goal_tolerance: float = 1e-9
    stuck_time_s: float = 10.0
    stuck_progress: float = 0.1
    discomfort_dist: float = 0.2
    stop_on_collision: bool = True
    reference: FloatArray | None = field(default=None, repr=False)
    live: Callable[[int], LiveObstacles] | None = field(default=None, repr=False)
    static: StaticMap | None = field(default=None, repr=False)
    sensor_range: float | None = None
    robot_model: RobotModel | None = None
    robot_heading: float | None = None
    perception: Perception | None = None

    def __post_init__(self) -> None:
        if (self.obstacles is None) == (self.live is None):
            raise ValueError("obstacles, live: give exactly one of them")
        if self.sensor_range is not None:
            positive(self.sensor_range, "sensor_range")
        if self.robot_heading is not None and not np.isfinite(self.robot_heading):
            raise ValueError(f"robot_heading: must be finite, got {self.robot_heading!r}")
        start = as_points(self.start, "start")
        goal = as_points(self.goal, "goal")
        if start.shape != (2,) or goal.shape != (2,):
            raise ValueError("start, goal: expected shape (2,)")
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "goal", goal)
        positive(self.robot_radius, "robot_radius", allow_zero=True)
        positive(self.robot_speed, "robot_speed")
        positive(self.dt, "dt")
        positive(self.goal_tolerance, "goal_tolerance")
        positive(self.stuck_time_s, "stuck_time_s")
        if int(self.max_steps) != self.max_steps or self.max_steps < 1:
            raise ValueError(f"max_steps: must be a positive integer, got {self.max_steps!r}")

    @property
    def initial_heading(self) -> float:
        """The robot's heading at the start: :attr:`robot_heading`, or facing the goal."""
        if self.robot_heading is not None:
            return float(self.robot_heading)
        d = self.goal - self.start
        return float(np.arctan2(d[1], d[0]))

    @property
    def is_live(self) -> bool:
        """Whether the obstacles are stepped with the episode (:attr:`live`)."""
        return self.live is not None

    def tracks(self, seed: int) -> ObstacleTracks:
        """The obstacles' motion of episode ``seed``, drawn up front (``obstacles``); a
        ``ValueError`` for live obstacles, whose motion exists once the episode has run."""
        if self.obstacles is None:
            raise ValueError(
                f"scenario {self.name!r}: its obstacles are live (they move with the "
                "episode); their tracks exist once it has run"
            )
        return self.obstacles(seed)

    @property
    def stuck_steps(self) -> int:
        """Steps without progress that mean ``stuck``: ``ceil(stuck_time_s / dt)``, >= 5."""
        return max(5, int(np.ceil(self.stuck_time_s / self.dt - 1e-9)))
