"""Observation in -> cmd_vel out, over Zenoh on localhost: the ``probavoid ros`` node against
the simulated robot of ``probavoid ros demo`` with 20 tracked people at 20 Hz.

The robot publishes ``/odom`` and ``TrackedPersons`` at ``--rate`` Hz and goes back and forth
between the crowd suite's start and goal (a new goal at each arrival) for ``--seconds``;
each latency is from publishing an odometry message to receiving the command that answers
it (a router for discovery, as ``rmw_zenohd``; the two sessions then connect directly).
Counted: commands *late* by more than one period, odometry messages never answered
(*missing*). Targets (issue 24): median <= 5 ms, p99 <= 20 ms; a 10-minute run
(``--seconds 600``) with no command missing or late.

    python benchmarks/ros_latency.py [--seconds 60] [--planner paper,predictive]
                                     [--kinematics unicycle,holonomic] [--humans 20]
                                     [--rate 20] [--json out/ros_latency.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys

from probavoid.ros.demo import free_port, run_demo


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--planner", default="paper,predictive", help="comma-separated")
    ap.add_argument("--humans", type=int, default=20)
    ap.add_argument("--rate", type=float, default=20.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--kinematics", default="unicycle,holonomic", help="comma-separated")
    ap.add_argument("--json", default=None, help="write every run's summary here")
    args = ap.parse_args(argv)

    rows = {}
    print(f"{os.cpu_count()} cores, {platform.processor() or platform.machine()}, "
          f"Python {platform.python_version()}; {args.humans} people at {args.rate:g} Hz, "
          f"{args.seconds:g} s per planner")
    runs = [(p, k) for k in args.kinematics.split(",") for p in args.planner.split(",")]
    for planner, kinematics in runs:
        s = run_demo(seconds=args.seconds, port=free_port(), seed=args.seed,
                     humans=args.humans, rate=args.rate, planner=planner, loop_goals=True,
                     reuse_router=False, kinematics=kinematics)
        s["node"].pop("tokens", None)
        rows[f"{planner} {kinematics}"] = s
        lat, node = s["latency_ms"], s["node"].get("node_latency_ms", {})
        print(f"{planner:>11} {kinematics:>9}: odom->cmd_vel median {lat['median']:.2f} ms, p99 "
              f"{lat['p99']:.2f} ms, max {lat['max']:.2f} ms (node alone: median "
              f"{node.get('median') or float('nan'):.2f}, p99 {node.get('p99') or float('nan'):.2f}"
              f"); {s['odom_sent']} odometry, {s['commands']} commands, late "
              f"{s['late']}, missing {s['missing']}; goals {s['goals_reached']}, contacts "
              f"{s['contacts']}")
    if args.json:
        os.makedirs(os.path.dirname(args.json) or ".", exist_ok=True)
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump({"args": vars(args), "cores": os.cpu_count(), "runs": rows}, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
