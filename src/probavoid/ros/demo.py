"""``probavoid ros demo``: the node driving a simulated robot through a crowd, over Zenoh on
localhost, in rmw_zenoh's wire format.

Processes (all on ``127.0.0.1``):

- a Zenoh router on ``tcp/127.0.0.1:<port>`` (7447 by default, where ``rmw_zenohd``
  listens; if something already accepts connections there it is used instead — a real
  ``rmw_zenohd``, say);
- the node (``probavoid ros run``'s code, :func:`probavoid.ros.node.run`) in its own process;
- this process: the simulated robot (:class:`SimRobot`) — a crowd-suite episode (SPEC §2.2,
  circle crossing, ``seed``) whose humans are published as ``TrackedPersons`` and whose
  robot, a unicycle with the suite's limits (1 m/s, 60°/s) — or, with ``kinematics=
  "holonomic"``, the suite's own holonomic robot (1 m/s, its heading the direction it last
  moved in; ``cmd_vel``'s ``linear.x, linear.y`` in ``base_link``) — publishes ``/odom`` at
  ``rate`` Hz and integrates the last ``/cmd_vel`` it received over each period (the model's
  exact path); and, with ``garbage``, a third Zenoh session (:class:`GarbagePublisher`) that puts
  undecodable bytes, NaN poses, wrong types, goals outside the workspace and samples
  without attachment on the people and goal topics.

The robot's latency figure is what the robot sees: from publishing an odometry message to
receiving the command that answers it: the node answers every odometry message with one
command, in order (one worker, reliable transport), so the k-th command answers the k-th
odometry message. A command later than one period is *late*; an odometry message without
an answer when the run ends (0.2 s after the last) is *missing*.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter, deque
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from probavoid.ros import messages as m
from probavoid.ros import wire

__all__ = ["GarbagePublisher", "SimRobot", "free_port", "router_process", "run_demo"]

DOMAIN = 0


def free_port() -> int:
    """A TCP port free on 127.0.0.1 now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def port_open(port: int, host: str = "127.0.0.1") -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.settimeout(0.2)
        return s.connect_ex((host, port)) == 0


@contextlib.contextmanager
def router_process(port: int, *, reuse: bool = True) -> Iterator[str]:
    """A Zenoh router listening on ``tcp/127.0.0.1:port`` for the block (``"existing"`` if
    ``reuse`` and one already listens there, else ``"started"``); stopped after."""
    if reuse and port_open(port):
        yield "existing"
        return
    proc = subprocess.Popen([sys.executable, "-m", "probavoid.ros.demo", "router", str(port)],
                            stdin=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 15.0
        while not port_open(port):
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"the Zenoh router on port {port} did not start")
            time.sleep(0.05)
        yield "started"
    finally:
        _stop(proc)


def _stop(proc: subprocess.Popen[Any], timeout: float = 10.0) -> int | None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5.0)
    return proc.returncode


def _serve_router(port: int) -> None:
    import zenoh

    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    session = zenoh.open(wire.session_config([], [f"tcp/127.0.0.1:{port}"], mode="router"))
    try:
        stop.wait()
    finally:
        session.close()


class _Pub:
    """A publisher of one topic with rmw_zenoh's key expression and attachment."""

    def __init__(self, session: Any, topic: str, typename: str, name: str) -> None:
        self.typename = typename
        self.key = wire.topic_keyexpr(DOMAIN, topic, typename, m.type_hash(typename))
        self.gid = wire.gid(f"{name}{self.key}")
        self._pub = session.declare_publisher(self.key)
        self._seq = 0

    def put(self, msg: Any = None, *, raw: bytes | None = None, attach: bool = True) -> None:
        self._seq += 1
        payload = raw if raw is not None else m.encode(msg, self.typename)
        att = wire.Attachment(self._seq, time.time_ns(), self.gid).encode() if attach else None
        self._pub.put(payload, attachment=att)


