"""Real pedestrians: the ETH/UCY replace-one-pedestrian protocol (SPEC §2.3).

A pedestrian whose track lasts at least 8 s and whose start and end lie at least 3 m
apart is replaced by the robot: same start, its last position as the goal, a time limit
of twice its duration, and its mean speed (at least 0.5 m/s). Everybody else is replayed
as recorded and does not react. Robot radius 0.2 m, pedestrian radius 0.1 m (a collision
is a centre distance under 0.3 m); a step with a centre distance under 0.5 m (clearance
under 0.2 m) counts as discomfort — an intrusion into personal space.

Episodes are chosen deterministically: the eligible tracks of a file in the order of
their first frame (then pedestrian id); episode ``i`` of a file is the ``i``-th of them.
The replaced pedestrian's own recorded path is the ``human`` reference, scored the same
way (the ``human`` planner replays it).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from probavoid.data.ethucy import Recording, Track, load_ethucy, resolve_data_file
from probavoid.sim.scenario import ObstacleTracks, Scenario

__all__ = [
    "MIN_DURATION_S",
    "MIN_DISPLACEMENT_M",
    "ROBOT_RADIUS",
    "PED_RADIUS",
    "ReplayEpisode",
    "eligible_tracks",
    "ethucy_episodes",
    "ethucy_scenario",
]

FloatArray = NDArray[np.float64]

MIN_DURATION_S = 8.0
MIN_DISPLACEMENT_M = 3.0
MIN_SPEED = 0.5
ROBOT_RADIUS = 0.2
PED_RADIUS = 0.1
DISCOMFORT_CLEARANCE = 0.5 - ROBOT_RADIUS - PED_RADIUS


@dataclass(frozen=True)
class ReplayEpisode:
    """One replace-one-pedestrian episode: the scenario and who was replaced."""

    scenario: Scenario
    recording: str
    track_index: int
    ped_id: float | int
    reference: FloatArray  # the replaced pedestrian's recorded positions (T, 2)


def eligible_tracks(recording: Recording) -> list[int]:
    """Indices of the tracks the robot may replace, in episode order."""
    out = []
    for i, tr in enumerate(recording.tracks):
        duration = (len(tr) - 1) * recording.dt
        disp = float(np.linalg.norm(tr.positions[-1] - tr.positions[0]))
        if duration >= MIN_DURATION_S - 1e-9 and disp >= MIN_DISPLACEMENT_M:
            out.append(i)
    return sorted(out, key=lambda i: (recording.tracks[i].start_frame, recording.tracks[i].ped_id))


@lru_cache(maxsize=16)
def _load(path: Path, dt: float | None = None) -> Recording:
    return load_ethucy(path, dt=dt)


def _dense(recording: Recording) -> tuple[NDArray[np.int64], FloatArray, NDArray[np.bool_]]:
    frames, pos, present = recording.positions_by_frame()
    return frames, np.nan_to_num(pos), present


def ethucy_scenario(recording: Recording, track_index: int) -> ReplayEpisode:
    """The episode in which the robot replaces ``recording.tracks[track_index]``."""
    tr: Track = recording.tracks[track_index]
    frames, pos, present = _dense(recording)
    dt = recording.dt
    steps_recorded = len(tr) - 1
    duration = steps_recorded * dt
    max_steps = 2 * steps_recorded
    speed = max(MIN_SPEED, tr.path_length() / duration)
    first = int(np.searchsorted(frames, tr.start_frame))
    n_samples = max_steps + 1
    others = np.array([j for j in range(len(recording.tracks)) if j != track_index], dtype=int)
    window_pos = np.zeros((n_samples, others.size, 2))
    window_present = np.zeros((n_samples, others.size), dtype=bool)
    avail = min(n_samples, frames.size - first)
    window_pos[:avail] = pos[first : first + avail][:, others]
    window_present[:avail] = present[first : first + avail][:, others]
    keep = window_present.any(axis=0)  # only pedestrians that share the time window
    tracks = ObstacleTracks(
        window_pos[:, keep], window_present[:, keep], np.full(int(keep.sum()), PED_RADIUS)
    )
    reference = tr.positions.copy()
    name = f"{recording.name}#{track_index}"
    scenario = Scenario(
        name=name,
        start=tr.positions[0].copy(),
        goal=tr.positions[-1].copy(),
        obstacles=lambda seed: tracks,
        robot_radius=ROBOT_RADIUS,
        robot_speed=speed,
        dt=dt,
        max_steps=max_steps,
        goal_tolerance=ROBOT_RADIUS,
        discomfort_dist=DISCOMFORT_CLEARANCE,
        reference=reference,
    )
    return ReplayEpisode(scenario, recording.name, track_index, tr.ped_id, reference)


def ethucy_episodes(
    data: str | Path, episodes: int | None = None, first: int = 0, dt: float | None = None
) -> list[ReplayEpisode]:
    """Episodes ``first .. first + episodes - 1`` of a file (all eligible by default).

    ``dt``: seconds between annotations; default from the frame step
    (:func:`probavoid.data.load_ethucy`)."""
    recording = _load(resolve_data_file(data).resolve(), dt)
    idx = eligible_tracks(recording)
    chosen = idx[first:] if episodes is None else idx[first : first + episodes]
    return [ethucy_scenario(recording, i) for i in chosen]
