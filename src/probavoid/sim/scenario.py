"""What an episode is: the robot's task and the obstacles' motion.

In every suite the obstacles do not react to the robot (the paper's obstacle follows its
random pattern, CrowdSim's humans do not see the invisible robot, recorded pedestrians are
replayed), so a seeded episode's obstacle motion is generated up front as
:class:`ObstacleTracks` and the robot is simulated against it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from probavoid._checks import as_points, positive

__all__ = ["BatchTracks", "ObstacleTracks", "Scenario"]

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
        if not np.all(np.isfinite(pos[pres])):
            raise ValueError("positions: NaN or infinite value where an obstacle is present")
        rad = np.broadcast_to(np.asarray(self.radius, dtype=np.float64), (pos.shape[1],))
        if np.any(~np.isfinite(rad)) or np.any(rad < 0):
            raise ValueError("radius: must be finite and >= 0")
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "present", pres)
        object.__setattr__(self, "radius", rad.copy())

    @property
    def n_obstacles(self) -> int:
        return int(self.positions.shape[1])

    @property
    def n_samples(self) -> int:
        return int(self.positions.shape[0])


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
        """Episode ``e``'s tracks (views of the batch where possible)."""
        return ObstacleTracks(self.positions[e], self.present[e], self.radius[e])

    @classmethod
    def stack(cls, tracks: Sequence[ObstacleTracks], samples: int | None = None) -> BatchTracks:
        """Pad and stack episodes' tracks (to ``samples`` samples, default the longest)."""
        n_e = len(tracks)
        s = max((t.n_samples for t in tracks), default=1) if samples is None else samples
        n = max((t.n_obstacles for t in tracks), default=0)
        pos = np.zeros((n_e, s, n, 2))
        pres = np.zeros((n_e, s, n), dtype=bool)
        rad = np.zeros((n_e, n))
        for e, t in enumerate(tracks):
            m = min(s, t.n_samples)
            pos[e, :m, : t.n_obstacles] = t.positions[:m]
            pres[e, :m, : t.n_obstacles] = t.present[:m]
            rad[e, : t.n_obstacles] = t.radius
        # Built from validated tracks: skip the checks of __init__.
        out = cls.__new__(cls)
        object.__setattr__(out, "positions", pos)
        object.__setattr__(out, "present", pres)
        object.__setattr__(out, "radius", rad)
        return out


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
    obstacles : ``seed -> ObstacleTracks`` with at least ``max_steps + 1`` samples.
    stuck_time_s : seconds without progress towards the goal that end the episode as
        ``stuck`` (progress: the best distance to the goal so far improves by at least
        ``stuck_progress`` metres).
    discomfort_dist : clearance (metres) under which a step counts as discomfort.
    stop_on_collision : end the episode at the first collision (default, as CrowdSim).
    reference : (T, 2) a recorded path for the task, if any (ETH/UCY: the replaced
        pedestrian's); the ``human`` planner replays it.

    ``obstacles`` may also have a method ``batch(seeds) -> BatchTracks``: the motion of
    many seeds at once (vectorised), episode ``e`` equal to ``obstacles(seeds[e])``; the
    batch engine uses it when present (it travels with ``obstacles``, so replacing
    ``obstacles`` cannot leave a stale one behind).
    """

    name: str
    start: FloatArray
    goal: FloatArray
    obstacles: Callable[[int], ObstacleTracks] = field(repr=False)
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

    def __post_init__(self) -> None:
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
    def stuck_steps(self) -> int:
        """Steps without progress that mean ``stuck``: ``ceil(stuck_time_s / dt)``, >= 5."""
        return max(5, int(np.ceil(self.stuck_time_s / self.dt - 1e-9)))
