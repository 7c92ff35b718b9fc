"""Gymnasium environments over the benchmark suites (SPEC §2).

Every environment steps the simulator's own episode (:class:`~probavoid.sim.engine.
EpisodeStepper`: the scenario's obstacle tracks, the swept collision check, the stuck rule
and the metrics of SPEC §4), so an episode driven through an environment is the episode
:func:`probavoid.simulate` runs — the same seed, the same obstacles, the same scores.

Seeding. ``reset(seed=s)`` starts the suite's episode ``s`` (the seed of
``probavoid.simulate`` and of ``probavoid bench``; for the replay, episode ``s`` modulo the
number of eligible pedestrians). ``reset()`` without a seed draws the next episode number
from ``np_random`` — seeded by the last seeded reset (Gymnasium seeds it from the operating
system if there never was one), so ``reset(seed=s)`` followed by unseeded resets is a
reproducible sequence of episodes. ``options={"episode": i}`` picks episode ``i``
directly. Nothing reads a global random state; the episodes themselves are the suites'
seeded ones, so the environment needs no randomness of its own.

Robot model. Every environment takes ``kinematics=`` (a name of
:data:`probavoid.robot.ROBOT_MODELS`, with ``robot_limits={"w_max": 1.0, ...}`` overriding
the suite's defaults, as ``--kinematics`` and ``--param robot.NAME=VALUE`` do on the command
line: :func:`probavoid.bench.robot_model_for`) or ``robot_model=`` (a
:class:`~probavoid.robot.RobotModel`); by default the suite's own robot (holonomic, the
doorway's unicycle).

Action, holonomic robot: the robot's velocity, m/s, ``Box(-v_max, v_max, (2,))`` (``v_max``
the largest robot speed of the environment's episodes); a vector longer than the episode's
speed is scaled down to it. The robot moves ``velocity * dt`` per step. A speed within
:data:`SPEED_RTOL` (relative) of the limit passes unchanged: the ORCA wheel computes in
float32 and overshoots by up to ~1e-5, and the tolerance lets every planner drive the
environment exactly as it drives the simulator.

Action, robot with a motion model: the model's command, a ``Box`` of its bounds
(:func:`action_bounds`): unicycle ``(v, omega)`` in ``[v_min, v_max] x [-w_max, w_max]``;
diff-drive ``(v, omega)`` in the wheel diamond's bounding box ``[-v_wheel_max,
v_wheel_max] x [-2 v_wheel_max / b, 2 v_wheel_max / b]``; CrowdNav's unicycle ``(v, r)`` in
``[0, v_max] x [-rotation_max, rotation_max]``; a :class:`~probavoid.robot.Holonomic`
model the velocity box. The engine clips every command to the exact limits
(:meth:`~probavoid.robot.RobotModel.clip`: the diamond itself, the acceleration limits at
the current state) and moves the robot exactly along its path
(:meth:`~probavoid.sim.engine.EpisodeStepper.advance_command`), as the simulator does.

Observation: the ``Dict`` of :func:`probavoid.control.pack_observation` — robot position
and velocity, goal, the episode's constants, and per obstacle (padded to
``max_obstacles`` with a mask) its recent positions and the paper's prediction region
(mean, covariance). With a motion model also the robot's state ``robot_state`` =
``[x, y, theta, v, omega]`` and the model itself (``robot_model``, ``robot_limits``), so
that a policy (:func:`probavoid.policy`) can give the model's command from the observation
alone.

Reward and termination, CrowdNav's (``crowd_sim/envs/crowd_sim.py``):

==========================================  ===========  ===================
the step ends in                            reward       episode
==========================================  ===========  ===================
a collision (swept clearance < 0)           ``-0.25``    ``terminated``
the goal (within the scenario's tolerance)  ``+1``       ``terminated``
the time limit, or stuck (SPEC §4)          ``0``        ``truncated``
otherwise, clearance ``d < 0.2`` m          ``(d - 0.2) * 0.5 * dt``
otherwise                                   ``0``
==========================================  ===========  ===================

(``0.2`` is the scenario's ``discomfort_dist``, 0.2 m in every suite.) As in the
simulator a collision outranks reaching the goal in the same step; unlike CrowdSim, whose
timeout check comes first and fires one step early (see :mod:`probavoid.scenarios.crowd`),
a goal reached in the last step counts.

``info``: ``status`` (``"running"`` until the end, then the episode's), ``step`` and the
step's ``clearance``; at the end also ``metrics``, the episode's metrics exactly as
``probavoid.simulate(...).metrics()`` reports them (SPEC §4). ``env.unwrapped.result()``
gives the full :class:`~probavoid.sim.engine.EpisodeResult` (for plots and the viewer).

Rendering: ``render_mode="rgb_array"`` returns an ``(H, W, 3)`` frame, drawn off-screen
(no display needed); ``"human"`` draws into a matplotlib window when the backend is
interactive, and otherwise (headless, ``MPLBACKEND=Agg``) logs once and draws off-screen.
A frame draws the scenario's walls and, with a motion model, the robot's heading.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from matplotlib.figure import Figure
from numpy.typing import NDArray

from probavoid.control import EPISODE_FIELDS, clip_speed, model_limits_vector, pack_observation
from probavoid.envs.render import (
    AXES_BOX,
    FRAME_SIZE,
    draw_episode_frame,
    episode_figure,
    frame_rgb,
)
from probavoid.planners.base import EpisodeInfo
from probavoid.robot import (
    ROBOT_MODELS,
    CrowdNavUnicycle,
    DiffDrive,
    Holonomic,
    RobotModel,
    Unicycle,
)
from probavoid.scenarios.crowd import crowd_scenario
from probavoid.scenarios.doorway import doorway_scenario
from probavoid.scenarios.ethucy import ReplayEpisode, ethucy_episodes
from probavoid.scenarios.paper import paper_scenario
from probavoid.sim.engine import MAX_HISTORY, EpisodeResult, EpisodeStepper, episode_info
from probavoid.sim.scenario import ObstacleTracks, Scenario

__all__ = [
    "COLLISION_PENALTY",
    "DISCOMFORT_PENALTY_FACTOR",
    "SPEED_RTOL",
    "SUCCESS_REWARD",
    "CrowdCrossingEnv",
    "DoorwayEnv",
    "NavigationEnv",
    "PaperCrossingEnv",
    "PedestrianReplayEnv",
]

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]
Obs = dict[str, Any]

#: CrowdNav's ``env.config`` ``[reward]`` section.
SUCCESS_REWARD = 1.0
COLLISION_PENALTY = -0.25
DISCOMFORT_PENALTY_FACTOR = 0.5
#: Label of the environment's episodes in their metrics (``planner`` field).
ENV_PLANNER_NAME = "env"
_SEED_RANGE = 2**31 - 1
#: Relative speed excess an action may have before it is scaled down (module docstring).
SPEED_RTOL = 1e-4
#: Relative slack of the observation's bounds on a robot model's state (rounding).
_STATE_RTOL = 1e-9


def action_bounds(model: RobotModel) -> tuple[FloatArray, FloatArray]:
    """``low, high (2,)``: the box of ``model``'s commands (module docstring). The box holds
    every admissible command; the engine clips to the exact limits."""
    if isinstance(model, Unicycle):
        return np.array([model.v_min, -model.w_max]), np.array([model.v_max, model.w_max])
    if isinstance(model, DiffDrive):
        hi = np.array([model.v_wheel_max, model.w_max])
        return -hi, hi
    if isinstance(model, CrowdNavUnicycle):
        return np.array([0.0, -model.rotation_max]), np.array([model.v_max, model.rotation_max])
    if isinstance(model, Holonomic):
        return np.full(2, -model.v_max), np.full(2, model.v_max)
    raise ValueError(f"robot_model: no action space for a {type(model).__name__}")


def _turn_rate_bound(model: RobotModel, dt: float) -> float:
    """rad/s, the largest |omega| of ``model``'s state after a step of ``dt`` seconds (a
    holonomic robot's heading can turn by up to pi in a step, CrowdNav's by r)."""
    if isinstance(model, Unicycle | DiffDrive):
        return float(model.w_max)
    if isinstance(model, CrowdNavUnicycle):
        return model.rotation_max / dt
    return math.pi / dt


def resolve_robot_model(
    suite: str,
    speed: float,
    kinematics: str | None = None,
    robot_limits: dict[str, Any] | None = None,
    robot_model: RobotModel | None = None,
    default: RobotModel | None = None,
) -> RobotModel | None:
    """The robot model of an environment: ``robot_model`` as given; else ``kinematics``
    with the suite's limits for ``speed`` overridden by ``robot_limits``
    (:func:`probavoid.bench.robot_model_for`); else the suite's own (``default``;
    ``None``: holonomic). A ``ValueError`` names a bad or conflicting argument."""
    if robot_model is not None:
        if kinematics is not None or robot_limits:
            raise ValueError("robot_model: give it or kinematics / robot_limits, not both")
        if not isinstance(robot_model, RobotModel):
            raise ValueError(f"robot_model: expected a RobotModel, got {robot_model!r}")
        return robot_model
    if kinematics is None and not robot_limits:
        return default
    if kinematics is None:
        kinematics = default.name if default is not None else "holonomic"
    from probavoid.bench import robot_model_for  # pandas: only when asked for

    model: RobotModel | None = robot_model_for(kinematics, robot_limits, speed, suite)
    return model


class NavigationEnv(gym.Env[Obs, FloatArray]):
    """Base class: an environment over a list of episodes of one suite (module docstring).

    Subclasses say what episode ``n`` is (:meth:`episode_scenario`) and pass the bounds of
    their episodes to this constructor.

    Parameters
    ----------
    max_obstacles : obstacle slots in the observation (more present: the nearest).
    max_speed : the largest robot speed of any episode, m/s (the holonomic action bound).
    history : positions per obstacle in the observation (the simulator's 20).
    window, k : the prediction region of the observation (SPEC defaults 5 and 2).
    bound : metres; every position of the observation is within ``[-bound, bound]``.
    render_mode : ``None``, ``"rgb_array"`` or ``"human"``.
    robot_model : the robot's motion model in every episode (:meth:`reset` puts it into
        the episode's scenario); ``None``: holonomic.
    dt : seconds, the shortest step of the episodes (bounds a model's turn rate in the
        observation; needed with a robot model).
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array", "human"], "render_fps": 4}

    def __init__(
        self,
        *,
        max_obstacles: int,
        max_speed: float,
        history: int = MAX_HISTORY,
        window: int = 5,
        k: float = 2.0,
        bound: float = 1000.0,
        render_mode: str | None = None,
        robot_model: RobotModel | None = None,
        dt: float | None = None,
    ) -> None:
        super().__init__()
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode: unknown {render_mode!r} "
                f"(known: {', '.join(self.metadata['render_modes'])})"
            )
        if int(max_obstacles) != max_obstacles or max_obstacles < 1:
            raise ValueError(f"max_obstacles: must be a positive integer, got {max_obstacles!r}")
        if int(history) != history or history < 1:
            raise ValueError(f"history: must be a positive integer, got {history!r}")
        if not (np.isfinite(bound) and bound > 0):
            raise ValueError(f"bound: must be finite and > 0, got {bound!r}")
        self.render_mode = render_mode
        self.max_obstacles = int(max_obstacles)
        self.history = int(history)
        self.window = int(window)
        self.k = float(k)
        self.bound = float(bound)
        self.max_speed = float(max_speed)
        if robot_model is not None and not isinstance(robot_model, RobotModel):
            raise ValueError(f"robot_model: expected a RobotModel, got {robot_model!r}")
        #: The robot's motion model (``None``: holonomic, the action is a velocity).
        self.robot_model = robot_model
        M, H, b = self.max_obstacles, self.history, self.bound

        def box(shape: tuple[int, ...], lo: float, hi: float) -> spaces.Box:
            return spaces.Box(lo, hi, shape, dtype=np.float64)

        speed = self.max_speed if robot_model is None else max(self.max_speed,
                                                                 robot_model.max_speed)
        v_hi = speed * (1.0 + 2.0 * SPEED_RTOL)
        robot_hi = np.array([b, b, v_hi, v_hi])
        entries: dict[str, spaces.Space[Any]] = {
            "robot": spaces.Box(-robot_hi, robot_hi, (4,), dtype=np.float64),
            "goal": box((2,), -b, b),
            "episode": box((len(EPISODE_FIELDS),), 0.0, b),
            "obstacle_mask": spaces.MultiBinary(M),
            "obstacle_history": box((M, H, 2), -b, b),
            "history_mask": spaces.MultiBinary((M, H)),
            "obstacle_radius": box((M,), 0.0, b),
            # mu = 2 r_i - r_(i-1); a movement is at most 2 b long.
            "region_mean": box((M, 2), -3 * b, 3 * b),
            "region_cov": box((M, 2, 2), -4 * b * b, 4 * b * b),
        }
        if robot_model is None:
            self.action_space = spaces.Box(-self.max_speed, self.max_speed, (2,),
                                           dtype=np.float64)
        else:
            if dt is None or not (np.isfinite(dt) and dt > 0):
                raise ValueError(f"dt: a robot model needs the episodes' dt > 0, got {dt!r}")
            lo, hi = action_bounds(robot_model)
            self.action_space = spaces.Box(lo, hi, (2,), dtype=np.float64)
            slack = 1.0 + _STATE_RTOL
            w = _turn_rate_bound(robot_model, float(dt)) * slack
            v = robot_model.max_speed * slack
            state_hi = np.array([b, b, math.pi, v, w])
            limits = model_limits_vector(robot_model)
            entries["robot_state"] = spaces.Box(-state_hi, state_hi, (5,), dtype=np.float64)
            entries["robot_model"] = spaces.Discrete(len(ROBOT_MODELS))
            # Constants; the bounds only need to hold them.
            room = np.abs(limits) + 1.0
            entries["robot_limits"] = spaces.Box(-room, room, limits.shape, dtype=np.float64)
        self.observation_space = spaces.Dict(entries)
        self._replaced: dict[int, tuple[Scenario, Scenario]] = {}
        self.episode_info: EpisodeInfo | None = None
        self._stepper: EpisodeStepper | None = None
        self._velocity = np.zeros(2)
        self._offscreen: Figure | None = None
        self._window: Any = None  # a pyplot figure, for render_mode="human"
        self._human_fallback_logged = False

    # --- what subclasses define ----------------------------------------------------------

    def episode_scenario(self, episode: int) -> tuple[Scenario, ObstacleTracks | None]:
        """Episode ``episode`` of the suite: its scenario and the obstacles' motion
        (``None``: the scenario's own for seed ``episode``, as for live obstacles)."""
        raise NotImplementedError

    def _init_suite(
        self,
        suite: str,
        base: Scenario,
        kinematics: str | None,
        robot_limits: dict[str, Any] | None,
        robot_model: RobotModel | None,
        **kwargs: Any,
    ) -> None:
        """What a suite's environment does in its ``__init__``: the robot model from the
        arguments (:func:`resolve_robot_model`), this class set up with ``base``'s speed and
        ``dt``, and ``base`` with that model as :attr:`scenario`."""
        model = resolve_robot_model(suite, base.robot_speed, kinematics, robot_limits,
                                    robot_model, base.robot_model)  # fmt: skip
        NavigationEnv.__init__(self, max_speed=base.robot_speed, robot_model=model, dt=base.dt,
                               **kwargs)  # fmt: skip
        self.scenario = self._modelled(base)

    def _modelled(self, scenario: Scenario) -> Scenario:
        """``scenario`` with this environment's robot model (one copy per scenario)."""
        if scenario.robot_model == self.robot_model:
            return scenario
        cached = self._replaced.get(id(scenario))
        if cached is None or cached[0] is not scenario:
            cached = (scenario, dataclasses.replace(scenario, robot_model=self.robot_model))
            self._replaced[id(scenario)] = cached
        return cached[1]

    # --- Gymnasium API -------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Obs, dict[str, Any]]:
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = sorted(set(options) - {"episode"})
        if unknown:
            raise ValueError(f"options: unknown key {unknown[0]!r} (known: episode)")
        if options.get("episode") is not None:
            episode = int(options["episode"])
        elif seed is not None:
            episode = int(seed)
        else:
            episode = int(self.np_random.integers(_SEED_RANGE))
        scenario, given = self.episode_scenario(episode)
        scenario = self._modelled(scenario)
        stepper = EpisodeStepper(scenario, given, episode, ENV_PLANNER_NAME)
        tracks = stepper.tracks
        self._check_bounds(scenario, tracks)
        self._stepper = stepper
        self.episode_info = episode_info(scenario, tracks)
        self._velocity = np.zeros(2)
        info = {"status": "running", "step": 0, "episode": episode, "scenario": scenario.name}
        if self.render_mode == "human":
            self.render()
        return self._observation(), info

    def step(
        self, action: FloatArray
    ) -> tuple[Obs, SupportsFloat, bool, bool, dict[str, Any]]:
        ep = self._stepper
        if ep is None:
            raise RuntimeError("step: call reset() first")
        a = np.asarray(action, dtype=np.float64)
        what = "velocity" if ep.model is None else f"{ep.model.name} command"
        if a.shape != (2,) or not np.isfinite(a).all():
            raise ValueError(f"action: expected a finite {what} of shape (2,), got {action!r}")
        scenario = ep.scenario
        x = ep.x
        if ep.model is None:
            velocity = clip_speed(a, scenario.robot_speed, SPEED_RTOL)
            clearance = ep.advance(x + velocity * scenario.dt)
        else:  # clipped to the model's exact limits by the engine
            clearance = ep.advance_command(a)
        self._velocity = (ep.x - x) / scenario.dt
        reward = 0.0
        terminated = truncated = False
        status = ep.status
        if ep.done:
            if status == "collision":
                reward, terminated = COLLISION_PENALTY, True
            elif status == "success":
                reward, terminated = SUCCESS_REWARD, True
            else:
                truncated = True
        elif ep.first_collision == ep.steps:  # a scenario that does not stop there
            reward = COLLISION_PENALTY
        elif clearance < scenario.discomfort_dist:
            reward = (
                (clearance - scenario.discomfort_dist) * DISCOMFORT_PENALTY_FACTOR * scenario.dt
            )
        info: dict[str, Any] = {
            "status": status if ep.done else "running",
            "step": ep.steps,
            "clearance": float(clearance),
        }
        if ep.done:
            info["metrics"] = ep.result().metrics()
        if self.render_mode == "human":
            self.render()
        return self._observation(), float(reward), terminated, truncated, info

    def render(self) -> NDArray[np.uint8] | None:
        if self.render_mode is None:
            gym.logger.warn("render: no render_mode was given (use 'rgb_array' or 'human')")
            return None
        if self._stepper is None:
            raise RuntimeError("render: call reset() first")
        if self.render_mode == "rgb_array":
            return frame_rgb(self._draw(self._offscreen_figure()))
        if not _interactive_backend():
            if not self._human_fallback_logged:
                log.info("render: the matplotlib backend is not interactive; "
                         "drawing off-screen (no window)")
                self._human_fallback_logged = True
            self._draw(self._offscreen_figure())
            return None
        import matplotlib.pyplot as plt

        if self._window is None:
            self._window = plt.figure(figsize=FRAME_SIZE)
            self._window.subplots_adjust(**AXES_BOX)
            self._window.add_subplot()
            plt.show(block=False)
        self._draw(self._window).canvas.draw_idle()
        plt.pause(1.0 / self.metadata["render_fps"])
        return None

    def close(self) -> None:
        if self._window is not None:
            import matplotlib.pyplot as plt

            plt.close(self._window)
        self._window = None
        self._offscreen = None

    # --- helpers -------------------------------------------------------------------------

    def result(self) -> EpisodeResult:
        """The current episode scored so far (final once it has ended)."""
        if self._stepper is None:
            raise RuntimeError("result: call reset() first")
        return self._stepper.result()

    def _observation(self) -> Obs:
        ep = self._stepper
        assert ep is not None and self.episode_info is not None
        histories, visible = ep.observe(self.history)
        info = self.episode_info
        episode = (ep.steps * ep.scenario.dt, info.dt, info.speed, info.robot_radius,
                   info.obstacle_radius)
        return pack_observation(
            ep.x, self._velocity, ep.scenario.goal, histories, ep.tracks.radius[visible],
            episode, max_obstacles=self.max_obstacles, history=self.history,
            window=self.window, k=self.k,
            state=None if ep.model is None else ep.state, robot_model=ep.model,
        )

    def _check_bounds(self, scenario: Scenario, tracks: ObstacleTracks) -> None:
        reach = scenario.max_steps * scenario.robot_speed * scenario.dt
        far = max(float(np.max(np.abs(scenario.start))) + reach,
                  float(np.max(np.abs(scenario.goal))),
                  float(np.max(np.abs(tracks.positions[tracks.present]), initial=0.0)),
                  scenario.max_steps * scenario.dt)
        if far > self.bound:
            raise ValueError(
                f"bound: episode {scenario.name!r} reaches {far:.1f} m (or s), "
                f"beyond the observation bound {self.bound:g}; pass a larger bound"
            )
        if scenario.robot_model is None and scenario.robot_speed > self.max_speed * (1 + 1e-12):
            raise ValueError(
                f"max_speed: episode {scenario.name!r} has speed {scenario.robot_speed}, "
                f"beyond the action bound {self.max_speed}"
            )

    def _offscreen_figure(self) -> Figure:
        if self._offscreen is None:
            self._offscreen = episode_figure()
        return self._offscreen

    def _draw(self, fig: Figure) -> Figure:
        """The current step drawn on ``fig``: the paths so far, the regions of now."""
        ep = self._stepper
        assert ep is not None
        result = ep.result()
        present = ep.tracks.present[: ep.steps + 1]
        view = np.concatenate([result.robot, ep.scenario.goal[None],
                               ep.tracks.positions[: ep.steps + 1][present]])
        state = ep.status if ep.done else "running"
        title = (f"{ep.scenario.name}, episode {ep.seed}: step {ep.steps} of at most "
                 f"{ep.scenario.max_steps} ({state})")
        draw_episode_frame(fig.axes[0], result, ep.steps, goal=ep.scenario.goal, view=view,
                           window=self.window, k=self.k, robot_radius=ep.scenario.robot_radius,
                           title=title, static=ep.scenario.static)
        return fig


