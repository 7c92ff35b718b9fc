"""``probavoid ros run CONFIG``: a planner as a ROS 2 node, speaking rmw_zenoh's wire format.

Two layers:

- :class:`Controller` — no network: samples in (key expression, payload, attachment,
  receipt time), commands out. It checks every sample (its type and type hash from the key
  expression, the attachment, the CDR payload, the message's numbers, frames and the goal's
  workspace), drops and counts what fails by kind (:attr:`NodeStats.dropped`, logged once
  per kind), feeds people frames to a :class:`probavoid.Tracker` and asks a
  :class:`probavoid.ControlLoopPlanner` for a command at each odometry message.
- :class:`RosNode` — the Zenoh session: liveliness tokens for the node, its three
  subscriptions and two publishers (so ``ros2 node list`` / ``ros2 topic list`` on the
  robot see it), subscribers, publishers with rmw_zenoh's attachment, one worker thread that
  handles every sample in arrival order and runs the watchdog.

Zero velocity is commanded (each reason counted in :attr:`NodeStats.zero`):

- ``no_goal`` / ``reached``: no goal yet, or within ``goal.tolerance`` of it (until a new
  goal arrives);
- ``stale_people``: no people message within ``timeouts.people`` seconds (receipt time on
  the node's monotonic clock: a robot whose clocks disagree is still stopped);
- ``stale_odom``: no odometry within ``timeouts.odom`` — the watchdog then sends zero at
  ``rates.control_hz`` until odometry returns;
- ``shutdown``: once, on :meth:`RosNode.stop` (SIGINT / SIGTERM for ``probavoid ros run``).

A dropped sample never produces a command. The command is ``(v, 0, omega)`` in
``frames.base`` for a unicycle or differential drive (the model's own command), the
planner's world velocity rotated into the base frame for a holonomic robot.
"""

from __future__ import annotations

import logging
import math
import queue
import threading
import time
from collections import Counter
from collections.abc import Hashable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from probavoid.ros import messages as m
from probavoid.ros import wire
from probavoid.ros.config import NodeConfig

__all__ = ["Command", "Controller", "NodeStats", "RosNode"]

log = logging.getLogger("probavoid.ros")

#: Latencies kept for the statistics (the last ones; a 10-minute run at 20 Hz has 12,000).
MAX_LATENCIES = 100_000


@dataclass(frozen=True)
class Command:
    """A velocity command in the base frame: ``v`` forward, ``vy`` left (m/s), ``omega``
    counter-clockwise (rad/s); ``reason`` is ``"plan"`` or why it is zero."""

    v: float
    vy: float
    omega: float
    reason: str = "plan"

    @property
    def is_zero(self) -> bool:
        return self.v == 0.0 and self.vy == 0.0 and self.omega == 0.0


@dataclass
class NodeStats:
    """What the node received, dropped (by kind) and sent."""

    received: Counter[str] = field(default_factory=Counter)
    dropped: Counter[str] = field(default_factory=Counter)
    commands: int = 0
    zero: Counter[str] = field(default_factory=Counter)
    goals: int = 0
    reached: int = 0
    markers: int = 0
    #: Seconds from a sample's receipt to its command's publication.
    latencies: list[float] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        import gc

        return {
            "received": dict(self.received),
            "dropped": dict(self.dropped),
            "dropped_total": int(sum(self.dropped.values())),
            "commands": self.commands,
            "zero_commands": dict(self.zero),
            "goals": self.goals,
            "goals_reached": self.reached,
            "markers": self.markers,
            "node_latency_ms": latency_summary(self.latencies),
            # the process's garbage collector: objects frozen out of its scans (RosNode.start),
            # full collections so far
            "gc_frozen": gc.get_freeze_count(),
            "gc_full_collections": int(gc.get_stats()[2]["collections"]),
        }


def latency_summary(seconds: list[float]) -> dict[str, Any]:
    """``n``, ``median``, ``p99`` and ``max`` of latencies given in seconds, in ms (``None``
    for none)."""
    lat = np.array(seconds) * 1e3
    some = bool(lat.size)
    return {
        "n": int(lat.size),
        "median": float(np.median(lat)) if some else None,
        "p99": float(np.percentile(lat, 99)) if some else None,
        "max": float(lat.max()) if some else None,
    }


