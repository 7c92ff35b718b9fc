"""The ``probavoid ros`` node: its configuration, its controller (untrusted input, zero on
stale data and at the goal) and, end to end on 127.0.0.1, the node driving a simulated
crowd-suite robot through a Zenoh router while garbage is published."""

from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest

pytest.importorskip("zenoh")
pytest.importorskip("rosbags")

from typer.testing import CliRunner  # noqa: E402

from probavoid.cli import app  # noqa: E402
from probavoid.ros import messages as m  # noqa: E402
from probavoid.ros import wire  # noqa: E402
from probavoid.ros.config import EXAMPLE_YAML, ConfigError, parse_config  # noqa: E402
from probavoid.ros.node import Controller  # noqa: E402

ZID = "0123456789abcdef"


# --- configuration -------------------------------------------------------------------------


def test_example_config_is_the_defaults_and_lives_in_examples(tmp_path):
    import pathlib

    import yaml

    assert parse_config(yaml.safe_load(EXAMPLE_YAML)) == parse_config({})
    shipped = pathlib.Path(__file__).parent.parent / "examples" / "ros.yaml"
    assert shipped.read_text() == EXAMPLE_YAML
    assert parse_config(None).zenoh.listen == ["tcp/127.0.0.1:0"]


@pytest.mark.parametrize(("data", "message"), [
    ({"topics": {"odom": "odom"}}, "config: topics.odom: a ROS topic name"),
    ({"robot": {"limits": {"w_mx": 1.0}}}, "robot.limits.w_mx: not a limit of a unicycle"),
    ({"rates": {"control_hz": 0}}, "rates.control_hz: input should be greater than 0"),
    ({"planner": {"name": "nope"}}, "planner.name: unknown planner 'nope'"),
    ({"timeouts": {"odom": float("nan")}}, "timeouts.odom: input should be a finite number"),
    ({"goal": {"workspace": {"x": [2, 1]}}}, "goal.workspace: x: expected [min, max]"),
    ({"topic": {}}, "topic: unknown key (allowed: node, zenoh, topics"),
])
def test_a_bad_config_is_one_line_naming_the_field(data, message):
    with pytest.raises(ConfigError) as info:
        parse_config(data)
    assert message in str(info.value)
    assert "\n" not in str(info.value)


def test_cli_reports_a_bad_config_in_one_line_with_exit_2(tmp_path):
    bad = tmp_path / "node.yaml"
    bad.write_text("robot:\n  kinematics: tank\n")
    res = CliRunner().invoke(app, ["ros", "run", str(bad)])
    assert res.exit_code == 2
    assert "robot.kinematics" in res.output and len(res.output.strip().splitlines()) == 1
    printed = CliRunner().invoke(app, ["ros", "config"])
    assert printed.exit_code == 0 and printed.output == EXAMPLE_YAML


# --- the controller, without a network -----------------------------------------------------


def _key(topic: str, typename: str) -> str:
    return wire.topic_keyexpr(0, topic, typename, m.type_hash(typename))


ATT = wire.Attachment(1, 0, bytes(16)).encode()


def _feed(ctl: Controller, channel: str, msg, typename: str, now: float, *, topic=None,
          key=None, payload=None, attachment=ATT):
    topic = topic or ctl.inputs[channel][0]
    return ctl.handle(channel, key or _key(topic, typename),
                      payload if payload is not None else m.encode(msg, typename),
                      attachment, now)


def _ready(planner: str = "paper") -> Controller:
    """A controller with odometry, people and a goal 5 m ahead: it is planning."""
    ctl = Controller(parse_config({"planner": {"name": planner}}))
    _feed(ctl, "goal", m.pose_stamped_msg(0.0, 5.0, 0.0), m.GOAL_TYPE, 0.0)
    _feed(ctl, "people", m.tracked_persons_msg(0.0, [1], [[3.0, 3.0]]),
          m.TRACKED_PERSONS_TYPE, 0.0)
    return ctl


def _odom(ctl: Controller, t: float, x: float = 0.0, *, now: float | None = None):
    return _feed(ctl, "odom", m.odometry_msg(t, x, 0.0, 0.0, 0.5, 0.0), m.ODOMETRY_TYPE,
                 t if now is None else now)


