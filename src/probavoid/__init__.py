"""probavoid — moving-obstacle avoidance with probabilistic prediction regions.

A faithful implementation of Ishihara & Hashimoto, "Moving Obstacle Avoidance for the
Mobile Robot using the Probabilistic Inference": constant-velocity prediction (eq 1), a 2-D
normal prediction region from the obstacle's recent movements (eq 2–14) and Khatib's
potential field (eq 15–21). Equation numbers are the paper's.
"""

from probavoid.control import ControlLoopPlanner, Tracker, policy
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
