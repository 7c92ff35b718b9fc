"""The soak run (issue 23): an hour of the control loop at 50 Hz among a crowd that keeps
coming, with every perception fault on, through the real :class:`probavoid.Tracker` and
:class:`probavoid.ControlLoopPlanner`.

The world: ``--humans`` people (ORCA, pyrvo) walk between random points of a square of
``--size`` metres and see the robot; each picks a new point when it gets there, so the
crowd never thins. The robot (holonomic, 1 m/s) drives to a random point, then to the next.
The tracker gets a frame every ``--frame-s`` seconds, measured ``latency`` earlier, with
noise, misses, range, occlusion, id switches and false detections
(:class:`probavoid.sim.perception.PerceptionState`), and on top of them what a stream
breaks: a frame sent twice, a frame out of order, a NaN coordinate.

It prints (and with ``--json`` writes) exceptions (target 0), non-finite commands (0),
collisions (contacts begun), goals reached, the planning time per cycle and the memory
growth from the first minute to the end (tracemalloc; target at most 10 MB).

    python benchmarks/soak.py                 # one simulated hour (make soak)
    python benchmarks/soak.py --minutes 0.5   # a short check
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import traceback
import tracemalloc
from typing import Any

import numpy as np

import probavoid as pa
from probavoid.sim.perception import PerceptionState, parse_perception

#: Every fault on, at the issue's magnitudes.
FAULTS = "noise=0.1,dropout=0.2,latency=0.2,range=5,occlusion=1,switch=0.01,false=0.02"
CONTROL_HZ = 50.0
PLAN_DT = 0.25
ROBOT_SPEED = 1.0
ROBOT_RADIUS = 0.3
HUMAN_RADIUS = 0.3
HUMAN_SPEED = 1.0


class Crowd:
    """People walking between random points of the square, ORCA among themselves and the
    robot (an agent whose velocity is set to the robot's each step)."""

    def __init__(self, rng: np.random.Generator, humans: int, size: float, dt: float) -> None:
        import pyrvo

        self.rng, self.size, self.dt = rng, size, dt
        self.sim = pyrvo.RVOSimulator(dt, 10.0, 10, 5.0, 5.0, HUMAN_RADIUS + 0.01, HUMAN_SPEED)
        self.pos = self._points(humans)
        self.goal = self._points(humans)
        for i, p in enumerate(self.pos):
            if self.sim.add_agent(tuple(map(float, p))) != i:
                raise RuntimeError("pyrvo: add_agent failed")
        self.robot_id = self.sim.add_agent((0.0, 0.0))
        self.sim.set_agent_radius(self.robot_id, ROBOT_RADIUS + 0.01)

    def _points(self, n: int) -> np.ndarray:
        return self.rng.uniform(-self.size / 2, self.size / 2, (n, 2))

    def step(self, robot: np.ndarray, robot_velocity: np.ndarray) -> None:
        n = self.pos.shape[0]
        arrived = np.hypot(*(self.goal - self.pos).T) < 0.3
        self.goal[arrived] = self._points(int(arrived.sum()))
        d = self.goal - self.pos
        pref = d / np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-9)[:, None] * HUMAN_SPEED
        for i in range(n):
            self.sim.set_agent_pref_velocity(i, (float(pref[i, 0]), float(pref[i, 1])))
        self.sim.set_agent_position(self.robot_id, (float(robot[0]), float(robot[1])))
        self.sim.set_agent_velocity(self.robot_id, tuple(map(float, robot_velocity)))
        self.sim.set_agent_pref_velocity(self.robot_id, tuple(map(float, robot_velocity)))
        self.sim.do_step()
        for i in range(n):
            v = self.sim.get_agent_velocity(i)
            self.pos[i] += np.array([v.x, v.y]) * self.dt
            self.sim.set_agent_position(i, (float(self.pos[i, 0]), float(self.pos[i, 1])))