@pytest.mark.parametrize(("options", "out"), [
    ({}, {m.TWIST_TYPE, m.MARKER_ARRAY_TYPE}),
    ({"topics": {"cmd_vel_stamped": True, "regions": None,
                 "people_type": "geometry_msgs/msg/PoseArray"}}, {m.TWIST_STAMPED_TYPE}),
])
def test_the_warm_up_passes_every_message_type_of_the_node_through_its_codec(
        monkeypatch, options, out):
    """rosbags builds a type's codec on its first message (14-31 ms here, enough for a late
    first command): the warm-up takes every type the node reads and writes through it."""
    seen: list[tuple[str, ...]] = []
    ctl = Controller(parse_config({"planner": {"name": "paper"}, **options}))
    monkeypatch.setattr(m, "warm_up", lambda *types: seen.append(types))
    ctl.warm_up()
    inputs = {typename for _, typename in ctl.inputs.values()}
    assert len(seen) == 1 and set(seen[0]) == inputs | out
    monkeypatch.undo()
    m.warm_up(*seen[0])  # every one of them has a sample that round-trips


def test_odometry_with_fresh_inputs_gives_a_planned_forward_command():
    ctl = _ready()
    cmd = _odom(ctl, 0.05)
    assert cmd is not None and cmd.reason == "plan" and cmd.v > 0
    assert ctl.stats.dropped == {}


def test_stale_people_or_odometry_command_zero():
    ctl = _ready()
    assert _odom(ctl, 0.1).reason == "plan"
    # people last heard at 0.0; the timeout is 0.5 s
    cmd = _odom(ctl, 0.6, now=0.6)
    assert cmd.is_zero and cmd.reason == "stale_people"
    _feed(ctl, "people", m.tracked_persons_msg(0.7, [1], [[3.0, 3.0]]),
          m.TRACKED_PERSONS_TYPE, 0.7)
    assert _odom(ctl, 0.75).reason == "plan"
    assert ctl.watchdog(1.0) is None  # odometry at 0.75 is fresh
    wd = ctl.watchdog(1.3)
    assert wd is not None and wd.is_zero and wd.reason == "stale_odom"


def test_nothing_is_planned_before_a_goal_and_zero_at_the_goal():
    ctl = Controller(parse_config({"planner": {"name": "paper"}}))
    _feed(ctl, "people", m.tracked_persons_msg(0.0, [], np.zeros((0, 2))),
          m.TRACKED_PERSONS_TYPE, 0.0)
    assert _odom(ctl, 0.05).reason == "no_goal"
    _feed(ctl, "goal", m.pose_stamped_msg(0.0, 1.0, 0.0), m.GOAL_TYPE, 0.06)
    assert _odom(ctl, 0.1, x=0.9).reason == "reached"
    assert ctl.stats.reached == 1


def test_garbage_is_dropped_and_counted_by_kind_and_never_commands():
    ctl = _ready()
    people, goal = ctl.inputs["people"][0], ctl.inputs["goal"][0]
    nan = math.nan
    results = [
        _feed(ctl, "people", None, m.TRACKED_PERSONS_TYPE, 0.1, payload=b"\x00\x01garbage"),
        _feed(ctl, "goal", None, m.GOAL_TYPE, 0.1, payload=b"\x07\x07\x07\x07"),
        _feed(ctl, "goal", m.pose_stamped_msg(0.0, nan, 1.0), m.GOAL_TYPE, 0.1),
        _feed(ctl, "people", m.tracked_persons_msg(0.1, [1], [[math.inf, 0.0]]),
              m.TRACKED_PERSONS_TYPE, 0.1),
        _feed(ctl, "goal", m.pose_stamped_msg(0.0, 1e6, 0.0), m.GOAL_TYPE, 0.1),
        _feed(ctl, "goal", m.pose_stamped_msg(0.0, 1.0, 0.0, frame_id="map"), m.GOAL_TYPE, 0.1),
        _feed(ctl, "people", m.twist_msg(1.0, 0.0), m.TWIST_TYPE, 0.1, topic=people),
        _feed(ctl, "goal", m.pose_stamped_msg(0.0, 1.0, 0.0), m.GOAL_TYPE, 0.1,
              key=_key(goal, m.GOAL_TYPE).rsplit("/", 1)[0] + "/RIHS01_00"),
        _feed(ctl, "goal", m.pose_stamped_msg(0.0, 1.0, 0.0), m.GOAL_TYPE, 0.1,
              attachment=None),
        _feed(ctl, "odom", m.odometry_msg(0.1, nan, 0.0, 0.0, 0.0, 0.0), m.ODOMETRY_TYPE, 0.1),
        _feed(ctl, "odom", None, m.ODOMETRY_TYPE, 0.1, payload=b"\x00\x01\x00\x00\x01"),
    ]
    assert results == [None] * len(results)
    assert dict(ctl.stats.dropped) == {"decode": 3, "non_finite": 3, "out_of_workspace": 1,
                                       "frame": 1, "type": 1, "type_hash": 1, "attachment": 1}
    assert ctl.stats.goals == 1  # only the valid goal of _ready
    assert ctl.odom is None  # no bad odometry was taken


