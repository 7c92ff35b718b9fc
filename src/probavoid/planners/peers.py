"""Peer planners from maintained packages (SPEC §3): ``orca`` and ``social-force``.

- ``orca``: CrowdNav's ORCA policy for the robot (``crowd_nav``'s ``crowd_sim/envs/policy/
  orca.py``) through the ``pyrvo`` wheel (RVO2 2.0.3). Each step one ORCA simulation is
  built from the observation — the robot with its current velocity and its goal-directed
  preferred velocity, every observed obstacle at its last position with its last velocity
  and preferred velocity zero (its goal is unknown) — and stepped once; the robot moves
  with its new velocity.
- ``social-force``: the robot as one pedestrian of ``pysocialforce`` (Helbing & Molnár's
  social force with Moussaïd's interaction term), stepped once per observation interval
  together with the observed obstacles, whose goals are guessed ahead along their current
  velocity.

Walls (the static map, :attr:`EpisodeInfo.static`): ``orca`` adds them to its simulation
as pyrvo obstacles (:meth:`probavoid.world.StaticMap.rvo_obstacles`: a segment as a line,
a polygon solid, a circle as the 16-gon around it; ``add_obstacle`` then
``process_obstacles``), so the robot's new velocity keeps off them over
``time_horizon_obst``; ``social-force`` gives them to pysocialforce as line obstacles
(:meth:`~probavoid.world.StaticMap.pysocialforce_obstacles`; lines shorter than its two
samples are stretched about their midpoints so that it sees them), whose obstacle force
repels the robot. Neither plans a way round a wall: ORCA stops at it, the social force
slides along it.

Both estimate an obstacle's velocity as its last movement over ``dt`` (zero with a single
observation) and the robot's own velocity as its last movement (zero at the start of an
episode: :meth:`Planner.reset` clears it), so in a control loop they need nothing but the
positions every planner gets.
"""

from __future__ import annotations

import io
import logging
import sys
import threading
import types
from collections.abc import Callable, Mapping
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from probavoid._checks import positive, positive_int
from probavoid.planners.base import EpisodeInfo, Planner, register_planner

__all__ = ["ORCAPlanner", "SocialForcePlanner", "import_pysocialforce"]

FloatArray = NDArray[np.float64]

#: pyrvo's ``add_agent`` returns RVO2's ``RVO_ERROR`` (``SIZE_MAX``) instead of raising.
_RVO_ERROR = 2**64 - 1
#: CrowdNav's ORCA adds this to every radius (``radius + 0.01 + safety_space``).
_ORCA_RADIUS_MARGIN = 0.01
#: ``pyrvo`` computes in float32: a step that lands within this of the goal lands on it.
_FLOAT32_SNAP = 1e-5


def _observed_velocities(histories: list[FloatArray], dt: float) -> tuple[FloatArray, FloatArray]:
    """Last positions ``(N, 2)`` and velocities ``(N, 2)`` (last movement / ``dt``)."""
    n = len(histories)
    pos = np.empty((n, 2))
    vel = np.zeros((n, 2))
    for i, h in enumerate(histories):
        pos[i] = h[-1]
        if h.shape[0] >= 2:
            vel[i] = (h[-1] - h[-2]) / dt
    return pos, vel


def _preferred_velocity(x: FloatArray, goal: FloatArray, speed: float, dt: float) -> FloatArray:
    """CrowdNav's preferred velocity: towards the goal at ``speed``, ``goal - x`` (m/s) within
    ``speed * 1 s`` of it; never more than reaches the goal in one step of ``dt``."""
    delta = goal - x
    dist = float(np.hypot(delta[0], delta[1]))
    if dist == 0.0:
        return np.zeros(2)
    return delta * min(1.0, speed / dist, 1.0 / dt)


class _VelocityMemory(Planner):
    """Remembers the robot's last position so its velocity is its last movement / ``dt``."""

    def __init__(self) -> None:
        super().__init__()
        self._prev: FloatArray | None = None

    def reset(self, info: EpisodeInfo | None = None) -> None:
        super().reset(info)
        self._prev = None

    def _robot_velocity(self, x: FloatArray, dt: float) -> FloatArray:
        v = np.zeros(2) if self._prev is None else (x - self._prev) / dt
        self._prev = x.copy()
        return v