def _interactive_backend() -> bool:
    import matplotlib

    backend = matplotlib.get_backend().lower()
    try:
        from matplotlib.backends import BackendFilter, backend_registry

        interactive = backend_registry.list_builtin(BackendFilter.INTERACTIVE)
        return backend in {b.lower() for b in interactive}
    except ImportError:  # matplotlib < 3.9
        return backend not in {"agg", "cairo", "pdf", "pgf", "ps", "svg", "template"}


class PaperCrossingEnv(NavigationEnv):
    """``probavoid/PaperCrossing-v0``: the paper suite (SPEC §2.1), one pattern.

    ``pattern``: ``linear``, ``random-speed``, ``random-heading``, ``random`` (default) or
    ``multi`` (three obstacles). ``dt = 1`` s, speed 0.5 m/s, 100 steps. ``kinematics``,
    ``robot_limits``, ``robot_model``: the robot (module docstring; default holonomic).
    """

    def __init__(
        self,
        pattern: str = "random",
        *,
        max_steps: int = 100,
        kinematics: str | None = None,
        robot_limits: dict[str, Any] | None = None,
        robot_model: RobotModel | None = None,
        **kwargs: Any,
    ) -> None:
        base = paper_scenario(pattern, max_steps)
        self.pattern = pattern
        kwargs.setdefault("max_obstacles", base.tracks(0).n_obstacles)
        self._init_suite("paper", base, kinematics, robot_limits, robot_model, **kwargs)

    def episode_scenario(self, episode: int) -> tuple[Scenario, ObstacleTracks | None]:
        return self.scenario, self.scenario.tracks(episode)


