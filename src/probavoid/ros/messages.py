"""ROS 2 messages without a ROS install: the Jazzy type store of ``rosbags``, the people
tracker's messages registered from their definitions, and conversions between messages and
what the planners take (numpy arrays in metres, seconds, radians).

Every decoder here treats its input as untrusted: it raises :class:`BadMessage` (a
``ValueError``) naming what was wrong — a payload that does not decode, a non-finite
number — and never anything else, so a node can count and drop it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache, lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "GOAL_TYPE",
    "MARKER_ARRAY_TYPE",
    "ODOMETRY_TYPE",
    "PEOPLE_TYPES",
    "POSE_ARRAY_TYPE",
    "TRACKED_PERSONS_TYPE",
    "TWIST_STAMPED_TYPE",
    "TWIST_TYPE",
    "DEFAULT_TOPICS",
    "BadMessage",
    "Odometry",
    "People",
    "decode",
    "decode_people",
    "encode",
    "type_hash",
    "typestore",
]

FloatArray = NDArray[np.float64]

ODOMETRY_TYPE = "nav_msgs/msg/Odometry"
GOAL_TYPE = "geometry_msgs/msg/PoseStamped"
TWIST_TYPE = "geometry_msgs/msg/Twist"
TWIST_STAMPED_TYPE = "geometry_msgs/msg/TwistStamped"
POSE_ARRAY_TYPE = "geometry_msgs/msg/PoseArray"
MARKER_ARRAY_TYPE = "visualization_msgs/msg/MarkerArray"
TRACKED_PERSONS_TYPE = "spencer_tracking_msgs/msg/TrackedPersons"
#: The people topic's types: a tracker's tracks, or bare poses (ids by index).
PEOPLE_TYPES = (TRACKED_PERSONS_TYPE, POSE_ARRAY_TYPE)

# spencer_tracking_msgs as its ROS 2 branch defines them (field names and types are what
# the type hash covers; comments are not).
_SPENCER = {
    "spencer_tracking_msgs/msg/TrackedPerson": """
uint64 track_id
bool is_occluded
bool is_matched
uint64 detection_id
builtin_interfaces/Duration age
geometry_msgs/PoseWithCovariance pose
geometry_msgs/TwistWithCovariance twist
""",
    TRACKED_PERSONS_TYPE: """
std_msgs/Header header
spencer_tracking_msgs/TrackedPerson[] tracks
""",
}


class BadMessage(ValueError):
    """A message that cannot be used: ``kind`` says why (``"decode"``, ``"type"``,
    ``"non_finite"``, ...), the text says what."""

    def __init__(self, kind: str, text: str) -> None:
        super().__init__(text)
        self.kind = kind


@lru_cache(maxsize=1)
def typestore() -> Any:
    """rosbags' ROS 2 Jazzy type store with ``spencer_tracking_msgs`` registered."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    types: dict[str, Any] = {}
    for name, text in _SPENCER.items():
        types.update(get_types_from_msg(text, name))
    store.register(types)
    return store


@cache
def type_hash(typename: str) -> str:
    """The RIHS01 type hash ROS 2 gives ``typename`` (``"RIHS01_<64 hex>"``)."""
    return str(typestore().hash_rihs01(typename))


def encode(msg: Any, typename: str) -> bytes:
    """CDR (little-endian, with the 4-byte encapsulation header) of ``msg``."""
    return bytes(typestore().serialize_cdr(msg, typename))


def decode(data: bytes | bytearray | memoryview, typename: str) -> Any:
    """The message of type ``typename`` in CDR ``data``; :class:`BadMessage` if it is not one."""
    raw = bytes(data)
    if len(raw) < 4 or raw[0] != 0 or raw[1] not in (0, 1):
        raise BadMessage("decode", f"{typename}: not a CDR payload ({len(raw)} bytes)")
    try:
        return typestore().deserialize_cdr(raw, typename)
    except Exception as exc:  # rosbags raises a range of errors on garbage
        raise BadMessage("decode", f"{typename}: payload does not decode ({exc})") from None


# --- builders --------------------------------------------------------------------------------


def _t(name: str) -> Any:
    return typestore().types[name]


