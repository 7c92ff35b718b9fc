"""Episodes as rosbag2 (MCAP) directories, and replaying a bag through a planner.

:func:`write_episode_bag` writes one simulated episode as a rosbag2 directory
(``metadata.yaml`` + one ``.mcap``), on the topics and types of the ROS node
(:data:`~probavoid.ros.messages.DEFAULT_TOPICS`), every message stamped with the
episode's time (``t = i * dt`` seconds from 0, header stamp and bag time alike):

==========================  ====================================  ============================
topic                       type                                  when
==========================  ====================================  ============================
``/goal_pose``              ``geometry_msgs/msg/PoseStamped``     once, at ``t = 0``
``/odom``                   ``nav_msgs/msg/Odometry``             every sample ``0..steps``
``/tracked_persons``        ``spencer_tracking_msgs/msg/          every sample ``0..steps``:
                            TrackedPersons``                      the people present then
``/prediction_regions``     ``visualization_msgs/msg/MarkerArray``  every sample, for a
                                                                  planner with regions
``/cmd_vel``                ``geometry_msgs/msg/Twist``           every step ``0..steps-1``
==========================  ====================================  ============================

Frames: poses in ``odom``, the twists (odometry's and ``/cmd_vel``) in ``base_link``
(``linear.x`` forward, ``linear.y`` left, ``angular.z`` counter-clockwise). A holonomic
robot does not turn: its heading is 0, so ``base_link`` is parallel to ``odom`` and its
command is the step's velocity ``(Δx / dt, Δy / dt)`` in ``linear.x, linear.y``. A robot
with a motion model has its state's heading, and its command is the ``(v, omega)`` it
applied over the step (CrowdNav's ``(v, r)`` as ``omega = r / dt``). People are the true
positions (any simulated perception fault is not recorded), track id = obstacle index,
velocity the finite difference of the last two samples. Each connection carries its full
message definition (the MCAP schema, ``ros2msg``) and RIHS01 hash, so a reader decodes
the custom ``spencer_tracking_msgs`` from the bag alone (:func:`bag_typestore`).

The episode's constants (``dt``, speed, radii, the robot model and its limits, scenario,
planner, seed) go in ``metadata.yaml``'s ``custom_data`` under ``probavoid.episode`` (a
JSON object, :class:`BagEpisode`): :func:`replay_bag` defaults to them.

:func:`replay_bag` reads a bag's people, odometry and goal (any bag with those types, not
only ours), feeds each people frame to a :class:`~probavoid.tracker.Tracker` and, at each
odometry message, asks a planner (:class:`~probavoid.control.ControlLoopPlanner`) for a
command from the recorded robot state. The robot does not move by these commands (the
recording is what it is): the new bag says what the planner *would* have commanded at
every moment. The new bag holds the inputs copied byte for byte and the planner's
``/cmd_vel`` and ``/prediction_regions``.
"""

from __future__ import annotations

import json
import math
import shutil
import statistics
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from probavoid.ros import messages as M

if TYPE_CHECKING:
    from probavoid.planners.base import Planner
    from probavoid.robot import RobotModel
    from probavoid.sim.batch import EpisodeResult
    from probavoid.sim.scenario import Scenario

__all__ = [
    "EPISODE_KEY",
    "BagEpisode",
    "ReplaySummary",
    "bag_typestore",
    "episode_messages",
    "read_bag",
    "replay_bag",
    "to_ns",
    "write_episode_bag",
]

#: ``custom_data`` key of the episode's constants in ``metadata.yaml``.
EPISODE_KEY = "probavoid.episode"


def to_ns(t: float) -> int:
    """Bag time (integer nanoseconds) of ``t`` seconds."""
    return int(round(t * 1e9))


