"""Planners behind one registry and one interface (SPEC §3)."""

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
