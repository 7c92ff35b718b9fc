"""Simulation: scenarios, the episode loop, the swept collision check and metrics."""

from probavoid.sim.collision import swept_min_distance
from probavoid.sim.engine import EpisodeResult, observe_histories, simulate
from probavoid.sim.scenario import ObstacleTracks, Scenario

__all__ = [
    "EpisodeResult",
    "ObstacleTracks",
    "Scenario",
    "observe_histories",
    "simulate",
    "swept_min_distance",
]