@dataclass(frozen=True)
class BagEpisode:
    """The constants of a recorded episode (``custom_data`` ``probavoid.episode``).

    Attributes
    ----------
    dt : s, the planner's interval (samples are ``dt`` apart).
    speed : m/s, the robot's speed.
    robot_radius, obstacle_radius : m.
    kinematics : ``holonomic`` or a robot model's name; ``limits`` its limits.
    scenario, planner, seed : what ran.
    """

    dt: float
    speed: float
    robot_radius: float
    obstacle_radius: float
    kinematics: str = "holonomic"
    limits: dict[str, float | None] = field(default_factory=dict)
    scenario: str = ""
    planner: str = ""
    seed: int | None = None

    def to_json(self) -> str:
        return json.dumps(asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> BagEpisode:
        """From :meth:`to_json`'s text; a ``ValueError`` naming the key if it is not one."""
        try:
            raw = json.loads(text)
            names = {f for f in cls.__dataclass_fields__}
            if not isinstance(raw, dict) or not {"dt", "speed"} <= raw.keys():
                raise ValueError("expected an object with dt and speed")
            out = cls(**{k: v for k, v in raw.items() if k in names})
            for name in ("dt", "speed", "robot_radius", "obstacle_radius"):
                value = float(getattr(out, name))
                if not math.isfinite(value) or value < 0 or (name in ("dt", "speed")
                                                              and value == 0):
                    raise ValueError(f"{name}: {value!r} is not a valid value")
            return out
        except (TypeError, ValueError) as exc:
            raise ValueError(f"custom_data {EPISODE_KEY}: {exc}") from None

    def robot_model(self) -> RobotModel | None:
        if self.kinematics == "holonomic":
            return None
        from probavoid.robot import make_robot_model

        return make_robot_model(self.kinematics, **{k: v for k, v in self.limits.items()
                                                    if v is not None})


def _episode_of(result: EpisodeResult, scenario: Scenario) -> BagEpisode:
    model = scenario.robot_model
    tr = result.tracks
    return BagEpisode(
        dt=float(scenario.dt), speed=float(scenario.robot_speed),
        robot_radius=float(scenario.robot_radius),
        obstacle_radius=float(tr.radius.max()) if tr.n_obstacles else 0.0,
        kinematics="holonomic" if model is None else model.name,
        limits={} if model is None else dict(model.limits()),
        scenario=result.scenario, planner=result.planner, seed=int(result.seed),
    )  # fmt: skip


# --- writing -------------------------------------------------------------------------------


class _BagWriter:
    """A rosbag2 MCAP writer that adds each topic's connection when it first appears.

    A bag that cannot be finished is removed (never left half written)."""

    def __init__(self, path: Path, custom: Mapping[str, str] = ()) -> None:  # type: ignore[assignment]
        from rosbags.rosbag2 import StoragePlugin, Writer

        if path.exists():
            raise ValueError(f"{path}: exists already (a bag is never overwritten)")
        if not path.parent.is_dir():
            path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self._writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
        for key, value in dict(custom).items():
            self._writer.set_custom_data(key, value)
        self._connections: dict[str, Any] = {}
        self.counts: dict[str, int] = {}

    def __enter__(self) -> _BagWriter:
        self._writer.open()
        return self

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        if exc_type is None:
            self._writer.close()
            return
        try:
            self._writer.close()
        except Exception:  # noqa: BLE001 - the first error is the one to report
            pass
        shutil.rmtree(self.path, ignore_errors=True)

    def write(self, topic: str, typename: str, t_ns: int, data: bytes, *,
              msgdef: str | None = None, digest: str | None = None) -> None:
        conn = self._connections.get(topic)
        if conn is None:
            if msgdef is not None and digest:
                conn = self._writer.add_connection(topic, typename, msgdef=msgdef, rihs01=digest)
            else:
                conn = self._writer.add_connection(topic, typename, typestore=M.typestore())
            self._connections[topic] = conn
        elif conn.msgtype != typename:
            raise ValueError(f"{topic}: carries {conn.msgtype}, not {typename}")
        self._writer.write(conn, t_ns, data)
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def message(self, topic: str, typename: str, t_ns: int, msg: Any) -> None:
        self.write(topic, typename, t_ns, M.encode(msg, typename))


def episode_messages(
    result: EpisodeResult,
    scenario: Scenario,
    planner: Planner | None = None,
    topics: Mapping[str, str] | None = None,
) -> Iterator[tuple[int, str, str, Any]]:
    """The messages of an episode in time order: ``(t_ns, topic, type, message)``.

    ``planner``: one of the name and parameters that ran, :meth:`~Planner.reset` with the
    episode's :class:`~probavoid.planners.base.EpisodeInfo`, for ``/prediction_regions``
    (the regions it plans with at each sample, from what the simulator showed it); ``None``
    or a planner without regions: no region topic."""
    from probavoid.envs.render import step_regions

    tp = {**M.DEFAULT_TOPICS, **(topics or {})}
    dt = float(scenario.dt)
    robot = result.robot
    tr = result.tracks
    states = result.states
    steps = result.steps
    regions = step_regions(result, planner) if planner is not None else [None] * (steps + 1)
    k_ellipse = next((r.k for r in regions if r is not None), None)
    g = np.asarray(scenario.goal, dtype=np.float64)
    yield 0, tp["goal"], M.GOAL_TYPE, M.pose_stamped_msg(0.0, g[0], g[1])
    for i in range(steps + 1):
        t = i * dt
        ns = to_ns(t)
        if states is not None:
            x, y, yaw, v, omega = (float(a) for a in states[i])
            odom = M.odometry_msg(t, x, y, yaw, v, omega)
        else:
            vel = (robot[i] - robot[i - 1]) / dt if i > 0 else np.zeros(2)
            odom = M.odometry_msg(t, robot[i, 0], robot[i, 1], 0.0, vel[0], 0.0, vy=vel[1])
        yield ns, tp["odom"], M.ODOMETRY_TYPE, odom
        if i < tr.n_samples:
            here = np.flatnonzero(tr.present[i])
            q = tr.positions[i, here]
            vel_p = np.zeros_like(q)
            if i > 0:
                both = tr.present[i - 1, here]
                vel_p[both] = (q[both] - tr.positions[i - 1, here[both]]) / dt
            yield ns, tp["people"], M.TRACKED_PERSONS_TYPE, M.tracked_persons_msg(
                t, here.tolist(), q, vel_p)
        reg = regions[i]
        if k_ellipse is not None:
            means = np.zeros((0, 2)) if reg is None else reg.means
            covs = np.zeros((0, 2, 2)) if reg is None else reg.covs
            yield ns, tp["regions"], M.MARKER_ARRAY_TYPE, M.region_markers_msg(
                t, means, covs, k_ellipse)
        if i < steps:
            if states is not None:
                v_cmd, w_cmd = float(states[i + 1, 3]), float(states[i + 1, 4])
                cmd = M.twist_msg(v_cmd, w_cmd)
            else:
                u = (robot[i + 1] - robot[i]) / dt
                cmd = M.twist_msg(float(u[0]), 0.0, vy=float(u[1]))
            yield ns, tp["cmd_vel"], M.TWIST_TYPE, cmd


def write_episode_bag(
    path: str | Path,
    result: EpisodeResult,
    scenario: Scenario,
    planner: Planner | None = None,
    topics: Mapping[str, str] | None = None,
) -> dict[str, int]:
    """Write ``result`` (an episode of ``scenario``) as the rosbag2 directory ``path``,
    which must not exist (see the module docstring for the topics); the count of messages
    per topic. ``planner``: as :func:`episode_messages`'s, for the regions."""
    p = Path(path)
    meta = _episode_of(result, scenario)
    with _BagWriter(p, {EPISODE_KEY: meta.to_json()}) as w:
        for ns, topic, typename, msg in episode_messages(result, scenario, planner, topics):
            w.message(topic, typename, ns, msg)
    return dict(w.counts)


# --- reading -------------------------------------------------------------------------------


def _open_reader(path: str | Path) -> Any:
    from rosbags.rosbag2 import Reader

    p = Path(path)
    if not p.exists():
        raise ValueError(f"BAG: {p} does not exist")
    if not p.is_dir() or not (p / "metadata.yaml").is_file():
        raise ValueError(f"BAG: {p} is not a rosbag2 directory (no metadata.yaml)")
    try:
        reader = Reader(p)
        reader.open()
    except Exception as exc:  # rosbags' ReaderError and whatever a broken file raises
        raise ValueError(f"BAG: {p}: cannot be read ({exc})") from None
    return reader


def bag_typestore(connections: Iterable[Any]) -> Any:
    """A ROS 2 Jazzy type store with every message type the ``connections`` (a rosbags
    reader's) define and Jazzy lacks, registered from their definitions in the bag (the
    MCAP schema): how any rosbags reader decodes a bag's custom types, e.g.
    ``spencer_tracking_msgs``."""
    from rosbags.interfaces import MessageDefinitionFormat
    from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    types: dict[str, Any] = {}
    for conn in connections:
        if conn.msgtype in store.types or conn.msgtype in types:
            continue
        fmt, data = conn.msgdef.format, conn.msgdef.data
        if fmt == MessageDefinitionFormat.MSG:
            types.update(get_types_from_msg(data, conn.msgtype))
        elif fmt == MessageDefinitionFormat.IDL:
            sep = "=" * 80 + "\n"
            for part in data.split(sep)[1:] if data.startswith(sep + "IDL: ") else [data]:
                types.update(get_types_from_idl(part.split("\n", 1)[1] if part.startswith(
                    "IDL: ") else part))
    store.register(types)
    return store


def read_bag(path: str | Path) -> dict[str, list[tuple[int, Any]]]:
    """Every message of the bag ``path``, decoded with the bag's own definitions
    (:func:`bag_typestore`): ``{topic: [(t_ns, message), ...]}`` in time order."""
    reader = _open_reader(path)
    try:
        store = bag_typestore(reader.connections)
        out: dict[str, list[tuple[int, Any]]] = {c.topic: [] for c in reader.connections}
        for conn, t_ns, raw in reader.messages():
            out[conn.topic].append((int(t_ns), store.deserialize_cdr(raw, conn.msgtype)))
        return out
    finally:
        reader.close()


# --- replay --------------------------------------------------------------------------------


@dataclass
class ReplaySummary:
    """What :func:`replay_bag` read and wrote.

    ``messages_read``: per input topic; ``commands``: ``/cmd_vel`` messages written (one
    per odometry message once a goal is known); ``before_goal``: odometry messages before
    the first goal (no command); ``bad_messages``: inputs that did not decode or held a
    non-finite number (copied, not used); ``non_finite_commands``: commands the planner
    returned with a NaN (written as a stop); ``regions``: ``/prediction_regions`` written."""

    bag: str
    out: str
    planner: str
    dt: float
    speed: float
    kinematics: str
    topics: dict[str, str]
    messages_read: dict[str, int] = field(default_factory=dict)
    commands: int = 0
    before_goal: int = 0
    bad_messages: int = 0
    non_finite_commands: int = 0
    regions: int = 0
    tracker: dict[str, int] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


_GOAL, _PEOPLE, _ODOM = 0, 1, 2


def _pick(connections: list[Any], topic: str, types: tuple[str, ...], what: str,
          path: Path) -> Any | None:
    """The connection of ``what``: on ``topic`` if there is one, else the only one of its
    types; ``None`` if there is none."""
    named = [c for c in connections if c.topic == topic]
    if named:
        if named[0].msgtype not in types:
            raise ValueError(f"BAG: {path}: {topic} carries {named[0].msgtype}, expected "
                             f"{' or '.join(types)} for the {what}")
        return named[0]
    typed = [c for c in connections if c.msgtype in types]
    if len(typed) > 1:
        raise ValueError(f"BAG: {path}: no {topic}, and {len(typed)} topics of the {what}'s "
                         f"type ({', '.join(c.topic for c in typed)}): name one")
    return typed[0] if typed else None


def replay_bag(
    bag: str | Path,
    out: str | Path,
    planner: str = "paper",
    params: Mapping[str, Any] | None = None,
    *,
    dt: float | None = None,
    speed: float | None = None,
    robot_radius: float | None = None,
    obstacle_radius: float | None = None,
    kinematics: str | None = None,
    goal: tuple[float, float] | None = None,
    topics: Mapping[str, str] | None = None,
) -> ReplaySummary:
    """Feed the people and odometry of ``bag`` to ``planner`` and write its commands to the
    new rosbag2 directory ``out`` (see the module docstring).

    Defaults come from the bag's ``probavoid.episode`` custom data when it has them
    (probavoid wrote it), else: ``dt`` the median interval of the people frames, radii
    0.3 m, a holonomic robot; ``speed`` must then be given. ``goal``: ``(x, y)`` in the
    odometry frame instead of the bag's ``/goal_pose``. ``topics``: names instead of
    :data:`~probavoid.ros.messages.DEFAULT_TOPICS` (an input topic that is absent is looked
    for by its type). A bag that is missing, unreadable, without odometry or people, or an
    ``out`` that exists, is a ``ValueError`` naming it, before anything is written.
    """
    from probavoid.control import ControlLoopPlanner
    from probavoid.planners.base import make_planner
    from probavoid.robot import make_robot_model
    from probavoid.tracker import Tracker

    tp = {**M.DEFAULT_TOPICS, **(topics or {})}
    src, dst = Path(bag), Path(out)
    if dst.exists():
        raise ValueError(f"--out: {dst} exists already (a bag is never overwritten)")
    make_planner(planner, **dict(params or {}))  # a bad name or parameter fails first
    reader = _open_reader(src)
    try:
        conns = list(reader.connections)
        odom_c = _pick(conns, tp["odom"], (M.ODOMETRY_TYPE,), "odometry", src)
        people_c = _pick(conns, tp["people"], M.PEOPLE_TYPES, "people", src)
        goal_c = _pick(conns, tp["goal"], (M.GOAL_TYPE,), "goal", src)
        if odom_c is None:
            raise ValueError(f"BAG: {src}: no odometry ({M.ODOMETRY_TYPE} on {tp['odom']})")
        if people_c is None:
            raise ValueError(f"BAG: {src}: no people ({' or '.join(M.PEOPLE_TYPES)} on "
                             f"{tp['people']})")
        if goal_c is None and goal is None:
            raise ValueError(f"BAG: {src}: no goal ({M.GOAL_TYPE} on {tp['goal']}); give one")
        custom = getattr(getattr(reader.storage, "metadata", None), "custom", None) or {}
        meta = BagEpisode.from_json(custom[EPISODE_KEY]) if EPISODE_KEY in custom else None
        used = [c for c in (odom_c, people_c, goal_c) if c is not None]
        store = bag_typestore(used)
        if dt is None:
            dt = meta.dt if meta is not None else _median_interval(reader, people_c, src)
        if speed is None:
            if meta is None:
                raise ValueError(f"--speed: {src} does not record the robot's speed "
                                 "(probavoid did not write it): give --speed")
            speed = meta.speed
        rr = robot_radius if robot_radius is not None else (meta.robot_radius if meta else 0.3)
        orr = (obstacle_radius if obstacle_radius is not None
               else (meta.obstacle_radius if meta else 0.3))  # fmt: skip
        if kinematics is None:
            model = meta.robot_model() if meta is not None else None
        else:
            model = None if kinematics == "holonomic" else make_robot_model(kinematics)
        loop = ControlLoopPlanner(planner, dt=dt, speed=speed, robot_radius=rr,
                                  obstacle_radius=orr, robot_model=model, **dict(params or {}))
        # A frame or two may go missing in a recording: keep a track through a missed frame.
        tracker = Tracker(dt, forget_after=max(1.0, 2.0 * dt), keep_s=max(0.5, dt))
        summary = ReplaySummary(
            bag=str(src), out=str(dst), planner=planner, dt=float(dt), speed=float(speed),
            kinematics="holonomic" if model is None else model.name,
            topics={"odom": odom_c.topic, "people": people_c.topic,
                    "goal": goal_c.topic if goal_c is not None else "",
                    "cmd_vel": tp["cmd_vel"], "regions": tp["regions"]},
        )  # fmt: skip
        out_meta = BagEpisode(
            dt=float(dt), speed=float(speed), robot_radius=float(rr), obstacle_radius=float(orr),
            kinematics=summary.kinematics, limits={} if model is None else dict(model.limits()),
            scenario=meta.scenario if meta is not None else src.name, planner=planner,
            seed=meta.seed if meta is not None else None,
        )  # fmt: skip
        kinds = {odom_c.id: _ODOM, people_c.id: _PEOPLE}
        if goal_c is not None:
            kinds[goal_c.id] = _GOAL
        state = _ReplayState(loop, tracker, model, summary, tp,
                             None if goal is None else np.asarray(goal, dtype=np.float64))
        with _BagWriter(dst, {EPISODE_KEY: out_meta.to_json()}) as w:
            for batch in _same_time(reader.messages(connections=used)):
                for conn, t_ns, raw in sorted(batch, key=lambda m: kinds[m[0].id]):
                    topic = conn.topic
                    summary.messages_read[topic] = summary.messages_read.get(topic, 0) + 1
                    w.write(topic, conn.msgtype, t_ns, bytes(raw), msgdef=conn.msgdef.data,
                            digest=conn.digest)
                    state.take(w, kinds[conn.id], conn.msgtype, t_ns,
                               _decoded(store, raw, conn.msgtype, summary))
        summary.tracker = tracker.stats.as_dict()
        return summary
    finally:
        reader.close()


def _decoded(store: Any, raw: Any, typename: str, summary: ReplaySummary) -> Any | None:
    try:
        return store.deserialize_cdr(bytes(raw), typename)
    except Exception:  # noqa: BLE001 - a payload that does not decode is counted, not fatal
        summary.bad_messages += 1
        return None


def _same_time(messages: Iterable[tuple[Any, int, Any]]) -> Iterator[list[tuple[Any, int, Any]]]:
    """Messages grouped by bag time, so that within one instant the goal and the people
    frame are taken before the odometry plans with them."""
    batch: list[tuple[Any, int, Any]] = []
    for item in messages:
        if batch and item[1] != batch[0][1]:
            yield batch
            batch = []
        batch.append(item)
    if batch:
        yield batch


def _median_interval(reader: Any, people: Any, path: Path) -> float:
    times = sorted({t for _, t, _ in reader.messages(connections=[people])})
    gaps = np.diff(np.asarray(times, dtype=np.float64)) * 1e-9
    gaps = gaps[gaps > 0]
    if gaps.size == 0:
        raise ValueError(f"--dt: {path} has fewer than two people frames to take it from; "
                         "give --dt")
    return float(statistics.median(gaps.tolist()))


class _ReplayState:
    """The replay's loop: people frames into the tracker, a command at each odometry."""

    def __init__(self, loop: Any, tracker: Any, model: RobotModel | None,
                 summary: ReplaySummary, topics: Mapping[str, str],
                 goal: np.ndarray | None) -> None:
        self.loop, self.tracker, self.model = loop, tracker, model
        self.summary, self.topics = summary, topics
        self.goal = goal
        self.fixed_goal = goal is not None

    def take(self, w: _BagWriter, kind: int, typename: str, t_ns: int, msg: Any) -> None:
        if msg is None:
            return
        try:
            if kind == _GOAL:
                if not self.fixed_goal:
                    gx, gy, _ = M.read_goal(msg)
                    self.goal = np.array([gx, gy])
            elif kind == _PEOPLE:
                frame = M.read_people(msg, typename)
                self.tracker.update(frame.t, zip(frame.ids, frame.positions, strict=True))
            else:
                self._command(w, t_ns, M.read_odometry(msg))
        except M.BadMessage:
            self.summary.bad_messages += 1

    def _command(self, w: _BagWriter, t_ns: int, odom: M.Odometry) -> None:
        s = self.summary
        if self.goal is None:
            s.before_goal += 1
            return
        t = odom.t if self.tracker.time is None else max(odom.t, self.tracker.time)
        c, sn = math.cos(odom.yaw), math.sin(odom.yaw)
        if self.model is None:
            vx, vy = c * odom.v - sn * odom.vy, sn * odom.v + c * odom.vy
            u = self.loop.plan([odom.x, odom.y, vx, vy], self.goal, self.tracker, t)
            cmd = (c * u[0] + sn * u[1], 0.0, -sn * u[0] + c * u[1])  # into base_link
        else:
            full = np.array([odom.x, odom.y, odom.yaw, odom.v, odom.omega])
            u = self.loop.plan(full, self.goal, self.tracker, t)
            v, omega = np.asarray(self.model.step(full, u, self.loop.info.dt))[3:5]
            cmd = (float(v), float(omega), 0.0)
        if not all(math.isfinite(a) for a in cmd):
            s.non_finite_commands += 1
            cmd = (0.0, 0.0, 0.0)
        w.message(self.topics["cmd_vel"], M.TWIST_TYPE, t_ns,
                  M.twist_msg(cmd[0], cmd[1], vy=cmd[2]))
        s.commands += 1
        regions = self.loop.planner.planning_regions(self.tracker.histories(t), self.loop.info.dt)
        if regions is not None:
            w.message(self.topics["regions"], M.MARKER_ARRAY_TYPE, t_ns,
                      M.region_markers_msg(odom.t, regions.means, regions.covs, regions.k))
            s.regions += 1