class Controller:
    """The node without its network: :meth:`handle` a sample, :meth:`watchdog` on a timer.

    ``now`` arguments are seconds on a monotonic clock (receipt times).
    """

    def __init__(self, config: NodeConfig) -> None:
        import probavoid as pa

        self.config = config
        self.stats = NodeStats()
        c = config
        self.model = c.robot_model()
        self.tracker = pa.Tracker(dt=c.planner.dt, noise=c.people.noise)
        self.planner = pa.ControlLoopPlanner(
            c.planner.name, dt=c.planner.dt, speed=c.robot.speed, robot_radius=c.robot.radius,
            obstacle_radius=c.people.radius, robot_model=self.model,
            position_noise=c.people.noise, **c.planner.params,
        )
        self.people_type = c.people_type()
        t = c.topics
        #: channel -> (topic, ROS type)
        self.inputs = {"odom": (t.odom, m.ODOMETRY_TYPE), "people": (t.people, self.people_type),
                       "goal": (t.goal, m.GOAL_TYPE)}
        self._hashes = {name: m.type_hash(typ) for name, (_, typ) in self.inputs.items()}
        self._dds = {name: wire.dds_type_name(typ) for name, (_, typ) in self.inputs.items()}
        self.goal: np.ndarray | None = None
        self.reached = False
        self.odom: m.Odometry | None = None
        self.odom_rx: float | None = None
        self.people_rx: float | None = None
        self._logged: set[str] = set()

    def warm_up(self) -> None:
        """Pass a message of each type the node reads or writes through its codec
        (:func:`probavoid.ros.messages.warm_up`), plan on made-up crowds of 0, 1 and 3
        people, then forget them: a planner's compiled code is compiled, or loaded, on its
        first calls of each kind. The
        predictive planner hands off to the sampled one in some situations (measured: its
        first hand-off, on tracks not seen for 0.45 s, stalled the node 0.75 s mid-run,
        importing the sampled futures' compiled code), so that one is warmed up too."""
        import probavoid as pa

        c = self.config
        t = c.topics
        m.warm_up(*(typename for _, typename in self.inputs.values()),
                  m.TWIST_STAMPED_TYPE if t.cmd_vel_stamped else m.TWIST_TYPE,
                  *((m.MARKER_ARRAY_TYPE,) if t.regions is not None else ()))  # fmt: skip
        dt = c.planner.dt
        loops = [self.planner]
        if c.planner.name == "predictive":
            loops.append(pa.ControlLoopPlanner(
                "sampled", dt=dt, speed=c.robot.speed, robot_radius=c.robot.radius,
                obstacle_radius=c.people.radius, robot_model=self.model,
                position_noise=c.people.noise))
        state = np.zeros(2 if self.model is None else 3)
        for loop in loops:
            for n in (0, 1, 3):
                tr = pa.Tracker(dt=dt)
                for i in range(4):
                    frame: dict[Hashable, Any] = {j: (1.0 + j, 0.3 * i - j) for j in range(n)}
                    tr.update(i * dt, frame)
                assert tr.time is not None
                for late in (0.0, 0.0, 0.2, 0.45):  # fresh, then a silent people tracker
                    loop.plan(state, np.array([5.0, 0.0]), tr, tr.time + late)
                hist = tr.histories()
                if hist:
                    loop.planner.planning_regions(hist, dt)
                loop.reset()

    # --- input -----------------------------------------------------------------------------

    def drop(self, kind: str, text: str) -> None:
        self.stats.dropped[kind] += 1
        if kind not in self._logged:
            self._logged.add(kind)
            log.warning("dropped a sample (%s): %s (logged once per kind)", kind, text)

    def handle(self, channel: str, key: str, payload: bytes, attachment: bytes | None,
               now: float) -> Command | None:
        """One sample on input ``channel`` (``"odom"``, ``"people"``, ``"goal"``) with key
        expression ``key``. Returns the command to publish (at odometry), else ``None``."""
        self.stats.received[channel] += 1
        topic, typename = self.inputs[channel]
        parts = wire.split_topic_keyexpr(key, self.config.node.domain_id, topic)
        if parts is None:
            self.drop("key", f"{channel}: unexpected key expression {key[:80]!r}")
            return None
        dds, hsh = parts
        if dds != self._dds[channel]:
            self.drop("type", f"{topic}: type {dds[:60]!r}, expected {self._dds[channel]}")
            return None
        if hsh != self._hashes[channel]:
            self.drop("type_hash", f"{topic}: type hash {hsh[:80]!r} is not {typename}'s")
            return None
        try:
            wire.Attachment.decode(attachment)
        except wire.BadAttachment as exc:
            self.drop("attachment", f"{topic}: {exc}")
            return None
        try:
            if channel == "people":  # read in place (the common layout), else by rosbags
                self._on_people(m.decode_people(payload, typename), now)
                return None
            msg = m.decode(payload, typename)
            if channel == "odom":
                return self._on_odom(m.read_odometry(msg), now)
            self._on_goal(m.read_goal(msg))
        except m.BadMessage as exc:
            self.drop(exc.kind, str(exc))
        return None

    def _frame_ok(self, frame: str, what: str) -> bool:
        if frame != self.config.frames.world:
            self.drop("frame", f"{what}: frame {frame[:40]!r}, expected "
                               f"{self.config.frames.world!r}")
            return False
        return True

    def _on_people(self, people: m.People, now: float) -> None:
        if not self._frame_ok(people.frame_id, "people"):
            return
        before = self.tracker.stats.frames
        frame: dict[Hashable, Any] = dict(zip(people.ids, people.positions, strict=True))
        self.tracker.update(people.t, frame)
        if self.tracker.stats.frames == before:  # out of order, repeated or bad time
            self.drop("people_time", f"people: frame at t = {people.t} not taken by the tracker")
            return
        self.people_rx = now

    def _on_goal(self, goal: tuple[float, float, str]) -> None:
        x, y, frame = goal
        if not self._frame_ok(frame, "goal"):
            return
        ws = self.config.goal.workspace
        if not (ws.x[0] <= x <= ws.x[1] and ws.y[0] <= y <= ws.y[1]):
            self.drop("out_of_workspace", f"goal ({x:.3g}, {y:.3g}) outside the workspace")
            return
        g = np.array([x, y])
        if self.goal is not None and np.array_equal(g, self.goal):
            return  # the same goal again (a goal re-sent until it is heard)
        self.goal = g
        self.reached = False
        self.stats.goals += 1

    def _on_odom(self, odom: m.Odometry, now: float) -> Command | None:
        if not self._frame_ok(odom.frame_id, "odometry"):
            return None
        self.odom, self.odom_rx = odom, now
        return self.command(now)

    # --- output ----------------------------------------------------------------------------

    def _zero(self, reason: str) -> Command:
        self.stats.zero[reason] += 1
        return Command(0.0, 0.0, 0.0, reason)

    def command(self, now: float) -> Command:
        """The command now: the planner's, or zero with the reason (the module docstring)."""
        odom = self.odom
        to = self.config.timeouts
        if odom is None or self.odom_rx is None or now - self.odom_rx > to.odom:
            return self._zero("stale_odom")
        if self.people_rx is None or now - self.people_rx > to.people:
            return self._zero("stale_people")
        if self.goal is None:
            return self._zero("no_goal")
        if self.reached or math.hypot(self.goal[0] - odom.x, self.goal[1] - odom.y) <= \
                self.config.goal.tolerance:
            if not self.reached:
                self.reached = True
                self.stats.reached += 1
            return self._zero("reached")
        t = odom.t if self.tracker.time is None else max(odom.t, self.tracker.time)
        c, s = math.cos(odom.yaw), math.sin(odom.yaw)
        if self.model is None:
            vel = np.array([c * odom.v - s * odom.vy, s * odom.v + c * odom.vy])
            u = self.planner.plan(np.array([odom.x, odom.y, *vel]), self.goal, self.tracker, t)
            cmd = Command(float(c * u[0] + s * u[1]), float(-s * u[0] + c * u[1]), 0.0)
        else:
            state = np.array([odom.x, odom.y, odom.yaw, odom.v, odom.omega])
            u = self.planner.plan(state, self.goal, self.tracker, t)
            cmd = Command(float(u[0]), 0.0, float(u[1]))
        if not all(math.isfinite(v) for v in (cmd.v, cmd.vy, cmd.omega)):
            return self._zero("non_finite_plan")  # never sent; not seen in the soak run
        return cmd

    def watchdog(self, now: float) -> Command | None:
        """Zero while odometry that was once there has gone stale; else ``None`` (commands
        follow odometry)."""
        if self.odom_rx is not None and now - self.odom_rx > self.config.timeouts.odom:
            return self._zero("stale_odom")
        return None

    def regions(self) -> tuple[np.ndarray, np.ndarray, float] | None:
        """``(means (N, 2), covs (N, 2, 2), k)`` the planner plans with now, or ``None``."""
        hist = self.tracker.histories()
        if not hist:
            return None
        reg = self.planner.planner.planning_regions(hist, self.config.planner.dt)
        if reg is None:
            return None
        return np.asarray(reg.means), np.asarray(reg.covs), float(reg.k)