def stamp(t: float) -> Any:
    """``builtin_interfaces/Time`` of ``t`` seconds."""
    sec = math.floor(t)
    nanosec = min(int(round((t - sec) * 1e9)), 999_999_999)
    return _t("builtin_interfaces/msg/Time")(sec=int(sec), nanosec=nanosec)


def stamp_seconds(msg_stamp: Any) -> float:
    return float(msg_stamp.sec) + 1e-9 * float(msg_stamp.nanosec)


def header(t: float, frame_id: str) -> Any:
    return _t("std_msgs/msg/Header")(stamp=stamp(t), frame_id=frame_id)


def _quaternion(yaw: float) -> Any:
    return _t("geometry_msgs/msg/Quaternion")(
        x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)
    )


def _vector3(x: float, y: float, z: float = 0.0) -> Any:
    return _t("geometry_msgs/msg/Vector3")(x=float(x), y=float(y), z=float(z))


def _pose(x: float, y: float, yaw: float = 0.0) -> Any:
    point = _t("geometry_msgs/msg/Point")(x=float(x), y=float(y), z=0.0)
    return _t("geometry_msgs/msg/Pose")(position=point, orientation=_quaternion(yaw))


def _twist(vx: float, vy: float, wz: float) -> Any:
    return _t(TWIST_TYPE)(linear=_vector3(vx, vy), angular=_vector3(0.0, 0.0, wz))


def odometry_msg(
    t: float, x: float, y: float, yaw: float, v: float, omega: float, *,
    frame_id: str = "odom", child_frame_id: str = "base_link", vy: float = 0.0,
) -> Any:
    """``nav_msgs/Odometry``: pose in ``frame_id``, twist in ``child_frame_id`` (the base:
    ``v`` forward, ``vy`` to the left, ``omega`` counter-clockwise)."""
    cov = np.zeros(36)
    pose = _t("geometry_msgs/msg/PoseWithCovariance")(pose=_pose(x, y, yaw), covariance=cov)
    twist = _t("geometry_msgs/msg/TwistWithCovariance")(
        twist=_twist(v, vy, omega), covariance=cov.copy()
    )
    return _t(ODOMETRY_TYPE)(
        header=header(t, frame_id), child_frame_id=child_frame_id, pose=pose, twist=twist
    )


def tracked_persons_msg(
    t: float, ids: Any, positions: Any, velocities: Any = None, *, frame_id: str = "odom",
    noise: float = 0.0,
) -> Any:
    """``spencer_tracking_msgs/TrackedPersons``: one track per row of ``positions`` ``(N, 2)``."""
    q = np.asarray(positions, dtype=np.float64).reshape(-1, 2)
    v = np.zeros_like(q) if velocities is None else np.asarray(velocities, float).reshape(-1, 2)
    cov = np.zeros(36)
    cov[0] = cov[7] = noise * noise
    tracks = []
    for oid, p, w in zip(ids, q, v, strict=True):
        yaw = math.atan2(w[1], w[0]) if np.any(w) else 0.0
        tracks.append(_t("spencer_tracking_msgs/msg/TrackedPerson")(
            track_id=int(oid), is_occluded=False, is_matched=True, detection_id=int(oid),
            age=_t("builtin_interfaces/msg/Duration")(sec=0, nanosec=0),
            pose=_t("geometry_msgs/msg/PoseWithCovariance")(
                pose=_pose(p[0], p[1], yaw), covariance=cov.copy()),
            twist=_t("geometry_msgs/msg/TwistWithCovariance")(
                twist=_twist(w[0], w[1], 0.0), covariance=np.zeros(36)),
        ))
    return _t(TRACKED_PERSONS_TYPE)(header=header(t, frame_id), tracks=tracks)


def pose_array_msg(t: float, positions: Any, *, frame_id: str = "odom") -> Any:
    """``geometry_msgs/PoseArray`` of ``positions`` ``(N, 2)`` (ids are the indices)."""
    q = np.asarray(positions, dtype=np.float64).reshape(-1, 2)
    return _t(POSE_ARRAY_TYPE)(header=header(t, frame_id), poses=[_pose(a, b) for a, b in q])


