"""Scenario suites: the paper's patterns, CrowdSim's circle crossing, ETH/UCY replay."""

from probavoid.scenarios.crowd import crowd_scenario, crowd_starts, crowd_tracks
from probavoid.scenarios.paper import PAPER_PATTERNS, PATTERNS, paper_scenario, paper_tracks

__all__ = ["PAPER_PATTERNS", "PATTERNS", "paper_scenario", "paper_tracks"]
__all__ += ["crowd_scenario", "crowd_starts", "crowd_tracks"]
