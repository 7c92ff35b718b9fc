"""Is it the freezing robot problem? What a planner was doing when it failed on a replay.

Issue 22 measured ``predictive`` on the dense campus recording (UCY ``students001``) at
0.567 success / 0.233 collision / 0.200 timeout, against the recorded pedestrian's 0.833
/ 0.117. It asked whether that is the *freezing robot problem* (Trautman & Krause, 2010),
before any design: every person is predicted as an independent, ever-wider region, no
path is left free, the planner stops, and the people, who do not react in a replay, walk
into it. This study runs the replays and looks, step by step, at what it calls for:

- *stopped*: the robot's step shorter than ``STOPPED`` of its full step;
- *blocked*: for ``predictive``, every candidate step failed its worst-case safety check
  (the chosen one carries the violation cost). For ``sampled`` this is not recorded.
- for each collision: the robot's speed and the pedestrian's at the step of contact,
  and who did the closing. *Walked into* means the robot's share of the closing speed
  was under a quarter, so the pedestrian closed the gap;
- for each timeout or stuck episode: the share of its steps stopped.

    python studies/freezing.py --data ../shared/data/ethucy/students001.txt --episodes 60

Development scenes only.
"""

from __future__ import annotations

import argparse
import math
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

import probavoid.planners.predictive as predictive_module
from probavoid.bench import run_episode, suite_episodes

#: A step shorter than this fraction of the robot's full step is "stopped".
STOPPED = 0.2
#: The robot's share of the closing speed below which the pedestrian walked into it.
WALKED_INTO = 0.25


class _Recorder:
    """Counts, per episode, the steps at which every ``predictive`` candidate was unsafe."""

    def __init__(self) -> None:
        self.blocked: list[bool] = []
        self._pick = predictive_module.pick

    def __call__(self, cost: Any, wall_clear: Any = None) -> int:
        self.blocked.append(bool(np.min(cost) >= predictive_module._VIOLATION))
        return int(self._pick(cost, wall_clear))


def closing(result: Any) -> dict[str, float] | None:
    """At the first collision: the robot's and the pedestrian's speeds (m/s) and the
    robot's share of the speed at which they closed (1: the robot walked into a standing
    person; 0: a person walked into a standing robot)."""
    s = result.first_collision_step
    if s is None or s < 1:
        return None
    tr = result.tracks
    dt = result.dt if result.dt > 0 else result.time_s / max(result.steps, 1)
    a0, a1 = result.robot[s - 1], result.robot[s]
    ok = tr.present[s] & tr.present[s - 1]
    if not ok.any():
        return None
    d = np.hypot(*(tr.positions[s] - a1).T) - tr.radius
    d[~ok] = np.inf
    j = int(np.argmin(d))
    b0, b1 = tr.positions[s - 1, j], tr.positions[s, j]
    gap = b0 - a0
    unit = gap / max(float(np.hypot(*gap)), 1e-12)
    robot_in = float(np.dot(a1 - a0, unit)) / dt  # towards the person
    person_in = float(np.dot(b0 - b1, unit)) / dt  # towards the robot
    total = max(robot_in, 0.0) + max(person_in, 0.0)
    share = max(robot_in, 0.0) / total if total > 0 else math.nan
    return {
        "robot_speed": float(np.hypot(*(a1 - a0))) / dt,
        "person_speed": float(np.hypot(*(b1 - b0))) / dt,
        "robot_share": share,
    }


def episode_facts(result: Any, spec: Any, blocked: list[bool]) -> dict[str, Any]:
    steps = np.hypot(*np.diff(result.robot, axis=0).T)
    full = spec.scenario.robot_speed * (result.dt if result.dt > 0 else spec.scenario.dt)
    stopped = steps < STOPPED * full
    start, goal = spec.scenario.start, spec.scenario.goal
    straight = max(float(np.hypot(*(goal - start))), 1e-9)
    return {
        "progress": 1.0 - float(np.hypot(*(goal - result.robot[-1]))) / straight,
        "path_ratio": float(steps.sum()) / straight,
        "status": result.status,
        "stopped": float(stopped.mean()) if stopped.size else 0.0,
        "blocked": float(np.mean(blocked)) if blocked else 0.0,
        "closing": closing(result) if result.status == "collision" else None,
        "speed": spec.scenario.robot_speed,
    }


def study(data: list[Path], episodes: int | None, planner: str) -> list[dict[str, Any]]:
    """One record per episode (:func:`episode_facts`)."""
    specs = suite_episodes("ethucy", episodes, 0, data=data)
    recorder = _Recorder()
    predictive_module.pick = recorder  # type: ignore[assignment]
    try:
        out = []
        for spec in specs:
            recorder.blocked = []
            result = run_episode(spec, planner)
            out.append(episode_facts(result, spec, recorder.blocked))
        return out
    finally:
        predictive_module.pick = recorder._pick


def report(planner: str, facts: list[dict[str, Any]]) -> list[str]:
    n = len(facts)
    counts = Counter(f["status"] for f in facts)
    tally = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
    lines = [f"{planner}: {n} episodes, {tally}"]

    def mean(xs: list[float]) -> str:
        return f"{np.mean(xs):.2f}" if xs else "-"

    for status in ("success", "collision", "timeout", "stuck"):
        sel = [f for f in facts if f["status"] == status]
        if sel:
            blocked = mean([f["blocked"] for f in sel]) if planner == "predictive" else "-"
            lines.append(
                f"  {status}: steps stopped {mean([f['stopped'] for f in sel])}, "
                f"steps blocked {blocked}, "
                f"progress {mean([f['progress'] for f in sel])}, "
                f"path / straight line {mean([f['path_ratio'] for f in sel])}"
            )
    hit_facts = [f for f in facts if f["closing"] is not None]
    hits = [f["closing"] for f in hit_facts]
    if hits:
        into = sum(h["robot_share"] < WALKED_INTO for h in hits if not math.isnan(h["robot_share"]))
        slow = sum(f["closing"]["robot_speed"] < STOPPED * f["speed"] for f in hit_facts)
        lines.append(
            f"  collisions: the pedestrian walked into the robot in {into} of {len(hits)} "
            f"(robot's share of the closing speed < {WALKED_INTO}); robot nearly stopped "
            f"(< {STOPPED} of its speed) in {slow}; robot speed at contact "
            f"{mean([h['robot_speed'] for h in hits])} m/s, pedestrian "
            f"{mean([h['person_speed'] for h in hits])} m/s"
        )
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", type=Path, nargs="+", required=True, help="ETH/UCY files")
    ap.add_argument("--episodes", type=int, default=None, help="pedestrians per file")
    ap.add_argument("--planners", default="predictive,sampled", help="comma-separated")
    args = ap.parse_args()
    for path in args.data:
        if not path.is_file():
            ap.error(f"--data: {path} not found")
    for planner in args.planners.split(","):
        print("\n".join(report(planner, study(args.data, args.episodes, planner))), flush=True)


if __name__ == "__main__":
    main()