class CrowdCrossingEnv(NavigationEnv):
    """``probavoid/CrowdCrossing-v0``: CrowdSim's circle crossing (SPEC §2.2).

    ``humans`` ORCA humans (default 5), invisible robot, ``dt = 0.25`` s, 25 s.
    ``max_steps`` and ``rng`` as :func:`probavoid.scenarios.crowd_scenario`.
    ``kinematics``, ``robot_limits``, ``robot_model``: the robot (module docstring;
    default holonomic).
    """

    def __init__(
        self,
        humans: int = 5,
        *,
        max_steps: int = 100,
        rng: str = "numpy",
        kinematics: str | None = None,
        robot_limits: dict[str, Any] | None = None,
        robot_model: RobotModel | None = None,
        **kwargs: Any,
    ) -> None:
        if rng not in ("numpy", "crowdnav"):
            raise ValueError(f"rng: unknown kind {rng!r} (known: numpy, crowdnav)")
        base = crowd_scenario(humans, max_steps=max_steps, rng=rng)  # type: ignore[arg-type]
        self.humans = int(humans)
        kwargs.setdefault("max_obstacles", max(1, self.humans))
        self._init_suite("crowd", base, kinematics, robot_limits, robot_model, **kwargs)
        self._cache: tuple[int, ObstacleTracks] | None = None

    def episode_scenario(self, episode: int) -> tuple[Scenario, ObstacleTracks | None]:
        # Seeded resets repeat (check_env, evaluation loops): keep the last ORCA run.
        if self._cache is None or self._cache[0] != episode:
            self._cache = (episode, self.scenario.tracks(episode))
        return self.scenario, self._cache[1]