def soak(minutes: float, humans: int, size: float, frame_s: float, planner: str,
         seed: int, progress: bool = False) -> dict[str, Any]:  # fmt: skip
    rng = np.random.default_rng(seed)
    cycle = 1.0 / CONTROL_HZ
    cycles = int(round(minutes * 60.0 * CONTROL_HZ))
    per_frame = max(1, int(round(frame_s / cycle)))
    perception = parse_perception(FAULTS)
    assert perception is not None
    # the perception works in frames: its "step" is one frame
    seen = PerceptionState(perception, seed, frame_s, 20)
    lag = seen.lag
    crowd = Crowd(rng, humans, size, frame_s)
    tracker = pa.Tracker(dt=PLAN_DT, keep_s=perception.keep, noise=perception.noise,
                         max_extrapolation=perception.latency + PLAN_DT)  # fmt: skip
    loop = pa.ControlLoopPlanner(planner, dt=PLAN_DT, speed=ROBOT_SPEED,
                                 position_noise=perception.noise, robot_radius=ROBOT_RADIUS,
                                 obstacle_radius=HUMAN_RADIUS)  # fmt: skip
    x = np.zeros(2)
    v = np.zeros(2)
    goal = rng.uniform(-size / 2, size / 2, 2)
    # the crowd and the robot at the recent frames (what the perception measures)
    truth: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    n_frames = 0
    counts = {"exceptions": 0, "non_finite_commands": 0, "collisions": 0, "goals": 0,
              "frames": 0, "stream_faults": 0}  # fmt: skip
    in_contact = False
    travelled = 0.0
    plan_s: list[float] = []
    radius = np.full(humans, HUMAN_RADIUS)
    tracemalloc.start()
    baseline = None
    last_frame = None
    first_error = ""
    for k in range(cycles):
        now = k * cycle
        if k % per_frame == 0:
            crowd.step(x, v)
            f = n_frames
            n_frames += 1
            truth[f] = (crowd.pos.copy(), x.copy())
            truth.pop(f - lag - 1, None)
            m = f - lag
            if m >= 0:
                people, robot_then = truth[m]
                frame = seen.frame(m, people, np.ones(humans, bool), radius, robot_then,
                                    ROBOT_RADIUS, math.inf)  # fmt: skip
                t_frame = m * frame_s
                u = rng.random()
                if u < 0.01 and last_frame is not None:
                    tracker.update(*last_frame)  # sent twice
                    counts["stream_faults"] += 1
                if u > 0.99 and frame:
                    key = next(iter(frame))
                    frame[key] = np.array([np.nan, 0.0])  # a broken coordinate
                    counts["stream_faults"] += 1
                tracker.update(t_frame, frame)
                if 0.495 < u < 0.505 and last_frame is not None:
                    tracker.update(last_frame[0] - frame_s, last_frame[1])  # out of order
                    counts["stream_faults"] += 1
                last_frame = (t_frame, frame)
                counts["frames"] += 1
        t0 = time.perf_counter()
        try:
            command = loop.plan(np.concatenate([x, v]), goal, tracker,
                                max(now, tracker.time or 0.0))  # fmt: skip
        except Exception:  # noqa: BLE001 - the soak counts every one
            counts["exceptions"] += 1
            if not first_error:
                first_error = traceback.format_exc()
            command = np.zeros(2)
        plan_s.append(time.perf_counter() - t0)
        if not np.all(np.isfinite(command)):
            counts["non_finite_commands"] += 1
            command = np.zeros(2)
        v = np.asarray(command, dtype=np.float64)
        x = x + v * cycle
        travelled += float(np.hypot(*v)) * cycle
        gap = float(np.min(np.hypot(*(crowd.pos - x).T))) - ROBOT_RADIUS - HUMAN_RADIUS
        if gap < 0 and not in_contact:
            counts["collisions"] += 1
        in_contact = gap < 0
        if np.hypot(*(goal - x)) < 0.3:
            counts["goals"] += 1
            goal = rng.uniform(-size / 2, size / 2, 2)
        if baseline is None and now >= 60.0:
            baseline = tracemalloc.get_traced_memory()[0]
        if progress and (k + 1) % int(60 * CONTROL_HZ) == 0:  # each simulated minute
            print(f"minute {(k + 1) // int(60 * CONTROL_HZ)}/{math.ceil(minutes)}: "
                  f"exceptions {counts['exceptions']}, collisions {counts['collisions']}, "
                  f"goals {counts['goals']}, plan {np.median(plan_s[-3000:]) * 1e3:.1f} ms",
                  file=sys.stderr, flush=True)  # fmt: skip
    current = tracemalloc.get_traced_memory()[0]
    tracemalloc.stop()
    growth = (current - (baseline if baseline is not None else current)) / 1e6
    out: dict[str, Any] = {
        "simulated_minutes": minutes, "control_hz": CONTROL_HZ, "cycles": cycles,
        "planner": planner, "humans": humans, "faults": FAULTS, **counts,
        "travelled_m": travelled,
        "tracker_stats": tracker.stats.as_dict(),
        "plan_ms_median": float(np.median(plan_s) * 1e3),
        "plan_ms_p99": float(np.percentile(plan_s, 99) * 1e3),
        "memory_growth_mb": growth,
    }  # fmt: skip
    if first_error:
        out["first_exception"] = first_error
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=60.0, help="simulated minutes (60)")
    ap.add_argument("--humans", type=int, default=20)
    ap.add_argument("--size", type=float, default=16.0, help="the square's side, metres")
    ap.add_argument("--frame-s", type=float, default=0.1, help="seconds between frames")
    ap.add_argument("--planner", default="predictive")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=str, default=None, help="also write the result here")
    args = ap.parse_args()
    t0 = time.perf_counter()
    res = soak(args.minutes, args.humans, args.size, args.frame_s, args.planner, args.seed,
               progress=True)
    res["wall_s"] = time.perf_counter() - t0
    for key in ("exceptions", "non_finite_commands", "collisions", "goals", "travelled_m", "frames",
                "stream_faults", "plan_ms_median", "plan_ms_p99", "memory_growth_mb", "wall_s"):
        value = res[key]
        print(f"{key:22s} {value:.3f}" if isinstance(value, float) else f"{key:22s} {value}")
    print(f"{'tracker_stats':22s} {res['tracker_stats']}")
    if "first_exception" in res:
        print(res["first_exception"], file=sys.stderr)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(res, fh, indent=2)
    ok = res["exceptions"] == 0 and res["non_finite_commands"] == 0
    ok &= res["memory_growth_mb"] <= 10.0
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
