"""``human``: replays the recorded path of the pedestrian the robot replaces (ETH/UCY).

Not a planner in the usual sense — it is the reference row, scored exactly like the
planners. It needs the scenario's ``reference`` path (``EpisodeInfo.reference``).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from probavoid.planners.base import EpisodeInfo, Planner, register_planner

FloatArray = NDArray[np.float64]


@register_planner("human")
class HumanReplay(Planner):
    """Returns the recorded position one step after the current one."""

    parameters: ClassVar[tuple[str, ...]] = ()

    def __init__(self) -> None:
        super().__init__()
        self._step = 0

    def reset(self, info: EpisodeInfo | None = None) -> None:
        super().reset(info)
        self._step = 0

    def _plan(
        self, x: FloatArray, goal: FloatArray, histories: list[FloatArray], dt: float
    ) -> FloatArray:
        ref = self.info.reference
        if ref is None:
            raise ValueError("planner 'human': this scenario has no recorded reference path")
        self._step += 1
        return np.asarray(ref[min(self._step, len(ref) - 1)], dtype=np.float64).copy()