@register_planner("orca")
class ORCAPlanner(_VelocityMemory):
    """CrowdNav's ORCA robot policy through ``pyrvo``.

    Parameters (CrowdNav's values): ``neighbor_dist = 10`` m, ``max_neighbors = 10``,
    ``time_horizon = 5`` s, ``time_horizon_obst = 5`` s, ``max_speed = 1`` m/s (the
    obstacles' maximum speed inside the robot's simulation), ``safety_space = 0`` m. Every
    radius inside ORCA is ``radius + 0.01 + safety_space`` (CrowdNav); the radii come from
    the episode (:class:`EpisodeInfo`), the robot's maximum speed is the episode's speed.
    """

    parameters: ClassVar[tuple[str, ...]] = (
        "neighbor_dist",
        "max_neighbors",
        "time_horizon",
        "time_horizon_obst",
        "max_speed",
        "safety_space",
    )

    def __init__(
        self,
        neighbor_dist: float = 10.0,
        max_neighbors: int = 10,
        time_horizon: float = 5.0,
        time_horizon_obst: float = 5.0,
        max_speed: float = 1.0,
        safety_space: float = 0.0,
    ) -> None:
        super().__init__()
        self.neighbor_dist = positive(neighbor_dist, "neighbor_dist")
        self.max_neighbors = positive_int(max_neighbors, "max_neighbors", allow_zero=True)
        self.time_horizon = positive(time_horizon, "time_horizon")
        self.time_horizon_obst = positive(time_horizon_obst, "time_horizon_obst")
        self.max_speed = positive(max_speed, "max_speed", allow_zero=True)
        self.safety_space = positive(safety_space, "safety_space", allow_zero=True)
        self._walls: list[list[tuple[float, float]]] = []

    def reset(self, info: EpisodeInfo | None = None) -> None:
        super().reset(info)
        static = self.info.static
        self._walls = [] if static is None or static.is_empty else static.rvo_obstacles()

    def _plan(
        self, x: FloatArray, goal: FloatArray, histories: list[FloatArray], dt: float
    ) -> FloatArray:
        import pyrvo

        info = self.info
        v_robot = self._robot_velocity(x, dt)
        pos, vel = _observed_velocities(histories, dt)
        params = (self.neighbor_dist, self.max_neighbors, self.time_horizon, self.time_horizon_obst)
        pad = _ORCA_RADIUS_MARGIN + self.safety_space
        sim = pyrvo.RVOSimulator(dt, *params, info.robot_radius + pad, info.speed)
        agents = [(x, info.robot_radius + pad, info.speed, v_robot)]
        r_obs = info.obstacle_radius + pad
        agents += [(p, r_obs, self.max_speed, v) for p, v in zip(pos, vel, strict=True)]
        for i, (p, r, vmax, v) in enumerate(agents):
            aid = sim.add_agent(
                (float(p[0]), float(p[1])), *params, r, vmax, (float(v[0]), float(v[1]))
            )
            if aid != i:
                raise RuntimeError(f"pyrvo: add_agent returned {aid} for agent {i}")
            sim.set_agent_pref_velocity(i, (0.0, 0.0))
        for vertices in self._walls:
            sim.add_obstacle(vertices)
        if self._walls:
            sim.process_obstacles()
        pref = _preferred_velocity(x, goal, info.speed, dt)
        sim.set_agent_pref_velocity(0, (float(pref[0]), float(pref[1])))
        sim.do_step()
        nv = sim.get_agent_velocity(0)
        x_next = x + np.array([nv.x, nv.y], dtype=np.float64) * dt
        if float(np.hypot(*(x_next - goal))) <= _FLOAT32_SNAP:
            return goal.copy()
        return x_next


# --- pysocialforce --------------------------------------------------------------------------

_SF_LOCK = threading.Lock()
_SF_LOGGING = "pysocialforce.utils.logging"


def _timeit(f: Callable[..., Any]) -> Callable[..., Any]:
    return f


def import_pysocialforce() -> types.ModuleType:
    """Import ``pysocialforce`` without its side effects.

    Its ``utils/logging.py`` sets the root logger to DEBUG, adds a stderr handler to it and
    opens ``file.log`` in the working directory at import time. That module is replaced by
    a quiet stand-in (a ``pysocialforce`` logger, no handlers, no file) before the package
    is imported; the root logger's level and handlers are restored afterwards in any case.
    """
    with _SF_LOCK:
        if "pysocialforce" in sys.modules and _SF_LOGGING in sys.modules:
            return sys.modules["pysocialforce"]
        root = logging.getLogger()
        level, handlers = root.level, list(root.handlers)
        if _SF_LOGGING not in sys.modules:
            stub = types.ModuleType(_SF_LOGGING)
            stub.__dict__["logger"] = logging.getLogger("pysocialforce")
            stub.__dict__["timeit"] = _timeit
            sys.modules[_SF_LOGGING] = stub
        try:
            import pysocialforce
        finally:
            for h in list(root.handlers):
                if h not in handlers:
                    root.removeHandler(h)
                    h.close()
            root.setLevel(level)
        return pysocialforce


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    raise ValueError(f"config: unsupported value {v!r}")


def _toml(config: Mapping[str, Any]) -> str:
    top = [f"{k} = {_toml_value(v)}" for k, v in config.items() if not isinstance(v, Mapping)]
    lines = top[:]
    for k, v in config.items():
        if isinstance(v, Mapping):
            lines.append(f"[{k}]")
            lines += [f"{kk} = {_toml_value(vv)}" for kk, vv in v.items()]
    return "\n".join(lines) + "\n"


#: pysocialforce stops an agent whose goal is closer than this (``PedState.step``).
_SF_ARRIVAL = 0.5
#: pysocialforce samples a line obstacle every ``1 / resolution`` metres (its default 10 per
#: metre): ``int(length * resolution)`` points, none for a line shorter than 0.1 m.
_SF_RESOLUTION = 10.0


