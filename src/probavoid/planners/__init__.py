"""Planners behind one registry and one interface (SPEC §3).

The registry (:mod:`probavoid.planners.base`) knows no planner; each module below
registers its own with :func:`register_planner` when this package is imported.
"""

from probavoid.planners import peers, potential, predictive, replay, sampled  # noqa: F401
from probavoid.planners.base import (
    EpisodeInfo,
    Planner,
    available_planners,
    make_planner,
    planner_parameters,
    register_planner,
)

__all__ = [
    "EpisodeInfo",
    "Planner",
    "available_planners",
    "make_planner",
    "planner_parameters",
    "register_planner",
]
