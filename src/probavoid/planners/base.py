"""The planner interface and registry (SPEC §3).

Every planner gets the same observation — robot position, goal, and the obstacles'
position histories — and returns the robot's next position. Planners are built by name::

    planner = make_planner("paper", c1=0.01, k=2.0)
    x_next = planner.plan(x, goal, histories)
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar, TypeVar, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from probavoid._checks import as_history, as_points, positive

__all__ = [
    "EpisodeInfo",
    "Planner",
    "register_planner",
    "make_planner",
    "available_planners",
    "group_histories",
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
    """

    dt: float = 1.0
    speed: float = 0.5
    robot_radius: float = 0.3
    obstacle_radius: float = 0.3
    reference: FloatArray | None = field(default=None, repr=False, compare=False)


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
    return [as_history(h, f"histories[{i}]") for i, h in enumerate(items)]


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
    _load_builtin()
    return sorted(_REGISTRY)


def make_planner(name: str, **params: Any) -> Planner:
    """Build a registered planner; an unknown name or parameter, or a bad parameter value,
    is a ``ValueError`` that names it."""
    _load_builtin()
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
    _load_builtin()
    return _parameters(_REGISTRY[name])


def _parameters(factory: Callable[..., Planner]) -> list[str]:
    params = getattr(factory, "parameters", None)
    if params is not None:
        return list(params)
    if dataclasses.is_dataclass(factory):
        return [f.name for f in dataclasses.fields(factory) if f.init]
    return []


def _load_builtin() -> None:
    # Importing the modules registers their planners.
    from probavoid.planners import peers, potential, predictive, replay  # noqa: F401
