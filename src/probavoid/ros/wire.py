"""rmw_zenoh's wire format, as far as a node needs it to be seen and heard by ROS 2.

Everything here is a pure function of its arguments (no session, no I/O) so that it can be
tested byte for byte. The facts come from ``ros2/rmw_zenoh`` (``rmw_zenoh_cpp/src/detail/``,
the 2025 releases built on zenoh 1.x, as read for this module):

- **Topic key expression** — ``liveliness_utils.cpp``, ``TopicInfo::TopicInfo``:
  ``<domain>/<topic without leading and trailing slashes>/<type>/<type hash>``, where the type
  is the DDS-style name ``_create_type_name`` builds (``type_support_common.cpp``):
  ``geometry_msgs::msg::dds_::Twist_``, and the hash is ``rosidl_stringify_type_hash``'s
  ``RIHS01_<64 hex>`` (``rmw_publisher_data.cpp``, ``PublisherData::make``).
- **Payload** — CDR, little-endian, with the 4-byte encapsulation header (fastcdr through
  ``cdr.cpp``; what ``rosbags``' ``serialize_cdr`` writes).
- **Attachment** — ``attachment_helpers.cpp``, ``AttachmentData::serialize_to_zbytes``: a
  ``zenoh::ext::Serializer`` given, in order, the ``int64`` sequence number (from 1,
  ``rmw_publisher_data.cpp``), the ``int64`` source timestamp in nanoseconds (system time,
  ``get_system_time_in_ns``) and the ``std::array<uint8_t, 16>`` publisher GID. zenoh-cpp
  serialises an ``int64`` as 8 little-endian bytes and a ``std::array`` like any sequence —
  a LEB128 length, then the elements (``include/zenoh/api/ext/serialization.hxx``,
  ``__serialize_sequence_with_serializer``): so 8 + 8 + 1 (``0x10``) + 16 = 33 bytes.
  zenoh-python's ``zenoh.ext.z_serialize((Int64, Int64, bytes))`` gives the same bytes
  (``tests/test_ros_wire.py`` checks both). Releases before 2025 sent a key-value
  attachment (``"sequence_number"``, ``"source_timestamp"``, ``"source_gid"``) instead.
- **Liveliness tokens** (graph discovery: ``ros2 node list``, ``ros2 topic list``) —
  ``liveliness_utils.cpp``, ``Entity::Entity``: ``@ros2_lv/<domain>/<zid>/<node id>/<entity
  id>/<NN|MP|MS|SS|SC>/<enclave>/<namespace>/<node name>`` and, for publishers (``MP``) and
  subscriptions (``MS``), ``/<topic>/<type>/<type hash>/<qos>``; every name is *mangled*
  (``/`` becomes ``%``, ``mangle_name``), so the root namespace and enclave are ``%``. A node's
  token uses its node id as entity id too (``rmw_node_data.cpp``, ``NodeData::make``). The
  QoS part (``qos_to_keyexpr``) is ``reliability:durability:history,depth:deadline_s,
  deadline_ns:lifespan_s,lifespan_ns:liveliness,lease_s,lease_ns`` with every value equal to
  rmw_zenoh's default left empty (``qos.cpp``: reliable, volatile, keep-last 42, infinite
  durations, automatic liveliness).
- **GID** — rmw_zenoh hashes the entity's liveliness key expression with XXH3-128
  (``simplified_xxhash3.cpp``). No XXH3 is at hand here: :func:`gid` hashes the same string
  with BLAKE2b-128. A GID is an identity (``rmw_get_gid_for_publisher``, matching a sample
  to its publisher), never recomputed by a receiver, so any stable 16 bytes unique to the
  entity serve.
- **Session** — ``config/DEFAULT_RMW_ZENOH_SESSION_CONFIG.json5``: a peer that connects to
  the router at ``tcp/localhost:7447`` (``DEFAULT_RMW_ZENOH_ROUTER_CONFIG.json5``: where
  ``rmw_zenohd`` listens), listens on ``tcp/localhost:0``, no multicast scouting, gossip to
  the router, timestamping on. :func:`session_config` builds that, on ``127.0.0.1``.
"""

