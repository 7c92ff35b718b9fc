"""probavoid — moving-obstacle avoidance with probabilistic prediction regions.

A faithful implementation of Ishihara & Hashimoto, "Moving Obstacle Avoidance for the
Mobile Robot using the Probabilistic Inference": constant-velocity prediction (eq 1), a 2-D
normal prediction region from the obstacle's recent movements (eq 2–14) and Khatib's
potential field (eq 15–21), and the planners and benchmark suites built on it. Equation
numbers are the paper's.

The names below are loaded on first use (PEP 562), so that ``import probavoid`` and the
command line start at once; ``probavoid.simulate`` and the rest import what they need when
they are first touched.
"""

from __future__ import annotations

import importlib
import importlib.util
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

__all__ = [
    "PATTERNS",
    "ControlLoopPlanner",
    "EpisodeInfo",
    "EpisodeResult",
    "ObstacleTracks",
    "Planner",
    "PotentialField",
    "PredictionRegion",
    "Scenario",
    "Tracker",
    "available_planners",
    "last_velocity",
    "make_planner",
    "movement_statistics",
    "nearest_point_on_ellipse",
    "paper_scenario",
    "pdf",
    "policy",
    "predict_mean",
    "predict_region",
    "run_study",
    "simulate",
    "simulate_batch",
]

#: The module that defines each public name.
_EXPORTS = {
    name: module
    for module, names in {
        "probavoid.control": ("ControlLoopPlanner", "policy"),
        "probavoid.tracker": ("Tracker",),
        "probavoid.field": ("PotentialField",),
        "probavoid.planners": ("EpisodeInfo", "Planner", "available_planners", "make_planner"),
        "probavoid.prediction": ("last_velocity", "movement_statistics", "predict_mean"),
        "probavoid.region": ("PredictionRegion", "nearest_point_on_ellipse", "pdf",
                             "predict_region"),
        "probavoid.scenarios": ("PATTERNS", "paper_scenario"),
        "probavoid.sim": ("EpisodeResult", "ObstacleTracks", "Scenario", "run_study",
                          "simulate", "simulate_batch"),
    }.items()
    for name in names
}


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is not None:
        value = getattr(importlib.import_module(module), name)
    elif not name.startswith("_") and importlib.util.find_spec(f"{__name__}.{name}"):
        value = importlib.import_module(f"{__name__}.{name}")  # a subpackage: pa.scenarios
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value  # the next access is a plain lookup
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))


if TYPE_CHECKING:
    from probavoid.control import ControlLoopPlanner, policy
    from probavoid.field import PotentialField
    from probavoid.planners import EpisodeInfo, Planner, available_planners, make_planner
    from probavoid.prediction import last_velocity, movement_statistics, predict_mean
    from probavoid.region import PredictionRegion, nearest_point_on_ellipse, pdf, predict_region
    from probavoid.scenarios import PATTERNS, paper_scenario
    from probavoid.sim import (
        EpisodeResult,
        ObstacleTracks,
        Scenario,
        run_study,
        simulate,
        simulate_batch,
    )
    from probavoid.tracker import Tracker
