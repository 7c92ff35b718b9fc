"""The obstacle-blind baseline and the two potential-field planners of the paper.

- ``straight``: heads for the goal and ignores every obstacle (the difficulty probe).
- ``apf``: Khatib's field (eq 15–21) on the obstacles' *current* positions — no prediction.
- ``paper``: Ishihara & Hashimoto — the field's repulsion from the nearest point ``X_d`` of
  each obstacle's prediction region (eq 1–14), point robot, exactly as published.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from probavoid._checks import positive, positive_int
from probavoid.field import PotentialField, Repulsion
from probavoid.planners.base import EpisodeInfo, Planner, group_histories, register_planner
from probavoid.prediction import last_velocity
from probavoid.region import PredictionRegion, predict_region

FloatArray = NDArray[np.float64]

_FIELD_PARAMS = ("c1", "c2", "p0", "v", "repulsion", "d_min")


def _step_towards(x: FloatArray, goal: FloatArray, reach: float) -> FloatArray:
    delta = goal - x
    dist = float(np.hypot(delta[0], delta[1]))
    if dist <= reach:
        return goal.copy()
    return x + reach * delta / dist


@register_planner("straight")
class StraightPlanner(Planner):
    """Moves straight at the goal at speed ``v`` (m/s); blind to obstacles.

    ``v = None`` uses the episode's robot speed.
    """

    parameters: ClassVar[tuple[str, ...]] = ("v",)

    def __init__(self, v: float | None = None) -> None:
        super().__init__()
        self.v = None if v is None else positive(v, "v")

    def _plan(
        self, x: FloatArray, goal: FloatArray, histories: list[FloatArray], dt: float
    ) -> FloatArray:
        speed = self.info.speed if self.v is None else self.v
        return _step_towards(x, goal, speed * dt)


class _FieldPlanner(Planner):
    """Shared machinery: a :class:`PotentialField` whose ``v`` follows the episode's speed
    unless it was given explicitly."""

    def __init__(
        self,
        c1: float = 0.010,
        c2: float = 3.5e-3,
        p0: float = 1.0,
        v: float | None = None,
        repulsion: Repulsion = "paper",
        d_min: float = 1e-3,
    ) -> None:
        super().__init__()
        self._v_given = v
        self.field = PotentialField(c1, c2, p0, 0.5 if v is None else v, repulsion, d_min)

    def reset(self, info: EpisodeInfo | None = None) -> None:
        super().reset(info)
        if info is not None and self._v_given is None:
            f = self.field
            self.field = PotentialField(f.c1, f.c2, f.p0, info.speed, f.repulsion, f.d_min)

    def regions(self, histories: list[FloatArray]) -> PredictionRegion | None:
        raise NotImplementedError

    def _plan(
        self, x: FloatArray, goal: FloatArray, histories: list[FloatArray], dt: float
    ) -> FloatArray:
        return self.field.step(x, goal, self.regions(histories), dt)


def paper_regions(histories: list[FloatArray], window: int, k: float) -> PredictionRegion | None:
    """The prediction regions (eq 1–14) of obstacles whose histories differ in length."""
    if not histories:
        return None
    n = len(histories)
    mean = np.empty((n, 2))
    cov = np.empty((n, 2, 2))
    vel = np.empty((n, 2))
    for idx, stacked in group_histories(histories):
        r = predict_region(stacked, window=window, k=k)
        mean[idx], cov[idx] = r.mean, r.cov
        vel[idx] = r.velocity if r.velocity is not None else 0.0
    return PredictionRegion(mean, cov, k, vel)


@register_planner("apf")
class APFPlanner(_FieldPlanner):
    """Khatib's potential field on the obstacles' current positions (no prediction):
    ``X_d`` is the obstacle's observed position."""

    parameters: ClassVar[tuple[str, ...]] = _FIELD_PARAMS

    def regions(self, histories: list[FloatArray]) -> PredictionRegion | None:
        if not histories:
            return None
        current = np.stack([h[-1] for h in histories])
        vel = np.stack([last_velocity(h) for h in histories])
        return PredictionRegion(current, np.zeros((len(histories), 2, 2)), 0.0, vel)


@register_planner("paper")
class PaperPlanner(_FieldPlanner):
    """Ishihara & Hashimoto's planner, faithful: eq (1)–(21), point robot.

    Parameters: the field's ``c1, c2, p0, v, repulsion, d_min`` (Table I defaults) and the
    region's ``window`` (movements in eq 7–14, default 5) and ``k`` (Mahalanobis radius,
    default 2).
    """

    parameters: ClassVar[tuple[str, ...]] = _FIELD_PARAMS + ("window", "k")

    def __init__(
        self,
        c1: float = 0.010,
        c2: float = 3.5e-3,
        p0: float = 1.0,
        v: float | None = None,
        repulsion: Repulsion = "paper",
        d_min: float = 1e-3,
        window: int = 5,
        k: float = 2.0,
    ) -> None:
        super().__init__(c1, c2, p0, v, repulsion, d_min)
        self.window = positive_int(window, "window")
        self.k = positive(k, "k", allow_zero=True)

    def regions(self, histories: list[FloatArray]) -> PredictionRegion | None:
        return paper_regions(histories, self.window, self.k)