def _seen_lines(lines: FloatArray) -> FloatArray:
    """``lines (N, 4)`` (pysocialforce's ``[x0, x1, y0, y1]``) with every line shorter than
    two samples stretched about its midpoint to two samples' length, so pysocialforce sees
    both its ends (a shorter one it would sample at one point or none: a short polygon edge,
    a small pillar's sides). Stretching only makes a wall look longer."""
    out = np.array(lines, dtype=np.float64)
    d = np.stack([out[:, 1] - out[:, 0], out[:, 3] - out[:, 2]], axis=-1)
    length = np.hypot(d[:, 0], d[:, 1])
    short = length * _SF_RESOLUTION < 2.0
    if np.any(short):
        grow = (2.0 * (1.0 + 1e-9) / _SF_RESOLUTION / length[short] - 1.0) / 2.0
        half = d[short] * grow[:, None]
        out[short, 0] -= half[:, 0]
        out[short, 1] += half[:, 0]
        out[short, 2] -= half[:, 1]
        out[short, 3] += half[:, 1]
    return out


@register_planner("social-force")
class SocialForcePlanner(_VelocityMemory):
    """The robot as a pedestrian of ``pysocialforce`` 1.1.2, one model step per ``dt``.

    Each step: a :class:`pysocialforce.Simulator` holding the robot (row 0) and every
    observed obstacle (position, velocity = last movement / ``dt``, goal = position +
    ``goal_horizon`` seconds of that velocity — their goals are unknown), its ``step_width``
    set to ``dt``, is stepped once and the robot's new position returned.

    Adapter rules (pysocialforce's quirks, see SPEC §6):

    - its settings ``step_width``, ``agent_radius``, ``max_speed_multiplier`` and ``tau``
      count only at the top level of its config, so they are given there;
    - an agent's maximum speed is ``max_speed_multiplier`` times its *initial* speed and
      its desired speed is that maximum. The robot's initial speed is set to the episode's
      speed (with ``max_speed_multiplier = 1``: it never drives faster than that) and then
      its state is replaced by the observed one, so a robot at rest still starts;
      obstacles' initial speeds are their observed speeds (they only matter to
      themselves: in one step the robot's force depends only on the current state);
    - it stops an agent within 0.5 m of its goal, so the robot is given a goal at least
      1 m ahead on the line to its real goal (the force only uses the direction), and
      within one step of its goal it steps onto it (the rule of the other planners);
    - group forces are off (no groups); the walls are its line obstacles (module
      docstring).

    ``config`` merges extra pysocialforce settings (top-level keys or ``{section: {key:
    value}}``, e.g. ``{"social_force": {"factor": 5.1}}``) over these; a section given
    replaces pysocialforce's default section wholesale, as its own loader does.
    """

    parameters: ClassVar[tuple[str, ...]] = ("goal_horizon", "config")

    def __init__(self, goal_horizon: float = 5.0, config: Mapping[str, Any] | None = None) -> None:
        super().__init__()
        self.goal_horizon = positive(goal_horizon, "goal_horizon", allow_zero=True)
        self.config = dict(config or {})
        _toml(self.config)  # validate early
        self._walls: FloatArray | None = None

    def reset(self, info: EpisodeInfo | None = None) -> None:
        super().reset(info)
        static = self.info.static
        self._walls = None
        if static is not None and not static.is_empty:
            self._walls = _seen_lines(static.pysocialforce_obstacles())

    def _settings(self, dt: float) -> str:
        base: dict[str, Any] = {
            "step_width": dt,
            "agent_radius": self.info.robot_radius,
            "max_speed_multiplier": 1.0,
            "scene": {"enable_group": False},
        }
        base.update(self.config)
        return _toml(base)

    def _plan(
        self, x: FloatArray, goal: FloatArray, histories: list[FloatArray], dt: float
    ) -> FloatArray:
        psf = import_pysocialforce()
        speed = self.info.speed
        v_robot = self._robot_velocity(x, dt)
        delta = goal - x
        dist = float(np.hypot(delta[0], delta[1]))
        if dist <= speed * dt * (1 + 1e-9):
            return goal.copy()
        direction = delta / dist
        sf_goal = x + direction * max(dist, 2.0 * _SF_ARRIVAL)
        pos, vel = _observed_velocities(histories, dt)
        n = 1 + len(histories)
        state = np.empty((n, 6))
        state[0, :2], state[0, 2:4], state[0, 4:] = x, v_robot, sf_goal
        state[1:, :2], state[1:, 2:4] = pos, vel
        state[1:, 4:] = pos + vel * self.goal_horizon
        initial = state.copy()
        initial[0, 2:4] = direction * speed  # the robot's desired (= maximum) speed
        with np.errstate(invalid="ignore", divide="ignore"):
            sim = psf.Simulator(
                initial, obstacles=self._walls, config_file=io.StringIO(self._settings(dt))
            )
            sim.peds.update(state, None)  # keeps the initial speeds
            sim.step()
            x_next = np.array(sim.peds.pos()[0], dtype=np.float64)
        if not np.isfinite(x_next).all():
            # Coincident agents with equal velocities make the interaction term 0/0.
            return x.copy()
        return x_next
