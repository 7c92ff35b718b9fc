"""Planners outside the simulator: a control loop, and a Gymnasium policy.

Robot software calls a planner once per control cycle with what its perception sees;
reinforcement-learning code calls a policy with an environment's observation. Both end in
the same call as the simulator's, ``planner.plan(x, goal, histories, dt)``:

- :class:`Tracker` turns timestamped obstacle observations (ids appear and disappear,
  frames arrive at uneven intervals) into the position histories a planner expects — one
  position every planner interval ``dt``, oldest first.
- :class:`ControlLoopPlanner` wraps any registered planner:
  ``plan(robot_state, goal, tracker) -> velocity``, or with ``robot_model=`` the model's
  command (``(v, omega)`` for a unicycle), cheap enough for a 50 Hz loop.
- :func:`policy` makes any registered planner a policy of the environments of
  :mod:`probavoid.envs`: ``policy("paper")(obs) -> action`` (a velocity, or the robot
  model's command). The observation layout is defined here (:func:`pack_observation`,
  :func:`unpack_observation`) so that the environments and the policy share one
  definition, and the policy sees exactly what the simulator shows a planner.

Nothing here needs Gymnasium.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from probavoid._checks import as_float_array, as_points, positive
from probavoid.planners.base import EpisodeInfo, Planner, make_planner
from probavoid.planners.potential import paper_regions
from probavoid.robot import ROBOT_MODELS, RobotModel, make_robot_model, robot_model_limits
from probavoid.tracker import _TIME_SNAP, MAX_HISTORY, Tracker, TrackerStats

__all__ = [
    "ControlLoopPlanner",
    "Observation",
    "PlannerPolicy",
    "Tracker",
    "TrackerStats",
    "clip_speed",
    "model_limits_vector",
    "pack_observation",
    "policy",
    "unpack_observation",
]

FloatArray = NDArray[np.float64]


def clip_speed(velocity: ArrayLike, speed: float, rtol: float = 0.0) -> FloatArray:
    """``velocity (2,)`` scaled down to length ``speed`` if it is longer than
    ``speed * (1 + rtol)``."""
    v = np.array(velocity, dtype=np.float64).reshape(2)
    norm = float(np.hypot(v[0], v[1]))
    if norm > speed * (1.0 + rtol):
        v *= speed / norm
    return v


# --- ControlLoopPlanner --------------------------------------------------------------------

#: Planners that estimate the robot's velocity from their previous call (their last
#: position / ``dt``); a control loop calls them far more often than once per ``dt``.
_ROBOT_MEMORY = ("orca", "social-force")


class ControlLoopPlanner:
    """A registered planner for a control loop: ``plan(robot_state, goal, tracker) ->
    command``.

    Every call asks the planner for its next position one planner interval ``dt`` ahead,
    from the tracker's histories (resampled at ``dt``). Without a robot model it returns the
    velocity towards it (m/s, ``(2,)``, at most ``speed``). With ``robot_model`` it returns
    the model's command (``(v, omega)`` for a unicycle or a differential drive, CrowdNav's
    ``(v, r)``) through :meth:`probavoid.planners.Planner.command`: the one tracking law
    (:mod:`probavoid.robot.tracking`) towards that position, or the planner's own controls —
    admissible at the given state for one interval ``dt`` (``model.admissible(state,
    command, dt)``), exactly what the simulator would apply. Call it every cycle — at 50 Hz
    with ``dt = 0.25`` the robot re-plans 12.5 times per planner step and follows the latest
    command; a base that enforces acceleration limits per cycle clips a command itself
    (``model.advance(state, command, cycle)``).

    Planners that keep state between calls assume one call per ``dt``. The peers that
    remember the robot's last position to estimate its velocity (``orca``,
    ``social-force``) are given the true one instead: ``robot_state`` may carry it
    (``(px, py, vx, vy)``; with a model, the velocity ``v`` along the heading ``theta`` —
    the robot's velocity now, where the simulator's peers see the chord of the last step,
    so on an arc the two differ slightly), else it is estimated from the positions of the
    calls at least ``dt`` apart. The planners that keep other state between steps
    (``predictive``'s watchdog and hand-off, ``sampled``'s, ``human``'s replay; any planner
    without a compiled kernel) are asked again only when there is something new: a new
    frame in the tracker, a new goal, or ``dt`` gone since they were last asked; a call in
    between returns their last command. (Asking them every cycle ran their step counters
    many times too fast; asking them only once per ``dt`` reacted too late: the soak run
    measured 120 contacts in 20 minutes that way, 25 asking at each frame.)

    Parameters
    ----------
    planner : a registered name (:func:`probavoid.available_planners`) or an instance.
    dt : the planner's interval, seconds; the tracker must resample at it.
    speed : the robot's speed, m/s (the planner steps ``speed * dt`` towards its target).
    robot_radius, obstacle_radius : metres, for planners that use sizes.
    robot_model : the robot's motion model (:func:`probavoid.robot.make_robot_model`), or
        ``None`` (default) for a holonomic robot commanded by velocity.
    position_noise : metres, the people tracker's accuracy (the standard deviation of its
        positions' error; :attr:`EpisodeInfo.position_noise`): the planners that look at
        how people's moves scatter (``predictive``, ``sampled``) take it out. Give the same
        to ``Tracker(noise=...)`` to filter the tracks.
    params : planner parameters when ``planner`` is a name.
    """

    def __init__(
        self,
        planner: str | Planner = "paper",
        *,
        dt: float,
        speed: float,
        robot_radius: float = 0.3,
        obstacle_radius: float = 0.3,
        robot_model: RobotModel | None = None,
        position_noise: float = 0.0,
        **params: Any,
    ) -> None:
        if robot_model is not None and not isinstance(robot_model, RobotModel):
            raise ValueError(f"robot_model: expected a RobotModel, got {robot_model!r}")
        if isinstance(planner, str):
            self.planner = make_planner(planner, **params)
        else:
            if params:
                raise ValueError("params: only allowed when planner is given by name")
            self.planner = planner
        self.info = EpisodeInfo(
            dt=positive(dt, "dt"),
            speed=positive(speed, "speed"),
            robot_radius=positive(robot_radius, "robot_radius", allow_zero=True),
            obstacle_radius=positive(obstacle_radius, "obstacle_radius", allow_zero=True),
            robot_model=robot_model,
            position_noise=positive(position_noise, "position_noise", allow_zero=True),
        )
        #: The robot's motion model (``None``: holonomic, commanded by velocity).
        self.robot_model = robot_model
        self.planner.reset(self.info)
        self._needs_velocity = self.planner.name in _ROBOT_MEMORY
        #: Whether the planner is asked once per ``dt`` (it keeps state between steps).
        self.once_per_dt = self.planner.kernel() is None and not self._needs_velocity
        self._anchor: tuple[float, FloatArray] | None = None
        self._last_velocity = np.zeros(2)
        #: The last state and command, to read the applied ``v, omega`` from (``(3,)`` states).
        self._last_command: tuple[FloatArray, FloatArray, float] | None = None
        #: The last plan: its time, the tracker's frame then, the goal, the command.
        self._held: tuple[float, float | None, FloatArray, FloatArray] | None = None

    def reset(self) -> None:
        """Start a new run (the planner forgets its memory)."""
        self.planner.reset(self.info)
        self._anchor = None
        self._last_velocity = np.zeros(2)
        self._last_command = None
        self._held = None

    def plan(
        self, robot_state: ArrayLike, goal: ArrayLike, tracker: Tracker, t: float | None = None
    ) -> FloatArray:
        """The command ``(2,)``: without a robot model the velocity, m/s; with one the
        model's command (e.g. ``(v, omega)``, m/s and rad/s).

        Parameters
        ----------
        robot_state : without a model ``(2,)`` position or ``(4,)`` position and velocity
            (metres, m/s); with a model ``(3,)`` ``(x, y, theta)`` or ``(5,)``
            ``(x, y, theta, v, omega)`` (metres, radians, the last applied command as
            speed and turn rate: what the acceleration limits are relative to; with
            ``(3,)`` they are taken as the command this returned last, as the model's
            ``step`` records it — zero at first).
        goal : ``(2,)`` metres.
        tracker : the obstacles, resampled at ``dt`` (``tracker.dt`` must equal ``dt``).
        t : the cycle's time on the tracker's clock; the histories are carried forward to
            it (default: the latest frame's time).
        """
        state = as_float_array(robot_state, "robot_state")
        model = self.robot_model
        shapes = ((2,), (4,)) if model is None else ((3,), (5,))
        if state.shape not in shapes:
            what = "" if model is None else f" for a {model.name} robot"
            raise ValueError(f"robot_state: expected shape {shapes[0]} or {shapes[1]}{what}, "
                             f"got {state.shape}")
        if not np.isfinite(state).all():
            raise ValueError("robot_state: contains NaN or infinite values")
        if abs(tracker.dt - self.info.dt) > _TIME_SNAP * self.info.dt:
            raise ValueError(
                f"tracker: resamples at dt = {tracker.dt}, the planner's is {self.info.dt}"
            )
        x = state[:2]
        g = as_points(goal, "goal")
        dt = self.info.dt
        now = t if t is not None else tracker.time
        if self.once_per_dt and self._held is not None and now is not None:
            at, frame, held_goal, command = self._held
            if (now < at + dt * (1 - _TIME_SNAP) and frame == tracker.time
                    and np.array_equal(held_goal, g)):  # fmt: skip
                return command.copy()  # nothing new to see, and the step is not over
        u = self._plan(state, x, g, tracker, t)
        if self.once_per_dt and now is not None:
            self._held = (float(now), tracker.time, g.copy(), u.copy())
        return u

    def _plan(
        self, state: FloatArray, x: FloatArray, g: FloatArray, tracker: Tracker, t: float | None
    ) -> FloatArray:
        model = self.robot_model
        dt = self.info.dt
        histories = tracker.histories(t)
        if model is not None:
            full = state if state.shape == (5,) else np.concatenate([state, self._v_omega()])
            if self._needs_velocity:
                self.planner.reset(self.info)
                v = full[3] * np.array([np.cos(full[2]), np.sin(full[2])])
                self.planner.plan(x - v * dt, g, histories, dt)  # seeds its last position
            u = np.asarray(self.planner.command(full, g, histories, dt), dtype=np.float64)
            self._last_command = (full.copy(), u.copy(), dt)  # v, omega: read when needed
            return u
        if self._needs_velocity:
            self.planner.reset(self.info)
            v = state[2:] if state.shape == (4,) else self._estimate_velocity(x, t, tracker)
            self.planner.plan(x - v * dt, g, histories, dt)  # seeds its last position
        x_next = np.asarray(self.planner.plan(x, g, histories, dt), dtype=np.float64)
        velocity = clip_speed((x_next - x) / dt, self.info.speed)
        self._last_velocity = velocity
        return velocity

    def _v_omega(self) -> FloatArray:
        """The ``v, omega`` the last command gives, as the model's ``step`` records them
        (zero before the first)."""
        if self._last_command is None or self.robot_model is None:
            return np.zeros(2)
        full, u, dt = self._last_command
        return np.asarray(self.robot_model.step(full, u, dt), dtype=np.float64)[3:5]

    def _estimate_velocity(self, x: FloatArray, t: float | None, tracker: Tracker) -> FloatArray:
        now = t if t is not None else tracker.time
        if now is None:
            return self._last_velocity
        if self._anchor is None:
            self._anchor = (float(now), x.copy())
            return self._last_velocity
        t0, x0 = self._anchor
        if now - t0 >= self.info.dt:
            v = (x - x0) / (now - t0)
            self._anchor = (float(now), x.copy())
            self._last_velocity = v
            return v
        return self._last_velocity


# --- the environments' observation, and a planner as a policy ------------------------------

#: Entries of ``obs["episode"]``.
EPISODE_FIELDS = ("time_s", "dt_s", "robot_speed", "robot_radius", "obstacle_radius")


@dataclass(frozen=True)
class Observation:
    """An environment observation read back (:func:`unpack_observation`).

    Attributes
    ----------
    x, velocity, goal : (2,) robot position (m), velocity (m/s), goal (m).
    histories : the present obstacles' histories ``(T_i, 2)``, oldest first.
    info : the episode's constants as an :class:`EpisodeInfo` (dt, speed, radii, and the
        robot model when there is one).
    time_s : time since the episode started, seconds.
    state : (5,) ``[x, y, theta, v, omega]`` for a robot with a motion model, else ``None``.
    """

    x: FloatArray
    velocity: FloatArray
    goal: FloatArray
    histories: list[FloatArray]
    info: EpisodeInfo
    time_s: float
    state: FloatArray | None = None


def model_limits_vector(model: RobotModel) -> FloatArray:
    """``(L,)`` the limits of ``model`` in the order of
    :func:`probavoid.robot.robot_model_limits`, 0 for an absent one (no limit; ``v_min``'s
    default): how an observation carries the model (:func:`pack_observation`)."""
    lim = model.limits()
    return np.array([0.0 if lim[k] is None else float(lim[k])  # type: ignore[arg-type]
                     for k in robot_model_limits(model.name)])


def _model_from_vector(index: int, limits: ArrayLike) -> RobotModel:
    """The model :func:`model_limits_vector` encoded (a zero limit: the default)."""
    name = ROBOT_MODELS[int(index)]
    values = np.asarray(limits, dtype=np.float64).reshape(-1)
    return make_robot_model(name, **{k: float(v) for k, v in
                                     zip(robot_model_limits(name), values, strict=True) if v != 0})


def pack_observation(
    x: ArrayLike,
    velocity: ArrayLike,
    goal: ArrayLike,
    histories: list[FloatArray],
    radii: ArrayLike,
    episode: ArrayLike,
    *,
    max_obstacles: int,
    history: int = MAX_HISTORY,
    window: int = 5,
    k: float = 2.0,
    state: ArrayLike | None = None,
    robot_model: RobotModel | None = None,
) -> dict[str, Any]:
    """The observation of :mod:`probavoid.envs` (every array new, float64 / int8).

    ======================  ==========  ====================================================
    key                     shape       content
    ======================  ==========  ====================================================
    ``robot``               (4,)        ``px, py`` (m), ``vx, vy`` (m/s, last step's)
    ``goal``                (2,)        m
    ``episode``             (5,)        ``time_s, dt_s, robot_speed, robot_radius,
                                        obstacle_radius`` (the episode's constants)
    ``obstacle_mask``       (M,)        1 where a slot holds a present obstacle
    ``obstacle_history``    (M, H, 2)   its positions, oldest first, the latest at ``H-1``
    ``history_mask``        (M, H)      1 where ``obstacle_history`` holds a position
    ``obstacle_radius``     (M,)        m
    ``region_mean``         (M, 2)      the paper's prediction region (eq 1–14) of the next
    ``region_cov``          (M, 2, 2)   position: mean (m) and covariance (m²)
    ======================  ==========  ====================================================

    With a robot model (``state`` and ``robot_model`` given) also:

    ======================  ==========  ====================================================
    ``robot_state``         (5,)        ``x, y`` (m), ``theta`` (rad), ``v, omega`` (the
                                        command applied over the last step, m/s, rad/s)
    ``robot_model``         ()          int64, its index in :data:`~probavoid.robot.
                                        ROBOT_MODELS`
    ``robot_limits``        (L,)        its limits (:func:`model_limits_vector`)
    ======================  ==========  ====================================================

    ``M = max_obstacles``, ``H = history``. Slots hold the present obstacles in their
    scenario order; with more than ``M`` present, the ``M`` nearest the robot. Empty slots
    and positions are zero.
    """
    M, H = int(max_obstacles), int(history)
    xq = as_points(x, "x")
    rad = np.asarray(radii, dtype=np.float64).reshape(-1)
    if len(histories) > M:
        last = np.stack([h[-1] for h in histories])
        nearest = np.sort(np.argsort(np.linalg.norm(last - xq, axis=-1), kind="stable")[:M])
        histories = [histories[i] for i in nearest]
        rad = rad[nearest]
    hist = np.zeros((M, H, 2))
    hmask = np.zeros((M, H), dtype=np.int8)
    omask = np.zeros(M, dtype=np.int8)
    radius = np.zeros(M)
    mean = np.zeros((M, 2))
    cov = np.zeros((M, 2, 2))
    n = len(histories)
    for j, h in enumerate(histories):
        tail = np.asarray(h, dtype=np.float64)[-H:]
        hist[j, H - len(tail) :] = tail
        hmask[j, H - len(tail) :] = 1
    if n:
        omask[:n] = 1
        radius[:n] = rad
        reg = paper_regions([np.asarray(h)[-H:] for h in histories], window, k)
        assert reg is not None
        mean[:n], cov[:n] = reg.mean, reg.cov
    out: dict[str, Any] = {
        "robot": np.concatenate([xq, np.asarray(velocity, dtype=np.float64).reshape(2)]),
        "goal": as_points(goal, "goal").copy(),
        "episode": np.array(episode, dtype=np.float64).reshape(len(EPISODE_FIELDS)),
        "obstacle_mask": omask,
        "obstacle_history": hist,
        "history_mask": hmask,
        "obstacle_radius": radius,
        "region_mean": mean,
        "region_cov": cov,
    }
    if (state is None) != (robot_model is None):
        raise ValueError("state, robot_model: give both (a robot model) or neither")
    if robot_model is not None:
        out["robot_state"] = np.array(state, dtype=np.float64).reshape(5)
        out["robot_model"] = np.int64(ROBOT_MODELS.index(robot_model.name))
        out["robot_limits"] = model_limits_vector(robot_model)
    return out


def unpack_observation(obs: Mapping[str, ArrayLike]) -> Observation:
    """What a planner needs from an observation of :func:`pack_observation`."""
    robot = np.asarray(obs["robot"], dtype=np.float64)
    ep = np.asarray(obs["episode"], dtype=np.float64)
    hist = np.asarray(obs["obstacle_history"], dtype=np.float64)
    hmask = np.asarray(obs["history_mask"]).astype(bool)
    omask = np.asarray(obs["obstacle_mask"]).astype(bool)
    histories = [hist[j][hmask[j]] for j in np.flatnonzero(omask)]
    t, dt, speed, r_robot, r_obs = (float(v) for v in ep)
    state = model = None
    if "robot_state" in obs:
        state = np.array(obs["robot_state"], dtype=np.float64).reshape(5)
        model = _model_from_vector(int(np.asarray(obs["robot_model"])), obs["robot_limits"])
    info = EpisodeInfo(dt=dt, speed=speed, robot_radius=r_robot, obstacle_radius=r_obs,
                       robot_model=model)
    return Observation(
        robot[:2].copy(), robot[2:4].copy(), np.asarray(obs["goal"], dtype=np.float64).copy(),
        histories, info, t, state,
    )


class _EpisodeSource(Protocol):
    @property
    def episode_info(self) -> EpisodeInfo | None: ...


class PlannerPolicy:
    """A planner as a policy of :mod:`probavoid.envs`: ``policy(obs) -> action``.

    For a holonomic robot the action is the velocity that takes the robot to the
    planner's next position in one interval, ``(x_next - x) / dt`` (float64, ``(2,)``). For
    a robot with a motion model (the observation has ``robot_state``) it is the model's
    command, :meth:`~probavoid.planners.Planner.command` at that state — what the
    simulator asks the planner for, so an episode through the environment is the
    simulator's. The planner is reset whenever an observation's time is 0 (a new episode),
    with the episode's constants (and robot model) from the observation — or, when ``env``
    is given, from ``env.unwrapped.episode_info``, which also carries a recorded reference
    path (what ``human`` replays) and the map.
    """

    def __init__(self, planner: Planner, env: Any = None) -> None:
        self.planner = planner
        self.env = env
        self._started = False

    def __call__(self, obs: Mapping[str, ArrayLike]) -> FloatArray:
        o = unpack_observation(obs)
        if o.time_s == 0.0 or not self._started:
            info = o.info
            if self.env is not None:
                source: _EpisodeSource = getattr(self.env, "unwrapped", self.env)
                if source.episode_info is not None:
                    info = source.episode_info
            self.planner.reset(info)
            self._started = True
        dt = self.planner.info.dt
        if o.state is not None:
            if self.planner.info.robot_model is None:
                raise ValueError("policy: the observation is of a robot with a motion model, "
                                 "the planner's episode has none")
            return np.asarray(self.planner.command(o.state, o.goal, o.histories, dt),
                              dtype=np.float64)
        x_next = np.asarray(self.planner.plan(o.x, o.goal, o.histories, dt), dtype=np.float64)
        return np.asarray((x_next - o.x) / dt, dtype=np.float64)


def policy(planner: str | Planner = "paper", *, env: Any = None, **params: Any) -> PlannerPolicy:
    """Any registered planner as a policy: ``probavoid.policy("paper")(obs) -> action``.

    ``params`` go to :func:`~probavoid.planners.make_planner`; ``env`` (optional) supplies
    the episode's constants and reference path at each reset (see :class:`PlannerPolicy`).
    """
    if isinstance(planner, str):
        return PlannerPolicy(make_planner(planner, **params), env)
    if params:
        raise ValueError("params: only allowed when planner is given by name")
    return PlannerPolicy(planner, env)

