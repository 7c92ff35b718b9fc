"""Simulation: scenarios, the batch engine and the episode loop, swept collisions, metrics."""

from probavoid.sim.batch import (
    BatchEpisodes,
    StudySummary,
    run_study,
    simulate_batch,
)
from probavoid.sim.collision import swept_min_distance
from probavoid.sim.engine import EpisodeResult, EpisodeStepper, observe_histories, simulate
from probavoid.sim.scenario import BatchTracks, ObstacleTracks, Scenario

__all__ = [
    "BatchEpisodes",
    "BatchTracks",
    "EpisodeResult",
    "EpisodeStepper",
    "ObstacleTracks",
    "Scenario",
    "StudySummary",
    "observe_histories",
    "run_study",
    "simulate",
    "simulate_batch",
    "swept_min_distance",
]
