"""Listen to a ROS 2 topic over Zenoh the way an rmw_zenoh node would, without ROS: connect
to a router, subscribe to a key expression, check each sample's rmw_zenoh attachment and
decode its CDR payload with rosbags.

    python examples/ros_listen.py --seconds 30   # **/cmd_vel/** via tcp/127.0.0.1:7447
    python examples/ros_listen.py --key '**/cmd_vel/**' --type geometry_msgs/msg/Twist --json

Run it beside ``probavoid ros demo`` (or a real robot's ``rmw_zenohd``) to see what the node
publishes: the key expressions, the attachments' sequence numbers and publisher ids, and the
decoded messages.
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time
from collections import Counter

import zenoh
from rosbags.typesys import Stores, get_typestore


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--connect", default="tcp/127.0.0.1:7447")
    ap.add_argument("--key", default="**/cmd_vel/**")
    ap.add_argument("--type", default="geometry_msgs/msg/Twist")
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)

    store = get_typestore(Stores.ROS2_JAZZY)
    lock = threading.Lock()
    keys: Counter[str] = Counter()
    bad: Counter[str] = Counter()
    seqs: list[int] = []
    gids: set[str] = set()
    last: dict[str, float] = {}

    def on_sample(sample: zenoh.Sample) -> None:
        att = sample.attachment
        raw = b"" if att is None else att.to_bytes()
        with lock:
            keys[str(sample.key_expr)] += 1
            # rmw_zenoh: int64 sequence number, int64 source timestamp (ns), then the
            # 16-byte publisher id as a sequence (a LEB128 length 16, then the bytes)
            if len(raw) != 33 or raw[16] != 16:
                bad["attachment"] += 1
                return
            seqs.append(int.from_bytes(raw[0:8], "little", signed=True))
            gids.add(raw[17:].hex())
            try:
                msg = store.deserialize_cdr(sample.payload.to_bytes(), args.type)
            except Exception:
                bad["decode"] += 1
                return
            if args.type.endswith("TwistStamped"):
                msg = msg.twist
            last.update(v=msg.linear.x, vy=msg.linear.y, omega=msg.angular.z)

    cfg = zenoh.Config()
    cfg.insert_json5("mode", '"peer"')
    cfg.insert_json5("connect/endpoints", json.dumps([args.connect]))
    cfg.insert_json5("listen/endpoints", '["tcp/127.0.0.1:0"]')
    cfg.insert_json5("scouting/multicast/enabled", "false")
    with zenoh.open(cfg) as session:
        sub = session.declare_subscriber(args.key, on_sample)
        time.sleep(args.seconds)
        sub.undeclare()
    with lock:
        ordered = all(b == a + 1 for a, b in zip(seqs, seqs[1:], strict=False))
        report = {
            "samples": sum(keys.values()), "keys": dict(keys), "bad": dict(bad),
            "sequence_first_last": [seqs[0], seqs[-1]] if seqs else None,
            "sequence_in_order": ordered, "publisher_ids": sorted(gids), "last": last,
        }
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        for k, v in report.items():
            print(f"{k}: {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