def pose_stamped_msg(t: float, x: float, y: float, yaw: float = 0.0, *,
                     frame_id: str = "odom") -> Any:
    """``geometry_msgs/PoseStamped`` (a goal)."""
    return _t(GOAL_TYPE)(header=header(t, frame_id), pose=_pose(x, y, yaw))


def twist_msg(v: float, omega: float, vy: float = 0.0) -> Any:
    """``geometry_msgs/Twist`` in ``base_link``: ``v`` forward, ``vy`` left, ``omega`` CCW."""
    return _twist(v, vy, omega)


def twist_stamped_msg(t: float, v: float, omega: float, vy: float = 0.0, *,
                      frame_id: str = "base_link") -> Any:
    return _t(TWIST_STAMPED_TYPE)(header=header(t, frame_id), twist=_twist(v, vy, omega))


# --- readers (untrusted input) ---------------------------------------------------------------


def _finite(values: Any, what: str) -> None:
    if not np.isfinite(np.asarray(values, dtype=np.float64)).all():
        raise BadMessage("non_finite", f"{what}: NaN or infinite value")


def yaw_of(q: Any) -> float:
    """The heading (rad) of a quaternion: rotation about z."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


@dataclass(frozen=True)
class Odometry:
    """What a planner needs of ``nav_msgs/Odometry``: time (s), pose ``(x, y, yaw)``, the
    base's twist ``(v, vy, omega)`` and the frames."""

    t: float
    x: float
    y: float
    yaw: float
    v: float
    vy: float
    omega: float
    frame_id: str
    child_frame_id: str


def read_odometry(msg: Any) -> Odometry:
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    tw = msg.twist.twist
    values = (p.x, p.y, q.x, q.y, q.z, q.w, tw.linear.x, tw.linear.y, tw.angular.z)
    _finite(values, "odometry")
    if abs(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w - 1.0) > 0.1:
        raise BadMessage("bad_quaternion", "odometry: orientation is not a unit quaternion")
    return Odometry(
        t=stamp_seconds(msg.header.stamp), x=float(p.x), y=float(p.y), yaw=yaw_of(q),
        v=float(tw.linear.x), vy=float(tw.linear.y), omega=float(tw.angular.z),
        frame_id=str(msg.header.frame_id), child_frame_id=str(msg.child_frame_id),
    )


@dataclass(frozen=True)
class People:
    """A people frame: time (s), frame id, ids and positions ``(N, 2)`` (metres)."""

    t: float
    frame_id: str
    ids: list[int]
    positions: FloatArray


def read_people(msg: Any, typename: str) -> People:
    """A people frame from ``TrackedPersons`` or ``PoseArray`` (ids: the indices). Tracks
    with a non-finite position are :class:`BadMessage` (the whole frame is dropped: one
    corrupt track means the tracker's output cannot be trusted this cycle)."""
    if typename == TRACKED_PERSONS_TYPE:
        ids = [int(tr.track_id) for tr in msg.tracks]
        pts = [(tr.pose.pose.position.x, tr.pose.pose.position.y) for tr in msg.tracks]
    elif typename == POSE_ARRAY_TYPE:
        ids = list(range(len(msg.poses)))
        pts = [(p.position.x, p.position.y) for p in msg.poses]
    else:
        raise BadMessage("type", f"people: unsupported type {typename}")
    q = np.asarray(pts, dtype=np.float64).reshape(-1, 2)
    _finite(q, "people")
    _finite([msg.header.stamp.sec, msg.header.stamp.nanosec], "people stamp")
    return People(stamp_seconds(msg.header.stamp), str(msg.header.frame_id), ids, q)


# The people topic's payloads, read in place (the node's hot path; rosbags builds a Python
# object per field, 0.23 ms for 20 tracked people). Little-endian CDR only, and only a
# payload laid out exactly as CDR lays out these types; anything else goes to rosbags,
# whose verdict stands (tests/test_ros_messages.py checks the two agree).
_F8 = "<f8"
_TRACKED_PERSON = np.dtype({  # spencer_tracking_msgs/TrackedPerson, 8-aligned: 712 bytes
    "names": ["track_id", "x", "y"], "formats": ["<u8", _F8, _F8], "offsets": [0, 32, 40],
    "itemsize": 712})
