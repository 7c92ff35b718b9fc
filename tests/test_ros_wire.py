"""rmw_zenoh's wire format, byte for byte (SPEC §7; probavoid.ros.wire cites the sources)."""

from __future__ import annotations

import pytest

pytest.importorskip("zenoh")
pytest.importorskip("rosbags")

from probavoid.ros import messages as m  # noqa: E402
from probavoid.ros import wire  # noqa: E402

TWIST_HASH = "RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a"
ZID = "5e0765ac5cb34ad501e1785b2769eca2"


def test_attachment_is_two_int64_a_length_byte_and_the_16_byte_gid():
    att = wire.Attachment(1, 0x0102030405060708, bytes(range(16)))
    assert att.encode() == bytes.fromhex(
        "0100000000000000"  # sequence number, int64 little-endian
        "0807060504030201"  # source timestamp (ns), int64 little-endian
        "10"  # std::array<uint8_t, 16>: a sequence, LEB128 length 16 first
        "000102030405060708090a0b0c0d0e0f"
    )
    assert len(att.encode()) == wire.ATTACHMENT_SIZE == 33


def test_attachment_matches_zenoh_ext_serialization():
    from zenoh import ZBytes
    from zenoh.ext import Int64, z_deserialize, z_serialize

    gid = bytes(range(100, 116))
    att = wire.Attachment(42, -5, gid)
    expected = z_serialize((Int64(42), Int64(-5), gid)).to_bytes()
    assert att.encode() == expected
    seq, ts, g = z_deserialize(tuple[Int64, Int64, bytes], ZBytes(att.encode()))
    assert (int(seq), int(ts), g) == (42, -5, gid)


def test_attachment_decode_round_trips_and_refuses_other_layouts():
    att = wire.Attachment(7, 1_700_000_000_000_000_000, bytes(range(16)))
    assert wire.Attachment.decode(att.encode()) == att
    for bad in (None, b"", att.encode()[:-1], att.encode() + b"\x00",
                b"sequence_number" + bytes(18), att.encode()[:16] + b"\x0f" + bytes(16)):
        with pytest.raises(wire.BadAttachment):
            wire.Attachment.decode(bad)


def test_topic_key_expression_is_domain_topic_dds_type_and_hash():
    assert m.type_hash(m.TWIST_TYPE) == TWIST_HASH
    assert wire.dds_type_name("geometry_msgs/msg/Twist") == "geometry_msgs::msg::dds_::Twist_"
    assert wire.ros_type_name("nav_msgs::msg::dds_::Odometry_") == "nav_msgs/msg/Odometry"
    key = wire.topic_keyexpr(0, "/cmd_vel", m.TWIST_TYPE, TWIST_HASH)
    assert key == f"0/cmd_vel/geometry_msgs::msg::dds_::Twist_/{TWIST_HASH}"
    assert wire.topic_keyexpr(3, "/robot1/odom/", m.ODOMETRY_TYPE, "H") == \
        "3/robot1/odom/nav_msgs::msg::dds_::Odometry_/H"
    assert wire.split_topic_keyexpr(key, 0, "/cmd_vel") == (
        "geometry_msgs::msg::dds_::Twist_", TWIST_HASH)
    assert wire.split_topic_keyexpr("0/cmd_vel/extra/T/H", 0, "/cmd_vel") is None
    with pytest.raises(ValueError, match="topic"):
        wire.topic_keyexpr(0, "/a//b", m.TWIST_TYPE, TWIST_HASH)


def test_qos_part_leaves_rmw_zenoh_defaults_empty():
    assert wire.qos_keyexpr(wire.DEFAULT_QOS) == "::,:,:,:,,"
    assert wire.qos_keyexpr(wire.QoS()) == "::,10:,:,:,,"
    assert wire.qos_keyexpr(wire.QoS("best_effort", "transient_local", "keep_all", 5)) == \
        "2:1:2,5:,:,:,,"


def test_liveliness_tokens_of_a_node_and_its_publisher():
    assert wire.node_token(0, ZID, 0, "probavoid") == f"@ros2_lv/0/{ZID}/0/0/NN/%/%/probavoid"
    assert wire.node_token(2, ZID, 4, "nav", "/robot1") == \
        f"@ros2_lv/2/{ZID}/4/4/NN/%/%robot1/nav"
    tok = wire.endpoint_token("MP", 0, ZID, 0, 1, "probavoid", "/cmd_vel", m.TWIST_TYPE,
                              TWIST_HASH, wire.QoS())
    assert tok == (f"@ros2_lv/0/{ZID}/0/1/MP/%/%/probavoid/%cmd_vel/"
                   f"geometry_msgs::msg::dds_::Twist_/{TWIST_HASH}/::,10:,:,:,,")
    sub = wire.endpoint_token("MS", 0, ZID, 0, 2, "probavoid", "/robot1/odom",
                              m.ODOMETRY_TYPE, "H", wire.QoS())
    assert "/MS/%/%/probavoid/%robot1%odom/nav_msgs::msg::dds_::Odometry_/H/" in sub
    assert len(wire.gid(tok)) == 16 and wire.gid(tok) != wire.gid(sub)


def test_session_config_stays_on_loopback_and_passes_tls_through():
    import json

    cfg = wire.session_config()
    assert json.loads(cfg.get_json("listen/endpoints")) == ["tcp/127.0.0.1:0"]
    assert json.loads(cfg.get_json("connect/endpoints")) == ["tcp/127.0.0.1:7447"]
    assert json.loads(cfg.get_json("scouting/multicast/enabled")) is False
    tls = wire.session_config(["tls/127.0.0.1:7447"], [],
                              tls={"root_ca_certificate": "/etc/ca.pem"})
    assert json.loads(tls.get_json("transport/link/tls/root_ca_certificate")) == "/etc/ca.pem"