# --- the Zenoh node ------------------------------------------------------------------------


class _Publisher:
    """A Zenoh publisher that attaches rmw_zenoh's attachment to every sample."""

    def __init__(self, session: Any, key: str, token: str) -> None:
        self.key = key
        self.gid = wire.gid(token)
        self._pub = session.declare_publisher(key)
        self._seq = 0

    def put(self, payload: bytes) -> None:
        self._seq += 1
        att = wire.Attachment(self._seq, time.time_ns(), self.gid).encode()
        self._pub.put(payload, attachment=att)

    def undeclare(self) -> None:
        self._pub.undeclare()


class RosNode:
    """The node on a Zenoh session: :meth:`start`, then :meth:`stop` (sends zero once)."""

    def __init__(self, config: NodeConfig) -> None:
        self.config = config
        self.controller = Controller(config)
        self.tokens: list[str] = []
        self._queue: queue.Queue[tuple[str, str, bytes, bytes | None, float] | None] = \
            queue.Queue()
        self._session: Any = None
        self._decls: list[Any] = []
        self._thread: threading.Thread | None = None
        self._stopped = threading.Event()
        self._last_markers = -math.inf

    @property
    def stats(self) -> NodeStats:
        return self.controller.stats

    def start(self, *, freeze_gc: bool = False) -> None:
        """Warm the planner up, open the session, declare the node (its liveliness tokens
        last). ``freeze_gc``: then collect the garbage once and freeze every object alive
        into the collector's permanent generation (:func:`gc.freeze`), process-wide — what
        :func:`run` does. A full collection of the warmed-up node took 71–80 ms (131,000
        objects), long enough to make a command late; after the freeze one takes ~0 ms."""
        import zenoh

        c = self.config
        self.controller.warm_up()
        if freeze_gc:
            import gc

            gc.collect()
            gc.freeze()
        z = c.zenoh
        self._session = zenoh.open(wire.session_config(z.connect, z.listen, mode=z.mode,
                                                       tls=z.tls or None))
        s = self._session
        zid = str(s.info.zid())
        dom, name, ns = c.node.domain_id, c.node.name, c.node.namespace
        qos = wire.QoS()
        self.tokens.append(wire.node_token(dom, zid, 0, name, ns))
        entity = 0

        def token(kind: str, topic: str, typename: str) -> str:
            nonlocal entity
            entity += 1
            tok = wire.endpoint_token(kind, dom, zid, 0, entity, name, topic, typename,
                                      m.type_hash(typename), qos, ns)
            self.tokens.append(tok)
            return tok

        t = c.topics
        cmd_type = m.TWIST_STAMPED_TYPE if t.cmd_vel_stamped else m.TWIST_TYPE
        self._cmd_type = cmd_type
        tok = token("MP", t.cmd_vel, cmd_type)
        self._cmd = _Publisher(s, wire.topic_keyexpr(dom, t.cmd_vel, cmd_type,
                                                     m.type_hash(cmd_type)), tok)
        self._markers: _Publisher | None = None
        if t.regions is not None:
            tok = token("MP", t.regions, m.MARKER_ARRAY_TYPE)
            self._markers = _Publisher(s, wire.topic_keyexpr(
                dom, t.regions, m.MARKER_ARRAY_TYPE, m.type_hash(m.MARKER_ARRAY_TYPE)), tok)
        for channel, (topic, typename) in self.controller.inputs.items():
            token("MS", topic, typename)
            self._decls.append(s.declare_subscriber(
                wire.topic_keyexpr_any_type(dom, topic), self._callback(channel)))
        self._thread = threading.Thread(target=self._run, name="probavoid-ros", daemon=True)
        self._thread.start()
        for tk in self.tokens:  # last: the graph shows the node once it listens
            self._decls.append(s.liveliness().declare_token(tk))

    def _callback(self, channel: str) -> Any:
        q = self._queue

        def on_sample(sample: Any) -> None:
            now = time.monotonic()
            att = sample.attachment
            q.put((channel, str(sample.key_expr), sample.payload.to_bytes(),
                   None if att is None else att.to_bytes(), now))

        return on_sample

    def _publish(self, cmd: Command, received: float | None) -> None:
        if self._cmd_type == m.TWIST_STAMPED_TYPE:
            msg = m.twist_stamped_msg(time.time(), cmd.v, cmd.omega, cmd.vy,
                                      frame_id=self.config.frames.base)
        else:
            msg = m.twist_msg(cmd.v, cmd.omega, cmd.vy)
        self._cmd.put(m.encode(msg, self._cmd_type))
        st = self.stats
        st.commands += 1
        if received is not None:
            st.latencies.append(time.monotonic() - received)
            if len(st.latencies) > MAX_LATENCIES:
                del st.latencies[: len(st.latencies) - MAX_LATENCIES]

    def _maybe_markers(self) -> None:
        if self._markers is None:
            return
        now = time.monotonic()
        if now - self._last_markers < 1.0 / self.config.rates.regions_hz:
            return
        self._last_markers = now
        reg = self.controller.regions()
        if reg is None:
            return
        means, covs, k = reg
        msg = m.region_markers_msg(time.time(), means, covs, k,
                                   frame_id=self.config.frames.world)
        self._markers.put(m.encode(msg, m.MARKER_ARRAY_TYPE))
        self.stats.markers += 1

    def _run(self) -> None:
        period = 1.0 / self.config.rates.control_hz
        next_tick = time.monotonic() + period
        ctl = self.controller
        while True:
            try:
                item = self._queue.get(timeout=max(0.0, next_tick - time.monotonic()))
            except queue.Empty:
                item = None
                if self._stopped.is_set():
                    return
            else:
                if item is None:
                    return
            now = time.monotonic()
            if item is not None:
                channel, key, payload, att, rx = item
                try:
                    cmd = ctl.handle(channel, key, payload, att, rx)
                except Exception as exc:  # a bug, not bad input: never a command from it
                    ctl.drop("internal", f"{type(exc).__name__}: {exc}")
                    cmd = None
                if cmd is not None:
                    self._publish(cmd, rx)
                    if cmd.reason == "plan":
                        self._maybe_markers()
            if now >= next_tick:
                next_tick = max(next_tick + period, now)
                wd = ctl.watchdog(now)
                if wd is not None:
                    self._publish(wd, None)

    def stop(self) -> None:
        """Stop handling samples, send zero once, leave the graph, close the session."""
        if self._session is None:
            return
        self._stopped.set()
        self._queue.put(None)
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        try:
            self._publish(self.controller._zero("shutdown"), None)
        finally:
            for d in reversed(self._decls):
                try:
                    d.undeclare()
                except Exception:  # already gone with a closing session
                    pass
            self._cmd.undeclare()
            if self._markers is not None:
                self._markers.undeclare()
            self._session.close()
            self._session = None


def run(config: NodeConfig, *, seconds: float | None = None,
        stats_path: str | None = None) -> NodeStats:
    """Run the node until SIGINT / SIGTERM (or ``seconds``), then stop it (zero command);
    write the statistics as JSON to ``stats_path`` if given."""
    import json
    import signal

    stop = threading.Event()

    def on_signal(signum: int, frame: Any) -> None:
        stop.set()

    old = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    node = RosNode(config)
    try:
        node.start(freeze_gc=True)
        stop.wait(timeout=seconds)
    finally:
        node.stop()
        for sig, handler in old.items():
            signal.signal(sig, handler)
    if stats_path:
        with open(stats_path, "w", encoding="utf-8") as f:
            json.dump({**node.stats.as_dict(), "tokens": node.tokens}, f, indent=2)
    return node.stats
