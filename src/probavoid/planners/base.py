"""The planner interface and registry (SPEC §3).

Every planner gets the same observation — robot position, goal, and the obstacles'
position histories — and returns the robot's next position. Planners are built by name::

    planner = make_planner("paper", c1=0.01, k=2.0)
    x_next = planner.plan(x, goal, histories)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar, TypeVar, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from probavoid._checks import as_float_array, as_history, as_points, positive
from probavoid.kernel import FieldKernel, plan_histories, plan_windows

if TYPE_CHECKING:
    from probavoid.robot import RobotModel
    from probavoid.world import StaticMap

__all__ = [
    "EpisodeInfo",
    "Planner",
    "PlanningRegions",
    "register_planner",
    "make_planner",
    "available_planners",
    "group_histories",
    "pack_histories",
]

FloatArray = NDArray[np.float64]
Histories = ArrayLike | Sequence[ArrayLike]


@dataclass(frozen=True)
class EpisodeInfo:
    """What the simulator tells a planner at the start of an episode.

    Attributes
    ----------
    dt : observation interval, seconds.
    speed : the robot's speed, m/s (its step is ``speed * dt``).
    robot_radius, obstacle_radius : metres (the paper's planner ignores them).
    reference : (T, 2) the scenario's recorded path, if it has one (``human`` replays it).
    robot_model : the robot's motion model (:mod:`probavoid.robot`); ``None``: holonomic
        (the planner's output is the next position).
    static : the walls and furniture (:class:`probavoid.world.StaticMap`), known to the
        planner (a map); ``None``: open space.
    position_noise : metres, the standard deviation of the error of the obstacle positions
        the planner is given (its tracker's accuracy; the perception's ``noise``): how much
        of the obstacles' apparent wiggle is measurement, not motion. 0: exact positions.
    """

    dt: float = 1.0
    speed: float = 0.5
    robot_radius: float = 0.3
    obstacle_radius: float = 0.3
    reference: FloatArray | None = field(default=None, repr=False, compare=False)
    robot_model: RobotModel | None = None
    static: StaticMap | None = field(default=None, repr=False, compare=False)
    position_noise: float = 0.0


@dataclass(frozen=True)
class PlanningRegions:
    """The prediction regions a planner plans with at one step, one per observed obstacle
    (:meth:`Planner.planning_regions`; the episode viewer draws them).

    Attributes
    ----------
    means : (N, 2) centres, metres (where the planner predicts the obstacle).
    covs : (N, 2, 2) covariances, m^2; the region is the ``k``-sigma ellipse.
    k : Mahalanobis radius.
    label : what is drawn, for a legend (e.g. ``"calibrated, k = 1.5, 1 step ahead"``).
    grown : (N, 2, 2) or ``None``: the shape matrices ``Q`` of the regions as the planner's
        cost grows them (``{p: p^T Q^-1 p <= 1}`` around ``means``), when it does.
    grown_label : what ``grown`` is, for a legend.
    nearest : whether the planner repels from each region's point ``X_d`` nearest the robot.
    note : anything else a legend must say about the planner's use of the regions.
    """

    means: FloatArray
    covs: FloatArray
    k: float
    label: str
    grown: FloatArray | None = None
    grown_label: str = ""
    nearest: bool = False
    note: str = ""

    @classmethod
    def empty(cls, k: float, label: str, **extra: Any) -> PlanningRegions:
        """No obstacle in sight: arrays of ``N = 0`` rows."""
        return cls(np.zeros((0, 2)), np.zeros((0, 2, 2)), k, label, **extra)


class Planner:
    """Base class: ``reset`` at the start of an episode, then ``plan`` once per step."""

    name: ClassVar[str] = "planner"

    def __init__(self) -> None:
        self.info = EpisodeInfo()

    def reset(self, info: EpisodeInfo | None = None) -> None:
        """Start a new episode; planners with memory clear it here."""
        if info is not None:
            self.info = info

    def plan(
        self, x: ArrayLike, goal: ArrayLike, histories: Histories, dt: float | None = None
    ) -> FloatArray:
        """The robot's next position ``(2,)``.

        Parameters
        ----------
        x, goal : (2,) robot position and goal, metres.
        histories : (N, T, 2) array, or a list of N arrays (T_i, 2), oldest first.
        dt : observation interval; defaults to the episode's.
        """
        spec = self.kernel()
        if spec is not None and _is_fast(x, goal, histories, dt):
            # Float arrays of the right shapes: the kernel checks finiteness itself; if
            # something is not finite, the checks below name it.
            hist = cast(FloatArray, histories)
            step_dt = self.info.dt if dt is None else cast(float, dt)
            lengths = np.full(hist.shape[0], hist.shape[1], dtype=np.int64)
            out = plan_histories(spec, cast(FloatArray, x), cast(FloatArray, goal),
                                 np.ascontiguousarray(hist), lengths,
                                 self._kernel_reach(spec, step_dt))
            if not isinstance(out, str):
                return out
        xq = as_points(x, "x")
        g = as_points(goal, "goal")
        if xq.shape != (2,) or g.shape != (2,):
            raise ValueError(f"x and goal: expected shape (2,), got {xq.shape} and {g.shape}")
        step_dt = self.info.dt if dt is None else positive(dt, "dt")
        return self._plan(xq, g, _as_history_list(histories), step_dt)

    def _plan(
        self, x: FloatArray, goal: FloatArray, histories: list[FloatArray], dt: float
    ) -> FloatArray:
        raise NotImplementedError

    def command(
        self, state: ArrayLike, goal: ArrayLike, histories: Histories, dt: float | None = None
    ) -> FloatArray:
        """The command for the episode's robot model (:attr:`EpisodeInfo.robot_model`):
        ``(2,)``, e.g. ``(v, omega)`` for a unicycle.

        ``state``: ``(5,)`` ``[x, y, theta, v, omega]`` (the state before this step). This
        default is the one tracking law (:meth:`probavoid.robot.RobotModel.track`) driving
        the robot towards :meth:`plan`'s next position; planners that plan in the model's
        own controls override it. Without a robot model it is :meth:`plan`'s position.
        """
        s = np.asarray(state, dtype=np.float64)
        target = self.plan(s[:2].copy(), goal, histories, dt)
        model = self.info.robot_model
        if model is None:
            return target
        step_dt = self.info.dt if dt is None else float(dt)
        return np.asarray(model.track(s, target, step_dt), dtype=np.float64)

    def planning_regions(self, histories: list[FloatArray], dt: float) -> PlanningRegions | None:
        """The regions this planner plans with on seeing ``histories`` (``(T_i, 2)``, oldest
        first, one per obstacle) at interval ``dt``, one step ahead; ``None`` for a planner
        that plans without prediction regions. Call it after :meth:`reset` with the
        episode's :class:`EpisodeInfo` (radii and speed shape some planners' regions)."""
        return None

    # --- the vectorised path of the stateless planners ----------------------------------

    def kernel(self) -> FieldKernel | None:
        """What this planner computes, for the fused kernel (:mod:`probavoid.kernel`), or
        ``None`` when it keeps state per episode or is not a potential-field planner.

        Planners with a kernel plan many episodes in one call (:meth:`plan_batch`, and the
        batch engine :func:`probavoid.sim.simulate_batch`); the others are run one
        instance per episode through :meth:`plan`. ``kernel().v is None`` means the step
        follows each episode's robot speed.
        """
        return None

    def episode_speed(self) -> float:
        """The robot speed (m/s) this planner steps at in the current episode."""
        return self.info.speed

    def _kernel_reach(self, spec: FieldKernel, dt: float) -> float:
        return float((self.episode_speed() if spec.v is None else spec.v) * dt)

    def plan_batch(
        self,
        x: ArrayLike,
        goal: ArrayLike,
        hist: ArrayLike,
        valid: ArrayLike,
        dt: float | None = None,
        speed: ArrayLike | None = None,
    ) -> FloatArray:
        """Plan ``E`` independent robots at once (planners with a :meth:`kernel` only).

        Parameters
        ----------
        x, goal : (E, 2) robot positions and goals, metres.
        hist : (E, N, H, 2) obstacle histories, oldest first, padded at the front.
        valid : (E, N, H) bool, the observed positions: per row a suffix (an obstacle seen
            since it last appeared; all False: absent).
        dt : observation interval; defaults to the episode's.
        speed : (E,) or scalar robot speeds, m/s; defaults to :meth:`episode_speed`
            (a planner built with an explicit ``v`` always uses that).

        Returns
        -------
        (E, 2) next positions, equal to :meth:`plan` for each robot.
        """
        spec = self.kernel()
        if spec is None:
            raise NotImplementedError(
                f"planner {self.name!r}: no batch kernel (it keeps state per episode); "
                "call plan() once per episode"
            )
        xq = as_points(x, "x")
        g = as_points(goal, "goal")
        if xq.ndim != 2 or g.shape != xq.shape:
            raise ValueError(f"x and goal: expected shape (E, 2), got {xq.shape} and {g.shape}")
        h = as_float_array(hist, "hist")
        if h.ndim != 4 or h.shape[0] != xq.shape[0] or h.shape[-1] != 2:
            raise ValueError(f"hist: expected shape (E={xq.shape[0]}, N, H, 2), got {h.shape}")
        v = np.asarray(valid)
        if v.dtype != bool or v.shape != h.shape[:-1]:
            raise ValueError(f"valid: expected a bool array of shape {h.shape[:-1]}")
        count = v.sum(axis=-1)
        if not np.array_equal(v, np.arange(h.shape[2]) >= h.shape[2] - count[..., None]):
            raise ValueError("valid: each row must be a suffix (the most recent positions)")
        if not np.isfinite(h[v]).all():
            raise ValueError("hist: contains NaN or infinite values where valid")
        step_dt = self.info.dt if dt is None else positive(dt, "dt")
        s = as_float_array(self.episode_speed() if speed is None else speed, "speed")
        if s.shape not in ((), (xq.shape[0],)) or not np.isfinite(s).all() or np.any(s <= 0):
            raise ValueError(f"speed: expected positive speeds, scalar or ({xq.shape[0]},)")
        reach = spec.reach(np.broadcast_to(s, (xq.shape[0],)), step_dt)
        return plan_windows(spec, xq, g, h, count, reach)


def _is_fast(x: object, goal: object, histories: object, dt: object) -> bool:
    """Inputs that need no conversion: float64 arrays ``(2,)``, ``(2,)``, ``(N, T>=1, 2)``
    and ``dt`` a positive finite float or None."""
    return (
        type(x) is np.ndarray and x.dtype == np.float64 and x.shape == (2,)
        and type(goal) is np.ndarray and goal.dtype == np.float64 and goal.shape == (2,)
        and type(histories) is np.ndarray and histories.dtype == np.float64
        and histories.ndim == 3 and histories.shape[1] >= 1 and histories.shape[2] == 2
        and (dt is None or (type(dt) is float and 0.0 < dt < math.inf))
    )


def _as_history_list(histories: Histories) -> list[FloatArray]:
    if isinstance(histories, np.ndarray):
        if histories.ndim == 2 and histories.shape[0] == 0:
            return []
        arr = as_history(histories, "histories")
        if arr.ndim == 2:
            return [arr]
        if arr.ndim != 3:
            raise ValueError(f"histories: expected (N, T, 2), got {arr.shape}")
        return list(arr)
    items = cast(Sequence[ArrayLike], histories)
    if items and all(
        isinstance(h, np.ndarray) and h.dtype == np.float64 and h.ndim == 2
        and h.shape[0] >= 1 and h.shape[1] == 2 for h in items
    ) and np.isfinite(np.concatenate(cast(list[FloatArray], items))).all():  # fmt: skip
        return list(cast(list[FloatArray], items))  # float arrays, all finite: as they are
    return [as_history(h, f"histories[{i}]") for i, h in enumerate(items)]


def pack_histories(histories: list[FloatArray]) -> tuple[FloatArray, NDArray[np.int64]]:
    """Histories of different lengths as one ``(N, T_max, 2)`` array, zero-padded at the
    front, and their lengths ``(N,)`` (the kernel's layout, :mod:`probavoid.kernel`)."""
    n = len(histories)
    lengths = np.fromiter((h.shape[0] for h in histories), dtype=np.int64, count=n)
    t_max = int(lengths.max()) if n else 1
    if n and np.all(lengths == t_max):
        return np.ascontiguousarray(np.stack(histories)), lengths
    packed = np.zeros((n, t_max, 2))
    for i, h in enumerate(histories):
        packed[i, t_max - h.shape[0] :] = h
    return packed, lengths


def concat_histories(
    histories: list[FloatArray],
) -> tuple[FloatArray, NDArray[np.intp], NDArray[np.intp]]:
    """Histories end to end, the compiled planners' layout: positions ``(sum T_i, 2)``
    (C-contiguous), where each starts ``(N,)`` and its length ``(N,)``."""
    lengths = np.array([h.shape[0] for h in histories], dtype=np.intp)
    points = np.concatenate(histories) if histories else np.zeros((0, 2))
    return (np.ascontiguousarray(points, dtype=np.float64), np.cumsum(lengths) - lengths,
            lengths)  # fmt: skip


def group_histories(histories: list[FloatArray]) -> list[tuple[NDArray[np.intp], FloatArray]]:
    """Group histories by length so each group is one ``(n, T, 2)`` array.

    Returns a list of ``(indices, stacked)`` pairs; vectorised code runs once per group.
    """
    by_len: dict[int, list[int]] = {}
    for i, h in enumerate(histories):
        if h.ndim != 2:
            raise ValueError(f"histories[{i}]: expected shape (T, 2), got {h.shape}")
        by_len.setdefault(h.shape[0], []).append(i)
    return [
        (np.array(idx, dtype=np.intp), np.stack([histories[i] for i in idx]))
        for idx in by_len.values()
    ]


P = TypeVar("P", bound=type[Planner])
_REGISTRY: dict[str, Callable[..., Planner]] = {}


def register_planner(name: str) -> Callable[[P], P]:
    """Class decorator: make a planner available to :func:`make_planner` under ``name``."""

    def deco(cls: P) -> P:
        if name in _REGISTRY:
            raise ValueError(f"planner {name!r} is already registered")
        cls.name = name
        _REGISTRY[name] = cls
        return cls

    return deco


def available_planners() -> list[str]:
    """Registered planner names."""
    return sorted(_REGISTRY)


def make_planner(name: str, **params: Any) -> Planner:
    """Build a registered planner; an unknown name or parameter, or a bad parameter value,
    is a ``ValueError`` that names it."""
    if not isinstance(name, str) or name not in _REGISTRY:
        raise ValueError(f"planner: unknown name {name!r} (known: {', '.join(sorted(_REGISTRY))})")
    factory = _REGISTRY[name]
    known = _parameters(factory)
    unknown = sorted(set(params) - set(known))
    if unknown:
        raise ValueError(
            f"planner {name!r}: unknown parameter {unknown[0]!r} (known: {', '.join(known)})"
        )
    try:
        return factory(**params)
    except (TypeError, ValueError) as exc:
        if any(str(exc).startswith(f"{key}") for key in params):
            raise  # already names the parameter
        raise ValueError(f"planner {name!r}: {exc}") from exc


def planner_parameters(name: str) -> list[str]:
    """The parameter names ``make_planner(name, ...)`` accepts."""
    return _parameters(_REGISTRY[name])


def _parameters(factory: Callable[..., Planner]) -> list[str]:
    params = getattr(factory, "parameters", None)
    if params is not None:
        return list(params)
    if dataclasses.is_dataclass(factory):
        return [f.name for f in dataclasses.fields(factory) if f.init]
    return []