# --- end to end on 127.0.0.1 ---------------------------------------------------------------

class _Spy:
    """An independent Zenoh session on the router: every ``**/cmd_vel/**`` sample and every
    liveliness token."""

    def __init__(self, port: int) -> None:
        import zenoh

        self.session = zenoh.open(wire.session_config([f"tcp/127.0.0.1:{port}"],
                                                      ["tcp/127.0.0.1:0"]))
        self.samples: list[tuple[str, bytes, bytes | None]] = []
        self.tokens: set[str] = set()
        self.lock = threading.Lock()

        def on_cmd(s):
            with self.lock:
                att = s.attachment
                self.samples.append((str(s.key_expr), s.payload.to_bytes(),
                                     None if att is None else att.to_bytes()))

        def on_token(s):
            with self.lock:
                self.tokens.add(str(s.key_expr))

        self.subs = [self.session.declare_subscriber("**/cmd_vel/**", on_cmd),
                     self.session.liveliness().declare_subscriber("@ros2_lv/**", on_token,
                                                                  history=True)]

    def close(self) -> None:
        for s in self.subs:
            s.undeclare()
        self.session.close()


@pytest.fixture
def router():
    from probavoid.ros.demo import free_port, router_process

    port = free_port()
    with router_process(port, reuse=False):
        yield port


def test_node_drives_the_robot_to_its_goal_through_garbage(router):
    from probavoid.ros.demo import run_demo

    spy = _Spy(router)
    try:
        summary = run_demo(seconds=25, port=router, seed=0, garbage=True)
        time.sleep(0.3)  # the shutdown command
    finally:
        spy.close()
    assert summary["reached_goal"] and not summary["collided"], summary
    assert summary["node_exit_code"] == 0
    sent, dropped = summary["garbage_sent"], summary["node_dropped"]
    assert set(sent) == {"decode", "non_finite", "out_of_workspace", "type", "type_hash",
                         "attachment"}
    assert dropped == sent  # every bad sample counted, under its kind
    assert summary["commands"] >= summary["odom_sent"] - 2 > 0
    # the warmed-up node is frozen out of the garbage collector's scans (a full collection
    # of it took 70-80 ms, a late command)
    assert summary["node"]["gc_frozen"] > 0

    # what any Zenoh subscriber on the router saw: rmw_zenoh's key, attachment and CDR
    twist_key = f"0/cmd_vel/geometry_msgs::msg::dds_::Twist_/{m.type_hash(m.TWIST_TYPE)}"
    assert spy.samples and {k for k, _, _ in spy.samples} == {twist_key}
    atts = [wire.Attachment.decode(a) for _, _, a in spy.samples]
    assert [a.sequence_number for a in atts] == list(range(1, len(atts) + 1))
    assert len({a.gid for a in atts}) == 1
    twists = [m.read_twist(m.decode(p, m.TWIST_TYPE), m.TWIST_TYPE) for _, p, _ in spy.samples]
    assert any(v > 0.1 for v, _, _ in twists)
    assert twists[-1] == (0.0, 0.0, 0.0)  # stopped at the goal, and on shutdown

    # the ROS graph: the node and its publisher of cmd_vel, as `ros2 node list` reads them
    node_tokens = [t for t in spy.tokens if t.endswith("/NN/%/%/probavoid")]
    assert len(node_tokens) == 1
    zid = node_tokens[0].split("/")[2]
    assert node_tokens[0] == f"@ros2_lv/0/{zid}/0/0/NN/%/%/probavoid"
    cmd_token = (f"@ros2_lv/0/{zid}/0/1/MP/%/%/probavoid/%cmd_vel/"
                 f"geometry_msgs::msg::dds_::Twist_/{m.type_hash(m.TWIST_TYPE)}/::,10:,:,:,,")
    assert cmd_token in spy.tokens
    assert atts[0].gid == wire.gid(cmd_token)
    subs = {t.split("/")[9] for t in spy.tokens if f"/{zid}/" in t and "/MS/" in t}
    assert subs == {"%odom", "%tracked_persons", "%goal_pose"}


def test_node_stops_the_robot_when_people_go_silent(router):
    from probavoid.ros.demo import run_demo

    silent, timeout = 3.0, 0.5
    summary = run_demo(seconds=6.0, port=router, seed=0, silence_people_after=silent,
                       keep_log=True)
    log = summary["command_log"]
    assert any(v > 0.1 for t, v, _ in log if t < silent)  # it was moving
    late = [(t, v, w) for t, v, w in log if t > silent + timeout + 0.1]
    assert late and all(v == 0.0 and w == 0.0 for _, v, w in late)
    assert summary["node"]["zero_commands"].get("stale_people", 0) >= len(late)