_POSE = np.dtype({"names": ["x", "y"], "formats": [_F8, _F8], "offsets": [0, 8],
                  "itemsize": 56})  # geometry_msgs/Pose: position, orientation


def _header_end(body: memoryview) -> tuple[float, str, int] | None:
    """``(t, frame_id, offset after it)`` of the ``std_msgs/Header`` opening a little-endian
    CDR body, or ``None`` if it is not laid out as one."""
    if len(body) < 12:
        return None
    sec, nanosec, n = np.frombuffer(body, dtype="<i4", count=3).tolist()
    if n < 1 or 12 + n > len(body) or body[12 + n - 1] != 0:
        return None
    try:
        frame = bytes(body[12 : 12 + n - 1]).decode("utf-8")
    except UnicodeDecodeError:
        return None
    if "\x00" in frame:
        return None
    return float(sec) + 1e-9 * float(nanosec & 0xFFFFFFFF), frame, 12 + n


def _fast_people(data: bytes, typename: str) -> People | None:
    raw = memoryview(data)
    if len(raw) < 4 or raw[0] != 0 or raw[1] != 1:  # CDR_LE only
        return None
    body = raw[4:]
    head = _header_end(body)
    if head is None:
        return None
    t, frame, off = head
    off = (off + 3) & ~3
    if off + 4 > len(body):
        return None
    count = int(np.frombuffer(body, dtype="<u4", count=1, offset=off)[0])
    off = (off + 4 + 7) & ~7 if count else off + 4
    item = _TRACKED_PERSON if typename == TRACKED_PERSONS_TYPE else _POSE
    if off + count * item.itemsize > len(body) or len(body) - (off + count * item.itemsize) > 3:
        return None  # short, or longer than rosbags allows
    rows = np.frombuffer(body, dtype=item, count=count, offset=off)
    q = np.empty((count, 2))
    q[:, 0], q[:, 1] = rows["x"], rows["y"]
    _finite(q, "people")
    ids = rows["track_id"].tolist() if typename == TRACKED_PERSONS_TYPE else list(range(count))
    return People(t, frame, ids, q)


def decode_people(data: bytes | bytearray | memoryview, typename: str) -> People:
    """:func:`read_people` of :func:`decode`: the people frame in CDR ``data`` of
    ``typename`` (one of :data:`PEOPLE_TYPES`), read in place when laid out as CDR lays it
    out, else by rosbags; :class:`BadMessage` as those two raise it."""
    if typename not in PEOPLE_TYPES:
        raise BadMessage("type", f"people: unsupported type {typename}")
    fast = _fast_people(bytes(data), typename)
    return fast if fast is not None else read_people(decode(data, typename), typename)


def read_goal(msg: Any) -> tuple[float, float, str]:
    """``(x, y, frame_id)`` of a ``PoseStamped`` goal."""
    p = msg.pose.position
    _finite((p.x, p.y), "goal")
    return float(p.x), float(p.y), str(msg.header.frame_id)


def read_twist(msg: Any, typename: str) -> tuple[float, float, float]:
    """``(v, vy, omega)`` of a ``Twist`` or ``TwistStamped``."""
    tw = msg.twist if typename == TWIST_STAMPED_TYPE else msg
    values = (tw.linear.x, tw.linear.y, tw.angular.z)
    _finite(values, "cmd_vel")
    return float(tw.linear.x), float(tw.linear.y), float(tw.angular.z)


# --- prediction regions as markers -----------------------------------------------------------

#: The node's default topics (every one can be renamed in its configuration).
DEFAULT_TOPICS = {
    "odom": "/odom",
    "people": "/tracked_persons",
    "goal": "/goal_pose",
    "cmd_vel": "/cmd_vel",
    "regions": "/prediction_regions",
}


def ellipse_axes(cov: Any, k: float) -> tuple[float, float, float]:
    """The ``k``-sigma ellipse of the covariance ``cov`` ``(2, 2)``: its diameters along the
    major and the minor axis (m) and the major axis's direction (rad)."""
    c = np.asarray(cov, dtype=np.float64).reshape(2, 2)
    w, vecs = np.linalg.eigh(0.5 * (c + c.T))
    w = np.clip(w, 0.0, None)
    yaw = math.atan2(vecs[1, 1], vecs[0, 1])  # the major axis (largest eigenvalue)
    return 2.0 * k * math.sqrt(w[1]), 2.0 * k * math.sqrt(w[0]), yaw