from __future__ import annotations

import hashlib
import json
import re
import struct
from dataclasses import dataclass
from typing import Any

__all__ = [
    "ADMIN_SPACE",
    "ATTACHMENT_SIZE",
    "DEFAULT_CONNECT",
    "DEFAULT_LISTEN",
    "DEFAULT_QOS",
    "Attachment",
    "BadAttachment",
    "QoS",
    "dds_type_name",
    "endpoint_token",
    "gid",
    "mangle",
    "node_token",
    "qos_keyexpr",
    "ros_type_name",
    "session_config",
    "split_topic_keyexpr",
    "topic_keyexpr",
]

#: The liveliness admin space (``liveliness_utils.cpp``, ``ADMIN_SPACE``).
ADMIN_SPACE = "@ros2_lv"
#: Where ``rmw_zenohd`` listens by default (the router config), on the loopback address.
DEFAULT_CONNECT = ("tcp/127.0.0.1:7447",)
#: A node's own listening endpoint: loopback only, any free port (the session config).
DEFAULT_LISTEN = ("tcp/127.0.0.1:0",)
#: Bytes of a current rmw_zenoh attachment.
ATTACHMENT_SIZE = 33
_GID_SIZE = 16  # RMW_GID_STORAGE_SIZE in Jazzy's rmw
_ATTACHMENT = struct.Struct("<qqB16s")  # int64, int64, LEB128 length (16 < 128: one byte)

# rmw's enum values (rmw/types.h), as rmw_zenoh writes them into the QoS part.
RELIABILITY = {"reliable": 1, "best_effort": 2}
DURABILITY = {"transient_local": 1, "volatile": 2}
HISTORY = {"keep_last": 1, "keep_all": 2}


@dataclass(frozen=True)
class QoS:
    """The QoS a liveliness token advertises (what ``ros2 topic info -v`` shows).

    ``reliability``: ``"reliable"`` or ``"best_effort"``; ``durability``: ``"volatile"`` or
    ``"transient_local"``; ``history``: ``"keep_last"`` or ``"keep_all"``; ``depth``: the
    history depth. Deadline, lifespan and liveliness are ROS's defaults (infinite,
    automatic), as almost every publisher has them.
    """

    reliability: str = "reliable"
    durability: str = "volatile"
    history: str = "keep_last"
    depth: int = 10

    def __post_init__(self) -> None:
        for name, table in (("reliability", RELIABILITY), ("durability", DURABILITY),
                            ("history", HISTORY)):
            if getattr(self, name) not in table:
                raise ValueError(f"{name}: one of {', '.join(table)}, got "
                                 f"{getattr(self, name)!r}")
        if int(self.depth) != self.depth or self.depth < 1:
            raise ValueError(f"depth: a positive integer, got {self.depth!r}")


#: rmw_zenoh's default QoS (``qos.cpp``): what the QoS part of a token leaves empty.
DEFAULT_QOS = QoS("reliable", "volatile", "keep_last", 42)


def qos_keyexpr(qos: QoS) -> str:
    """The QoS part of a liveliness token (``liveliness_utils.cpp``, ``qos_to_keyexpr``):
    ``reliability:durability:history,depth:deadline:lifespan:liveliness`` with every value
    equal to :data:`DEFAULT_QOS` empty (``QoS()``, depth 10: ``"::,10:,:,:,,"``)."""

    def part(value: object, default: object) -> str:
        return "" if value == default else str(value)

    d = DEFAULT_QOS
    rel = part(RELIABILITY[qos.reliability], RELIABILITY[d.reliability])
    dur = part(DURABILITY[qos.durability], DURABILITY[d.durability])
    hist = part(HISTORY[qos.history], HISTORY[d.history])
    depth = part(int(qos.depth), d.depth)
    # deadline (s,ns), lifespan (s,ns), liveliness (kind,s,ns): the defaults, all empty
    return f"{rel}:{dur}:{hist},{depth}:,:,:,,"