class PedestrianReplayEnv(NavigationEnv):
    """``probavoid/PedestrianReplay-v0``: the robot replaces a recorded pedestrian (SPEC §2.3).

    ``data``: an ETH/UCY-format file (default: ``$PROBAVOID_DATA``, then
    ``../shared/data/ethucy`` beside the repository — the first file there). Episode ``n``
    is the ``n``-th eligible pedestrian (modulo their number). ``max_obstacles`` defaults
    to the most pedestrians present at once in any episode, so none is dropped.
    ``kinematics``, ``robot_limits``, ``robot_model``: the robot (module docstring; default
    holonomic); a model named by ``kinematics`` gets the fastest episode's speed as its
    limit (one action space for every episode).
    """

    def __init__(
        self,
        data: str | Path | None = None,
        *,
        kinematics: str | None = None,
        robot_limits: dict[str, Any] | None = None,
        robot_model: RobotModel | None = None,
        **kwargs: Any,
    ) -> None:
        from probavoid.data import DATA_ENV, default_data_dir, default_data_files

        if data is None:
            files = default_data_files()
            if not files:
                raise ValueError(
                    f"data: no ETH/UCY file (*.txt) in {default_data_dir()}; put the files "
                    f"there, set ${DATA_ENV}, or pass data=PATH"
                )
            data = files[0]
        self.data = Path(data)
        self.episodes: Sequence[ReplayEpisode] = ethucy_episodes(self.data)
        if not self.episodes:
            raise ValueError(f"data: {self.data} has no pedestrian eligible for replay")
        tracks = [e.scenario.tracks(0) for e in self.episodes]
        most = max(int(t.present.sum(axis=1).max(initial=0)) for t in tracks)
        kwargs.setdefault("max_obstacles", max(1, most))
        speed = max(e.scenario.robot_speed for e in self.episodes)
        model = resolve_robot_model("ethucy", speed, kinematics, robot_limits, robot_model,
                                    self.episodes[0].scenario.robot_model)
        dt = min(e.scenario.dt for e in self.episodes)
        super().__init__(max_speed=speed, robot_model=model, dt=dt, **kwargs)

    def episode_scenario(self, episode: int) -> tuple[Scenario, ObstacleTracks | None]:
        sc = self.episodes[episode % len(self.episodes)].scenario
        return sc, sc.tracks(0)


class DoorwayEnv(NavigationEnv):
    """``probavoid/Doorway-v0``: SICNav's hallway bottleneck (SPEC §2.5) — walls with a 1 m
    door, ``humans`` (default 3) ORCA humans who see the robot and the walls.

    The robot is the suite's unicycle (``v <= 0.95`` m/s, ``|omega| <= 60°/s``) unless
    ``kinematics``, ``robot_limits`` or ``robot_model`` say otherwise
    (``kinematics="holonomic"``: the velocity action). ``dt = 0.25`` s, 15 s. The humans are
    live (stepped with the episode), so every reset runs their warm-up afresh.
    """

    def __init__(
        self,
        humans: int = 3,
        *,
        kinematics: str | None = None,
        robot_limits: dict[str, Any] | None = None,
        robot_model: RobotModel | None = None,
        **kwargs: Any,
    ) -> None:
        base = doorway_scenario(humans)
        self.humans = int(humans)
        kwargs.setdefault("max_obstacles", max(1, self.humans))
        self._init_suite("doorway", base, kinematics, robot_limits, robot_model, **kwargs)

    def episode_scenario(self, episode: int) -> tuple[Scenario, ObstacleTracks | None]:
        return self.scenario, None