def region_markers_msg(
    t: float, means: Any, covs: Any, k: float, *, frame_id: str = "odom",
    ns: str = "prediction_regions", height: float = 0.05,
) -> Any:
    """``visualization_msgs/MarkerArray``: each ``k``-sigma ellipse (``means`` ``(N, 2)``,
    ``covs`` ``(N, 2, 2)``) as a flat ``CYLINDER`` marker whose x / y scale are the
    ellipse's diameters along its principal axes, preceded by a ``DELETEALL`` so that
    regions of people no longer seen disappear."""
    mu = np.asarray(means, dtype=np.float64).reshape(-1, 2)
    c = np.asarray(covs, dtype=np.float64).reshape(-1, 2, 2)
    marker = _t("visualization_msgs/msg/Marker")
    color = _t("std_msgs/msg/ColorRGBA")
    duration = _t("builtin_interfaces/msg/Duration")
    point = _t("geometry_msgs/msg/Point")

    def one(i: int, action: int, pose: Any, scale: Any) -> Any:
        return marker(
            header=header(t, frame_id), ns=ns, id=i, type=3, action=action, pose=pose,
            scale=scale, color=color(r=1.0, g=0.45, b=0.1, a=0.4),
            lifetime=duration(sec=0, nanosec=0), frame_locked=False, points=[], colors=[],
            texture_resource="", texture=_t("sensor_msgs/msg/CompressedImage")(
                header=header(t, frame_id), format="", data=np.zeros(0, dtype=np.uint8)),
            uv_coordinates=[], text="", mesh_resource="",
            mesh_file=_t("visualization_msgs/msg/MeshFile")(
                filename="", data=np.zeros(0, dtype=np.uint8)),
            mesh_use_embedded_materials=False,
        )

    markers = [one(0, 3, _pose(0.0, 0.0), _vector3(0.0, 0.0, 0.0))]  # DELETEALL
    for i in range(len(mu)):
        d_major, d_minor, yaw = ellipse_axes(c[i], k)
        pose = _t("geometry_msgs/msg/Pose")(
            position=point(x=float(mu[i, 0]), y=float(mu[i, 1]), z=height / 2),
            orientation=_quaternion(yaw),
        )
        markers.append(one(i + 1, 0, pose, _vector3(max(d_major, 1e-3), max(d_minor, 1e-3),
                                                    height)))
    return _t(MARKER_ARRAY_TYPE)(markers=markers)


def _sample(typename: str) -> Any:
    """A small valid message of each type the node reads or writes."""
    zero = np.zeros((1, 2))
    samples = {
        ODOMETRY_TYPE: lambda: odometry_msg(0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        GOAL_TYPE: lambda: pose_stamped_msg(0.0, 0.0, 0.0),
        TRACKED_PERSONS_TYPE: lambda: tracked_persons_msg(0.0, [0], zero),
        POSE_ARRAY_TYPE: lambda: pose_array_msg(0.0, zero),
        TWIST_TYPE: lambda: twist_msg(0.0, 0.0),
        TWIST_STAMPED_TYPE: lambda: twist_stamped_msg(0.0, 0.0, 0.0),
        MARKER_ARRAY_TYPE: lambda: region_markers_msg(0.0, zero, np.eye(2)[None], 1.0),
    }
    return samples[typename]()


def warm_up(*typenames: str) -> None:
    """Encode and decode a sample of each of ``typenames``: rosbags builds a type's
    serializer and deserializer on its first message (measured: 14–16 ms for the first
    ``Odometry`` or ``PoseStamped``, 31 ms for the first ``MarkerArray``, enough to make a
    command late), so a node does this before it listens."""
    for typename in typenames:
        data = encode(_sample(typename), typename)
        decode(data, typename)
        if typename in (TRACKED_PERSONS_TYPE, POSE_ARRAY_TYPE):
            decode_people(data, typename)