def mangle(name: str) -> str:
    """A name as one key-expression chunk: ``/`` becomes ``%`` (``mangle_name``)."""
    return name.replace("/", "%")


_TYPE = re.compile(r"^([A-Za-z][A-Za-z0-9_]*)/(msg|srv|action)/([A-Za-z][A-Za-z0-9_]*)$")


def dds_type_name(typename: str) -> str:
    """``"geometry_msgs/msg/Twist"`` -> ``"geometry_msgs::msg::dds_::Twist_"``
    (``type_support_common.cpp``, ``_create_type_name``)."""
    m = _TYPE.match(typename)
    if m is None:
        raise ValueError(f"type: expected 'package/msg/Name', got {typename!r}")
    return f"{m[1]}::{m[2]}::dds_::{m[3]}_"


def ros_type_name(dds_name: str) -> str | None:
    """The inverse of :func:`dds_type_name`; ``None`` if ``dds_name`` is not of that form."""
    m = re.match(r"^([A-Za-z][A-Za-z0-9_]*)::(msg|srv|action)::dds_::([A-Za-z][A-Za-z0-9_]*)_$",
                 dds_name)
    return None if m is None else f"{m[1]}/{m[2]}/{m[3]}"


def _topic_chunks(topic: str) -> str:
    stripped = topic.strip("/")
    if not stripped or "//" in stripped or any(c in stripped for c in "*$?#@ "):
        raise ValueError(f"topic: not a valid ROS topic name {topic!r}")
    return stripped


def topic_keyexpr(domain: int, topic: str, typename: str, type_hash: str) -> str:
    """The key expression samples of ``topic`` are put on:
    ``0/cmd_vel/geometry_msgs::msg::dds_::Twist_/RIHS01_...``."""
    return f"{int(domain)}/{_topic_chunks(topic)}/{dds_type_name(typename)}/{type_hash}"


def topic_keyexpr_any_type(domain: int, topic: str) -> str:
    """The key expression that matches ``topic`` whatever its type and hash (the two last
    chunks): how a node sees a publisher of the wrong type, to count it."""
    return f"{int(domain)}/{_topic_chunks(topic)}/*/*"


def split_topic_keyexpr(key: str, domain: int, topic: str) -> tuple[str, str] | None:
    """``(dds type, type hash)`` of a sample's key expression on ``topic``, or ``None`` if
    the key is not ``topic``'s (a longer topic name that shares its prefix)."""
    prefix = f"{int(domain)}/{_topic_chunks(topic)}/"
    if not key.startswith(prefix):
        return None
    rest = key[len(prefix):].split("/")
    if len(rest) != 2:
        return None
    return rest[0], rest[1]


def _node_parts(domain: int, zid: str, node_id: int, entity_id: int, kind: str,
                name: str, namespace: str, enclave: str) -> list[str]:
    if not name or "/" in name:
        raise ValueError(f"node name: a non-empty name without '/', got {name!r}")
    if not namespace.startswith("/"):
        raise ValueError(f"namespace: must start with '/', got {namespace!r}")
    return [ADMIN_SPACE, str(int(domain)), zid, str(int(node_id)), str(int(entity_id)), kind,
            mangle(enclave), mangle(namespace), mangle(name)]


def node_token(domain: int, zid: str, node_id: int, name: str, namespace: str = "/",
               enclave: str = "/") -> str:
    """A node's liveliness token: ``@ros2_lv/0/<zid>/0/0/NN/%/%/probavoid``."""
    return "/".join(_node_parts(domain, zid, node_id, node_id, "NN", name, namespace, enclave))


