"""ROS 2 messages without ROS: round trips, type hashes, and untrusted input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("rosbags")

from probavoid.ros import messages as m  # noqa: E402


def test_twist_type_hash_is_ros2_jazzys():
    # geometry_msgs/msg/Twist as `ros2 topic info -v` prints it on Jazzy.
    assert m.type_hash(m.TWIST_TYPE) == (
        "RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a"
    )


def test_spencer_tracked_persons_is_registered_with_its_own_hash():
    h = m.type_hash(m.TRACKED_PERSONS_TYPE)
    assert h.startswith("RIHS01_") and len(h) == 7 + 64
    assert h != m.type_hash(m.POSE_ARRAY_TYPE)


def test_cdr_payload_has_the_little_endian_encapsulation_header():
    data = m.encode(m.twist_msg(0.5, -0.25), m.TWIST_TYPE)
    assert data[:4] == b"\x00\x01\x00\x00"
    assert len(data) == 4 + 6 * 8
    assert np.frombuffer(data[4:], "<f8").tolist() == [0.5, 0.0, 0.0, 0.0, 0.0, -0.25]


def test_people_round_trip():
    msg = m.tracked_persons_msg(12.25, [3, 7], [[1.0, 2.0], [-3.5, 4.0]], [[0.5, 0], [0, 0]])
    people = m.read_people(m.decode(m.encode(msg, m.TRACKED_PERSONS_TYPE),
                                    m.TRACKED_PERSONS_TYPE), m.TRACKED_PERSONS_TYPE)
    assert people.t == 12.25 and people.frame_id == "odom" and people.ids == [3, 7]
    np.testing.assert_array_equal(people.positions, [[1.0, 2.0], [-3.5, 4.0]])
    arr = m.read_people(m.pose_array_msg(1.0, [[1.0, 1.0]]), m.POSE_ARRAY_TYPE)
    assert arr.ids == [0]


@settings(max_examples=50, deadline=None)
@given(x=st.floats(-100, 100), y=st.floats(-100, 100), yaw=st.floats(-3.1, 3.1),
       v=st.floats(-2, 2), w=st.floats(-2, 2))
def test_odometry_round_trip(x, y, yaw, v, w):
    msg = m.odometry_msg(3.5, x, y, yaw, v, w)
    odom = m.read_odometry(m.decode(m.encode(msg, m.ODOMETRY_TYPE), m.ODOMETRY_TYPE))
    assert (odom.x, odom.y, odom.v, odom.omega) == (x, y, v, w)
    assert math.isclose(odom.yaw, yaw, abs_tol=1e-9)
    assert (odom.frame_id, odom.child_frame_id) == ("odom", "base_link")


def test_nan_pose_is_a_bad_message_of_kind_non_finite():
    with pytest.raises(m.BadMessage) as err:
        m.read_people(m.tracked_persons_msg(0.0, [1], [[math.nan, 0.0]]), m.TRACKED_PERSONS_TYPE)
    assert err.value.kind == "non_finite"
    with pytest.raises(m.BadMessage) as err:
        m.read_goal(m.pose_stamped_msg(0.0, math.inf, 0.0))
    assert err.value.kind == "non_finite"


def test_a_wrong_type_is_a_bad_message_of_kind_type():
    with pytest.raises(m.BadMessage) as err:
        m.read_people(m.twist_msg(0, 0), m.TWIST_TYPE)
    assert err.value.kind == "type"


@settings(max_examples=300, deadline=None)
@given(data=st.binary(max_size=300),
       typename=st.sampled_from([m.ODOMETRY_TYPE, m.TRACKED_PERSONS_TYPE, m.GOAL_TYPE,
                                 m.POSE_ARRAY_TYPE, m.TWIST_TYPE]))
def test_garbage_is_only_ever_a_bad_message(data, typename):
    try:
        m.decode(data, typename)
    except m.BadMessage as exc:
        assert exc.kind == "decode"


def test_truncated_payload_is_a_decode_error():
    data = m.encode(m.odometry_msg(1.0, 1, 2, 0.3, 0.1, 0.0), m.ODOMETRY_TYPE)
    with pytest.raises(m.BadMessage) as err:
        m.decode(data[: len(data) // 2], m.ODOMETRY_TYPE)
    assert err.value.kind == "decode"


def test_region_markers_are_the_k_sigma_ellipses():
    # covariance with sigma 0.2 along the diagonal x = y and 0.1 across it
    rot = np.array([[1, -1], [1, 1]]) / math.sqrt(2)
    cov = rot @ np.diag([0.04, 0.01]) @ rot.T
    msg = m.region_markers_msg(2.0, [[1.0, 2.0]], [cov], k=2.0)
    out = m.decode(m.encode(msg, m.MARKER_ARRAY_TYPE), m.MARKER_ARRAY_TYPE)
    assert [mk.action for mk in out.markers] == [3, 0]  # DELETEALL, then the region
    mk = out.markers[1]
    assert (mk.pose.position.x, mk.pose.position.y) == (1.0, 2.0)
    assert math.isclose(mk.scale.x, 0.8) and math.isclose(mk.scale.y, 0.4)
    yaw = m.yaw_of(mk.pose.orientation)
    assert math.isclose(abs(math.cos(yaw - math.pi / 4)), 1.0, abs_tol=1e-9)


def _people_outcome(fn, data, typename):
    try:
        p = fn(data, typename)
    except m.BadMessage as exc:
        return ("bad", exc.kind)
    return (p.t, p.frame_id, p.ids, p.positions.tolist())


def _by_rosbags(data, typename):
    return m.read_people(m.decode(data, typename), typename)


_coord = st.floats(allow_nan=True, allow_infinity=True, width=64)


@settings(max_examples=150, deadline=None)
@given(
    typename=st.sampled_from(m.PEOPLE_TYPES),
    frame=st.text(max_size=12),
    t=st.floats(0, 2e9),
    ids=st.lists(st.integers(0, 2**64 - 1), max_size=25),
    coords=st.lists(st.tuples(_coord, _coord), min_size=25, max_size=25),
    cut=st.integers(-40, 40),
    flip=st.tuples(st.integers(0, 10**6), st.integers(0, 255)),
)
def test_people_read_in_place_agree_with_rosbags(typename, frame, t, ids, coords, cut, flip):
    # Valid frames of any size and frame id, then the same bytes cut short, lengthened or
    # with one byte changed: the in-place reader and rosbags give the same frame or the same
    # kind of BadMessage.
    pos = coords[: len(ids)]
    if typename == m.TRACKED_PERSONS_TYPE:
        msg = m.tracked_persons_msg(t, ids, np.array(pos).reshape(-1, 2), frame_id=frame)
    else:
        msg = m.pose_array_msg(t, np.array(pos).reshape(-1, 2), frame_id=frame)
    data = m.encode(msg, typename)
    variants = [data, data[:cut] if cut < 0 else data + bytes(cut)]
    changed = bytearray(data)
    changed[flip[0] % len(data)] = flip[1]
    variants.append(bytes(changed))
    for raw in variants:
        assert _people_outcome(m.decode_people, raw, typename) == \
            _people_outcome(_by_rosbags, raw, typename)


def test_people_read_in_place_handles_the_common_frame_without_rosbags(monkeypatch):
    raw = m.encode(m.tracked_persons_msg(3.5, [4, 9], [[1.0, 2.0], [3.0, -4.0]]),
                   m.TRACKED_PERSONS_TYPE)

    def no_rosbags(*args):
        raise AssertionError("fell back to rosbags")

    monkeypatch.setattr(m, "decode", no_rosbags)
    p = m.decode_people(raw, m.TRACKED_PERSONS_TYPE)
    assert (p.t, p.frame_id, p.ids, p.positions.tolist()) == \
        (3.5, "odom", [4, 9], [[1.0, 2.0], [3.0, -4.0]])
    with pytest.raises(m.BadMessage) as exc:
        m.decode_people(raw, m.POSE_ARRAY_TYPE.replace("Pose", "Posse"))
    assert exc.value.kind == "type"