@dataclass
class SimResult:
    reached_goal: bool = False
    collided: bool = False
    contacts: int = 0
    min_clearance: float = math.inf
    time_to_goal_s: float | None = None
    goals_reached: int = 0
    odom_sent: int = 0
    commands: int = 0
    latencies: list[float] = field(default_factory=list)
    late: int = 0
    missing: int = 0
    bad_commands: Counter[str] = field(default_factory=Counter)
    #: (receipt time since the start, v, omega) of every command
    log: list[tuple[float, float, float]] = field(default_factory=list)
    final_speed: float = 0.0

    def summary(self, period: float) -> dict[str, Any]:
        from probavoid.ros.node import latency_summary

        return {
            "reached_goal": self.reached_goal,
            "collided": self.collided,
            "contacts": self.contacts,
            "min_clearance": self.min_clearance,
            "time_to_goal_s": self.time_to_goal_s,
            "goals_reached": self.goals_reached,
            "odom_sent": self.odom_sent,
            "commands": self.commands,
            "latency_ms": latency_summary(self.latencies),
            "late": self.late,
            "missing": self.missing,
            "period_ms": 1e3 * period,
            "bad_commands": dict(self.bad_commands),
        }


class SimRobot:
    """The simulated robot of a crowd-suite episode, over Zenoh (the module docstring).

    ``silence_people_after``: seconds after the start when people stop being published (to
    see the node stop the robot); ``loop_goals``: at each goal reached, the next goal is the
    start again (back and forth, for long runs); ``humans``: people in the crowd.
    """

    def __init__(self, connect: str, *, seed: int = 0, humans: int = 5, rate: float = 20.0,
                 seconds: float = 30.0, tolerance: float = 0.2,
                 silence_people_after: float | None = None, loop_goals: bool = False,
                 linger: float = 1.0, cmd_stamped: bool = False,
                 kinematics: str = "unicycle") -> None:
        from probavoid.bench import robot_model_for
        from probavoid.scenarios.crowd import CROWD_DT, ROBOT_GOAL, ROBOT_START, crowd_tracks

        self.connect = connect
        self.rate = rate
        self.period = 1.0 / rate
        self.seconds = seconds
        self.tolerance = tolerance
        self.silence_people_after = silence_people_after
        self.loop_goals = loop_goals
        self.linger = linger
        self.cmd_type = m.TWIST_STAMPED_TYPE if cmd_stamped else m.TWIST_TYPE
        self.crowd_dt = CROWD_DT
        self.crowd = crowd_tracks(seed, humans, int(math.ceil(seconds / CROWD_DT)) + 2)
        if kinematics not in ("unicycle", "holonomic"):
            raise ValueError(f"kinematics: 'unicycle' or 'holonomic', got {kinematics!r}")
        self.kinematics = kinematics
        if kinematics == "holonomic":  # the suite's robot: no model, so the paper's own
            from probavoid.robot import make_robot_model

            self.model = make_robot_model("holonomic", v_max=1.0)
        else:
            self.model = robot_model_for(kinematics, None, 1.0, "crowd")
        self.start = np.array(ROBOT_START, dtype=float)
        self.goal = np.array(ROBOT_GOAL, dtype=float)
        self.robot_radius = 0.3
        self.result = SimResult()
        self._cmd = np.zeros(3)  # v (or vx in base_link), vy in base_link, omega
        self._lock = threading.Lock()
        self._pending: deque[float] = deque()

    def humans_at(self, t: float) -> np.ndarray:
        """(N, 2) the humans at ``t`` seconds, linear between the crowd's samples."""
        c = self.crowd
        i = min(int(t // self.crowd_dt), c.n_samples - 2)
        f = min((t - i * self.crowd_dt) / self.crowd_dt, 1.0)
        return np.asarray((1.0 - f) * c.positions[i] + f * c.positions[i + 1])

    def _on_cmd(self, sample: Any) -> None:
        rx = time.perf_counter()
        res = self.result
        try:
            att = sample.attachment
            wire.Attachment.decode(None if att is None else att.to_bytes())
            v, vy, w = m.read_twist(m.decode(sample.payload.to_bytes(), self.cmd_type),
                                    self.cmd_type)
        except (wire.BadAttachment, m.BadMessage) as exc:
            with self._lock:
                res.bad_commands[type(exc).__name__] += 1
            return
        with self._lock:
            self._cmd = np.array([v, vy, w])
            res.commands += 1
            res.log.append((rx - self._t0, v, w))
            if self._pending:  # the node answers each odometry message once, in order
                lat = rx - self._pending.popleft()
                res.latencies.append(lat)
                res.late += lat > self.period

    def wait_for_node(self, session: Any, timeout: float = 30.0) -> None:
        """Until the node's subscription to the goal is in the graph (its liveliness token)."""
        goal_dds = wire.dds_type_name(m.GOAL_TYPE)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for reply in session.liveliness().get(f"{wire.ADMIN_SPACE}/{DOMAIN}/**",
                                                  timeout=1.0):
                ok = getattr(reply, "ok", None)
                key = str(ok.key_expr) if ok is not None else ""
                if "/MS/" in key and f"/%goal_pose/{goal_dds}/" in key:
                    return
            time.sleep(0.1)
        raise TimeoutError("the node did not appear in the ROS graph")

    def run(self, on_ready: Any = None) -> SimResult:
        """Wait for the node, call ``on_ready()`` (if given), run the episode."""
        import zenoh

        session = zenoh.open(wire.session_config([self.connect], ["tcp/127.0.0.1:0"]))
        try:
            odom_pub = _Pub(session, "/odom", m.ODOMETRY_TYPE, "sim")
            people_pub = _Pub(session, "/tracked_persons", m.TRACKED_PERSONS_TYPE, "sim")
            goal_pub = _Pub(session, "/goal_pose", m.GOAL_TYPE, "sim")
            cmd_key = wire.topic_keyexpr(DOMAIN, "/cmd_vel", self.cmd_type,
                                         m.type_hash(self.cmd_type))
            self._t0 = time.perf_counter()
            sub = session.declare_subscriber(cmd_key, self._on_cmd)
            self.wait_for_node(session)
            if on_ready is not None:
                on_ready()
            self._loop(odom_pub, people_pub, goal_pub)
            time.sleep(0.2)  # the last answers
            sub.undeclare()
            with self._lock:
                self.result.missing += len(self._pending)
                self._pending.clear()
                self.result.final_speed = float(abs(self._cmd[0]))
        finally:
            session.close()
        return self.result

    def _loop(self, odom_pub: _Pub, people_pub: _Pub, goal_pub: _Pub) -> None:
        res = self.result
        model = self.model
        x0, goal = self.start.copy(), self.goal.copy()
        heading = math.atan2(goal[1] - x0[1], goal[0] - x0[0])
        state = np.array([x0[0], x0[1], heading, 0.0, 0.0])
        radius = float(self.crowd.radius.max())
        ids = list(range(self.crowd.n_obstacles))
        t0 = time.perf_counter()
        self._t0 = t0
        last_goal = -math.inf
        stop_at = self.seconds
        in_contact = was_at_goal = False
        k = 0
        while True:
            t = k * self.period
            if t > stop_at:
                break
            delay = t0 + t - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            if k > 0:
                with self._lock:
                    v, vy, w = self._cmd
                if self.kinematics == "holonomic":  # base_link -> odom, at the heading
                    c, sn = math.cos(state[2]), math.sin(state[2])
                    u = np.array([c * v - sn * vy, sn * v + c * vy])
                else:
                    u = np.array([v, w])
                state = np.asarray(model.step(state, u, self.period), dtype=float)
            humans = self.humans_at(t)
            d = np.linalg.norm(humans - state[:2], axis=1) - self.robot_radius - radius
            clear = float(d.min()) if d.size else math.inf
            res.min_clearance = min(res.min_clearance, clear)
            if clear < 0 and not in_contact:
                res.contacts += 1
                res.collided = True
            in_contact = clear < 0
            at_goal = float(np.linalg.norm(goal - state[:2])) <= self.tolerance + 1e-6
            if at_goal and not was_at_goal:
                res.goals_reached += 1
                if not res.reached_goal:
                    res.reached_goal = True
                    res.time_to_goal_s = t
                if self.loop_goals:
                    goal = self.start if np.array_equal(goal, self.goal) else self.goal
                    last_goal = -math.inf
                elif stop_at == self.seconds:
                    stop_at = min(self.seconds, t + self.linger)
            was_at_goal = at_goal
            if t - last_goal >= 1.0:  # re-sent until heard; the node ignores a repeat
                goal_pub.put(m.pose_stamped_msg(t, float(goal[0]), float(goal[1])))
                last_goal = t
            if self.silence_people_after is None or t < self.silence_people_after:
                vel = (self.humans_at(t + 0.05) - humans) / 0.05
                people_pub.put(m.tracked_persons_msg(t, ids, humans, vel))
            odom = m.odometry_msg(t, float(state[0]), float(state[1]), float(state[2]),
                                  float(state[3]), float(state[4]))
            payload = m.encode(odom, m.ODOMETRY_TYPE)
            with self._lock:
                self._pending.append(time.perf_counter())
                res.odom_sent += 1
            odom_pub.put(raw=payload)
            k += 1


class GarbagePublisher:
    """A third Zenoh session that puts bad samples on the people and goal topics every
    ``period`` seconds, one kind after another; :attr:`sent` counts them by the kind the
    node should count them under."""

    def __init__(self, connect: str, *, period: float = 0.1, seed: int = 0) -> None:
        self.connect = connect
        self.period = period
        self.rng = np.random.default_rng(seed)
        self.sent: Counter[str] = Counter()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.started = False

    def start(self) -> None:
        import zenoh

        self._session = zenoh.open(wire.session_config([self.connect], ["tcp/127.0.0.1:0"]))
        self.started = True
        s = self._session
        self._people = _Pub(s, "/tracked_persons", m.TRACKED_PERSONS_TYPE, "garbage")
        self._goal = _Pub(s, "/goal_pose", m.GOAL_TYPE, "garbage")
        self._wrong = _Pub(s, "/tracked_persons", m.TWIST_TYPE, "garbage")
        hash_key = self._goal.key.rsplit("/", 1)[0] + "/RIHS01_" + "0" * 64
        self._bad_hash = s.declare_publisher(hash_key)
        self._thread = threading.Thread(target=self._run, name="garbage", daemon=True)
        self._thread.start()

    def _one(self, i: int) -> None:
        rng = self.rng
        nan = float("nan")
        kind = i % 7
        if kind == 0:
            self._people.put(raw=rng.bytes(int(rng.integers(0, 200))))
            self.sent["decode"] += 1
        elif kind == 1:
            self._goal.put(raw=b"\x00\x01\x00\x00" + rng.bytes(int(rng.integers(0, 60))))
            self.sent["decode"] += 1
        elif kind == 2:
            self._goal.put(m.pose_stamped_msg(0.0, nan, 1.0))
            self.sent["non_finite"] += 1
        elif kind == 3:
            self._people.put(m.tracked_persons_msg(0.0, [7], [[nan, float("inf")]]))
            self.sent["non_finite"] += 1
        elif kind == 4:
            self._goal.put(m.pose_stamped_msg(0.0, 1e6, -3.0))
            self.sent["out_of_workspace"] += 1
        elif kind == 5:
            self._wrong.put(m.twist_msg(5.0, 1.0))
            self.sent["type"] += 1
        else:
            if i % 2:
                self._people.put(m.tracked_persons_msg(0.0, [1], [[0.0, 0.0]]), attach=False)
                self.sent["attachment"] += 1
            else:
                att = wire.Attachment(i, time.time_ns(), bytes(16)).encode()
                self._bad_hash.put(m.encode(m.pose_stamped_msg(0.0, 1.0, 1.0), m.GOAL_TYPE),
                                   attachment=att)
                self.sent["type_hash"] += 1

    def _run(self) -> None:
        i = 0
        while not self._stop.wait(self.period):
            self._one(i)
            i += 1

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        self._session.close()


def demo_config(port: int, *, planner: str = "predictive", people_timeout: float = 0.5,
                stamped: bool = False, regions: bool = True,
                kinematics: str = "unicycle") -> dict[str, Any]:
    """The node's configuration for the demo (as YAML data): the simulated robot's topics,
    its model (a unicycle with the crowd suite's limits, or the suite's holonomic robot),
    a 10 m workspace."""
    return {
        "zenoh": {"connect": [f"tcp/127.0.0.1:{port}"]},
        "topics": {"cmd_vel_stamped": stamped, "regions": "/prediction_regions" if regions
                   else None},
        "timeouts": {"people": people_timeout},
        "goal": {"tolerance": 0.2, "workspace": {"x": [-10, 10], "y": [-10, 10]}},
        "planner": {"name": planner, "dt": 0.25},
        "robot": {"kinematics": kinematics, "speed": 1.0, "radius": 0.3},
    }


def node_process(config: dict[str, Any], workdir: str) -> tuple[subprocess.Popen[Any], str]:
    """The node in its own process, on ``config``; its statistics go to the returned path."""
    import yaml

    cfg_path = os.path.join(workdir, "node.yaml")
    stats_path = os.path.join(workdir, "node_stats.json")
    with open(cfg_path, "w", encoding="utf-8") as f:
        yaml.safe_dump(config, f)
    proc = subprocess.Popen([sys.executable, "-m", "probavoid.ros.demo", "node", cfg_path,
                             stats_path], stdin=subprocess.DEVNULL)
    return proc, stats_path


def run_demo(*, seconds: float = 30.0, port: int = 7447, seed: int = 0, humans: int = 5,
             rate: float = 20.0, garbage: bool = False, planner: str = "predictive",
             silence_people_after: float | None = None, loop_goals: bool = False,
             reuse_router: bool = True, stamped: bool = False,
             keep_log: bool = False, kinematics: str = "unicycle") -> dict[str, Any]:
    """The demo (the module docstring): router, node process, simulated robot; returns the
    summary (what :func:`probavoid.cli` prints with ``--json``; with ``keep_log`` also
    ``"command_log"``: ``[t, v, omega]`` of every command the robot received, ``t`` in
    seconds since its first odometry)."""
    with tempfile.TemporaryDirectory(prefix="probavoid-ros-") as work, \
            router_process(port, reuse=reuse_router) as router:
        connect = f"tcp/127.0.0.1:{port}"
        proc, stats_path = node_process(demo_config(port, planner=planner, stamped=stamped,
                                                    kinematics=kinematics),
                                        work)
        junk = GarbagePublisher(connect) if garbage else None
        try:
            sim = SimRobot(connect, seed=seed, humans=humans, rate=rate, seconds=seconds,
                           silence_people_after=silence_people_after, loop_goals=loop_goals,
                           cmd_stamped=stamped, kinematics=kinematics)
            result = sim.run(junk.start if junk is not None else None) \
                if proc.poll() is None else SimResult()
        finally:
            if junk is not None and junk.started:
                junk.stop()
            code = _stop(proc)
        node: dict[str, Any] = {}
        if os.path.exists(stats_path):
            with open(stats_path, encoding="utf-8") as f:
                node = json.load(f)
        summary = result.summary(sim.period)
        summary.update({
            "seconds": seconds, "seed": seed, "humans": humans, "rate_hz": rate,
            "planner": planner, "kinematics": kinematics,
            "router": f"{router} tcp/127.0.0.1:{port}",
            "node_exit_code": code,
            "garbage_sent": dict(junk.sent) if junk is not None else {},
            "node_dropped": node.get("dropped", {}),
            "node": node,
        })
        if keep_log:
            summary["command_log"] = [list(r) for r in result.log]
        return summary


def _main(argv: list[str]) -> int:
    """``python -m probavoid.ros.demo router PORT`` | ``node CONFIG STATS_JSON``: the demo's
    child processes."""
    if len(argv) == 2 and argv[0] == "router":
        _serve_router(int(argv[1]))
        return 0
    if len(argv) == 3 and argv[0] == "node":
        import logging

        from probavoid.ros.config import load_config
        from probavoid.ros.node import run

        logging.basicConfig(level=logging.WARNING, format="probavoid ros: %(message)s")
        run(load_config(argv[1]), stats_path=argv[2])
        return 0
    sys.stderr.write("usage: python -m probavoid.ros.demo router PORT | node CONFIG STATS\n")
    return 2


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