def endpoint_token(kind: str, domain: int, zid: str, node_id: int, entity_id: int,
                   name: str, topic: str, typename: str, type_hash: str, qos: QoS,
                   namespace: str = "/", enclave: str = "/") -> str:
    """A publisher's (``kind="MP"``) or subscription's (``"MS"``) liveliness token:
    ``@ros2_lv/0/<zid>/0/3/MP/%/%/probavoid/%cmd_vel/geometry_msgs::msg::dds_::Twist_/
    RIHS01_.../::,10:,:,:,,`` (the topic as given, with its leading ``/``, mangled)."""
    if kind not in ("MP", "MS"):
        raise ValueError(f"kind: 'MP' (publisher) or 'MS' (subscription), got {kind!r}")
    full = topic if topic.startswith("/") else "/" + topic
    _topic_chunks(full)
    parts = _node_parts(domain, zid, node_id, entity_id, kind, name, namespace, enclave)
    return "/".join([*parts, mangle(full), dds_type_name(typename), type_hash,
                     qos_keyexpr(qos)])


def gid(token: str) -> bytes:
    """16 bytes that identify the entity whose liveliness token is ``token`` (rmw_zenoh:
    XXH3-128 of it; here BLAKE2b-128 — see the module docstring)."""
    return hashlib.blake2b(token.encode(), digest_size=_GID_SIZE).digest()


class BadAttachment(ValueError):
    """Bytes that are not a current rmw_zenoh attachment."""


@dataclass(frozen=True)
class Attachment:
    """What rmw_zenoh attaches to every sample: ``sequence_number`` (from 1, per
    publisher), ``source_timestamp`` (ns since the epoch, at publication) and the
    publisher's ``gid`` (16 bytes)."""

    sequence_number: int
    source_timestamp: int
    gid: bytes

    def encode(self) -> bytes:
        """The 33 bytes ``AttachmentData::serialize_to_zbytes`` writes."""
        if len(self.gid) != _GID_SIZE:
            raise ValueError(f"gid: {_GID_SIZE} bytes, got {len(self.gid)}")
        return _ATTACHMENT.pack(self.sequence_number, self.source_timestamp, _GID_SIZE,
                                bytes(self.gid))

    @classmethod
    def decode(cls, data: bytes | bytearray | memoryview | None) -> Attachment:
        """The attachment in ``data``; :class:`BadAttachment` if it is not one (absent, of
        the pre-2025 key-value layout, truncated or with trailing bytes)."""
        if data is None:
            raise BadAttachment("no attachment")
        raw = bytes(data)
        if len(raw) != ATTACHMENT_SIZE or raw[16] != _GID_SIZE:
            raise BadAttachment(f"not an rmw_zenoh attachment ({len(raw)} bytes)")
        seq, ts, _, g = _ATTACHMENT.unpack(raw)
        return cls(seq, ts, g)


def session_config(
    connect: tuple[str, ...] | list[str] = DEFAULT_CONNECT,
    listen: tuple[str, ...] | list[str] = DEFAULT_LISTEN,
    *,
    mode: str = "peer",
    tls: dict[str, Any] | None = None,
) -> Any:
    """A ``zenoh.Config`` like rmw_zenoh's default session: ``mode`` (``peer``, or
    ``client``, or ``router`` for a stand-in ``rmw_zenohd``), ``connect`` and ``listen``
    endpoints (loopback unless given others), no multicast scouting, timestamping on.
    ``tls`` goes to zenoh unchanged as ``transport/link/tls`` (``root_ca_certificate``,
    ``listen_private_key``, ... — zenoh's names)."""
    import zenoh

    if mode not in ("peer", "client", "router"):
        raise ValueError(f"mode: one of peer, client, router, got {mode!r}")
    cfg = zenoh.Config()
    cfg.insert_json5("mode", json.dumps(mode))
    cfg.insert_json5("connect/endpoints", json.dumps(list(connect)))
    cfg.insert_json5("listen/endpoints", json.dumps(list(listen)))
    cfg.insert_json5("scouting/multicast/enabled", "false")
    cfg.insert_json5("timestamping/enabled", "true")
    if tls:
        cfg.insert_json5("transport/link/tls", json.dumps(tls))
    return cfg
