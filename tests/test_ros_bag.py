"""rosbag2 episodes, replay and the Foxglove episode file: what a rosbags reader (and an
MCAP reader) finds in them, and what replay writes."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

pytest.importorskip("rosbags")

import probavoid as pa  # noqa: E402
from probavoid.cli import app  # noqa: E402
from probavoid.robot import make_robot_model  # noqa: E402
from probavoid.ros import messages as M  # noqa: E402
from probavoid.ros.bag import EPISODE_KEY, BagEpisode, read_bag, replay_bag, write_episode_bag  # noqa: E402
from probavoid.sim.batch import episode_info  # noqa: E402
from probavoid.world import StaticMap  # noqa: E402

runner = CliRunner()


def _episode(planner: str = "paper", **changes):
    sc = dataclasses.replace(pa.paper_scenario("random"), **changes)
    result = pa.simulate(sc, planner, seed=3)
    ran = pa.make_planner(planner)
    ran.reset(episode_info(sc, result.tracks))
    return sc, result, ran


@pytest.fixture(scope="module")
def paper_bag(tmp_path_factory):
    sc, result, ran = _episode()
    path = tmp_path_factory.mktemp("bags") / "ep"
    counts = write_episode_bag(path, result, sc, ran)
    return sc, result, path, counts


def _plain_rosbags_read(path: Path) -> tuple[dict, dict, dict]:
    """The bag as a user reads it: rosbags' Reader and Jazzy store, the bag's own types
    (spencer) registered from the definitions it carries. ``{topic: [(t_ns, msg)]}``,
    ``{topic: type}``, ``custom_data``."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    msgs: dict[str, list] = {}
    with Reader(path) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        for c in reader.connections:
            if c.msgtype not in store.types:
                store.register(get_types_from_msg(c.msgdef.data, c.msgtype))
            assert c.digest == M.type_hash(c.msgtype)  # the RIHS01 hash ROS 2 gives it
        for conn, t, raw in reader.messages():
            msgs.setdefault(conn.topic, []).append((t, store.deserialize_cdr(raw, conn.msgtype)))
        custom = reader.storage.metadata.custom or {}
    return msgs, types, custom


def test_episode_bag_reads_back_with_plain_rosbags_equal_to_the_episode(paper_bag):
    sc, result, path, counts = paper_bag
    assert (path / "metadata.yaml").is_file() and list(path.glob("*.mcap"))
    msgs, types, custom = _plain_rosbags_read(path)
    assert types == {
        "/goal_pose": M.GOAL_TYPE, "/odom": M.ODOMETRY_TYPE,
        "/tracked_persons": M.TRACKED_PERSONS_TYPE, "/prediction_regions": M.MARKER_ARRAY_TYPE,
        "/cmd_vel": M.TWIST_TYPE,
    }
    n = result.steps + 1
    assert counts == {"/goal_pose": 1, "/odom": n, "/tracked_persons": n,
                      "/prediction_regions": n, "/cmd_vel": n - 1}
    dt = sc.dt
    odom = msgs["/odom"]
    assert [t for t, _ in odom] == [round(i * dt * 1e9) for i in range(n)]
    stamps = [M.stamp_seconds(m.header.stamp) for _, m in odom]
    np.testing.assert_allclose(stamps, np.arange(n) * dt, atol=1e-9)
    pos = np.array([[m.pose.pose.position.x, m.pose.pose.position.y] for _, m in odom])
    np.testing.assert_allclose(pos, result.robot, rtol=0, atol=1e-12)
    tr = result.tracks
    for i, (_, m) in enumerate(msgs["/tracked_persons"]):
        here = np.flatnonzero(tr.present[i])
        assert [tk.track_id for tk in m.tracks] == here.tolist()
        got = np.array([[tk.pose.pose.position.x, tk.pose.pose.position.y] for tk in m.tracks])
        np.testing.assert_allclose(got.reshape(-1, 2), tr.positions[i, here], atol=1e-12)
    (_, goal), = msgs["/goal_pose"]
    np.testing.assert_allclose([goal.pose.position.x, goal.pose.position.y], sc.goal)
    cmd = np.array([[m.linear.x, m.linear.y, m.angular.z] for _, m in msgs["/cmd_vel"]])
    np.testing.assert_allclose(cmd[:, :2], np.diff(result.robot, axis=0) / dt, atol=1e-12)
    assert np.all(cmd[:, 2] == 0)  # a holonomic robot does not turn: heading 0
    meta = BagEpisode.from_json(custom[EPISODE_KEY])
    assert (meta.dt, meta.speed, meta.planner, meta.seed) == (sc.dt, sc.robot_speed, "paper", 3)


def test_episode_bag_schema_carries_the_spencer_definition(paper_bag):
    from mcap.reader import make_reader

    _, _, path, _ = paper_bag
    with next(path.glob("*.mcap")).open("rb") as f:
        summary = make_reader(f).get_summary()
    schemas = {s.name: s for s in summary.schemas.values()}
    spencer = schemas["spencer_tracking_msgs/msg/TrackedPersons"]
    assert spencer.encoding == "ros2msg"
    assert b"MSG: spencer_tracking_msgs/TrackedPerson\n" in spencer.data
    assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}


def test_unicycle_bag_records_heading_and_the_applied_v_omega_and_replays(tmp_path):
    model = make_robot_model("unicycle", v_max=0.5, w_max=1.0)
    sc, result, ran = _episode(robot_model=model)
    write_episode_bag(tmp_path / "uni", result, sc, ran)
    msgs = read_bag(tmp_path / "uni")
    yaw = [M.read_odometry(m).yaw for _, m in msgs["/odom"]]
    np.testing.assert_allclose(np.unwrap(yaw), np.unwrap(result.states[:, 2]), atol=1e-9)
    cmd = np.array([[m.linear.x, m.angular.z] for _, m in msgs["/cmd_vel"]])
    np.testing.assert_allclose(cmd, result.states[1:, 3:5], atol=1e-12)
    s = replay_bag(tmp_path / "uni", tmp_path / "uni2", "paper")
    assert s.kinematics == "unicycle" and s.commands == result.steps + 1
    out = np.array([[m.linear.x, m.linear.y, m.angular.z]
                    for _, m in read_bag(tmp_path / "uni2")["/cmd_vel"]])
    assert np.all(np.isfinite(out)) and np.all(out[:, 1] == 0)
    assert np.all(np.abs(out[:, 0]) <= 0.5 + 1e-9) and np.all(np.abs(out[:, 2]) <= 1.0 + 1e-9)


def test_replay_with_the_recording_planner_reproduces_its_commands(paper_bag, tmp_path):
    sc, result, path, _ = paper_bag
    s = replay_bag(path, tmp_path / "again", "paper")
    n = result.steps + 1
    assert s.commands == n and s.messages_read == {"/goal_pose": 1, "/odom": n,
                                                   "/tracked_persons": n}
    assert (s.bad_messages, s.non_finite_commands, s.before_goal) == (0, 0, 0)
    before, after = read_bag(path), read_bag(tmp_path / "again")
    old = np.array([[m.linear.x, m.linear.y] for _, m in before["/cmd_vel"]])
    new = np.array([[m.linear.x, m.linear.y] for _, m in after["/cmd_vel"]])
    assert [t for t, _ in after["/cmd_vel"]] == [t for t, _ in before["/odom"]]
    np.testing.assert_allclose(new[:-1], old, atol=1e-9)  # one command per step, the same
    assert len(after["/prediction_regions"]) == n


def test_replay_copies_the_inputs_byte_for_byte(paper_bag, tmp_path):
    from rosbags.rosbag2 import Reader

    _, _, path, _ = paper_bag
    replay_bag(path, tmp_path / "copy", "straight")

    def raw(p: Path) -> dict:
        with Reader(p) as r:
            keep = [c for c in r.connections if c.topic in ("/odom", "/tracked_persons",
                                                             "/goal_pose")]
            return {(c.topic, t): bytes(d) for c, t, d in r.messages(connections=keep)}

    assert raw(path) == raw(tmp_path / "copy")


def test_replay_of_another_planner_writes_finite_commands_in_base_link(paper_bag, tmp_path):
    _, result, path, _ = paper_bag
    s = replay_bag(path, tmp_path / "pred", "predictive")
    cmd = np.array([[m.linear.x, m.linear.y, m.angular.z]
                    for _, m in read_bag(tmp_path / "pred")["/cmd_vel"]])
    assert s.commands == result.steps + 1 == len(cmd)
    assert np.all(np.isfinite(cmd)) and np.all(np.hypot(cmd[:, 0], cmd[:, 1]) <= 0.5 + 1e-9)


def _bag_with(path: Path, topics: dict) -> None:
    from rosbags.rosbag2 import StoragePlugin, Writer

    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        for topic, (typename, msg) in topics.items():
            c = w.add_connection(topic, typename, typestore=M.typestore())
            w.write(c, 0, M.encode(msg, typename))


def test_replay_bad_inputs_are_value_errors_naming_them(paper_bag, tmp_path):
    _, _, path, _ = paper_bag
    with pytest.raises(ValueError, match="does not exist"):
        replay_bag(tmp_path / "nothing", tmp_path / "o1")
    (tmp_path / "plain").mkdir()
    with pytest.raises(ValueError, match="not a rosbag2 directory"):
        replay_bag(tmp_path / "plain", tmp_path / "o2")
    with pytest.raises(ValueError, match="exists already"):
        replay_bag(path, path)
    odom = (M.ODOMETRY_TYPE, M.odometry_msg(0.0, 0, 0, 0, 0, 0))
    goal = (M.GOAL_TYPE, M.pose_stamped_msg(0.0, 1.0, 1.0))
    _bag_with(tmp_path / "nopeople", {"/odom": odom, "/goal_pose": goal})
    with pytest.raises(ValueError, match="no people"):
        replay_bag(tmp_path / "nopeople", tmp_path / "o3")
    people = (M.TRACKED_PERSONS_TYPE, M.tracked_persons_msg(0.0, [1], [[2.0, 2.0]]))
    _bag_with(tmp_path / "noodom", {"/tracked_persons": people, "/goal_pose": goal})
    with pytest.raises(ValueError, match="no odometry"):
        replay_bag(tmp_path / "noodom", tmp_path / "o4")
    _bag_with(tmp_path / "foreign", {"/odom": odom, "/tracked_persons": people, "/goal_pose": goal})
    with pytest.raises(ValueError, match="--speed"):  # not ours: its speed is unknown
        replay_bag(tmp_path / "foreign", tmp_path / "o5", dt=0.25)
    s = replay_bag(tmp_path / "foreign", tmp_path / "o6", dt=0.25, speed=0.5)
    assert s.commands == 1
    assert not any((tmp_path / f"o{i}").exists() for i in range(1, 6))


def _varint(buf: bytes, i: int) -> tuple[int, int]:
    value = shift = 0
    while True:
        b = buf[i]
        value |= (b & 0x7F) << shift
        i += 1
        shift += 7
        if b < 0x80:
            return value, i


def _fields(buf: bytes) -> list[tuple[int, bytes]]:
    """The length-delimited fields of a protobuf message ``[(field number, bytes)]`` (the
    others skipped) — decoded by hand: the test needs no protobuf package."""
    out, i = [], 0
    while i < len(buf):
        key, i = _varint(buf, i)
        wire = key & 7
        if wire == 2:
            n, i = _varint(buf, i)
            out.append((key >> 3, buf[i:i + n]))
            i += n
        elif wire == 0:
            _, i = _varint(buf, i)
        elif wire in (1, 5):
            i += 8 if wire == 1 else 4
        else:
            raise AssertionError(f"wire type {wire}")
    return out


def _scene_updates(path: Path) -> list[tuple[int, list[tuple[int, bytes]]]]:
    """Each message of the Foxglove file: its log time and the fields of its
    ``SceneUpdate`` (1: deletions, 2: entities)."""
    from mcap.reader import make_reader

    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        (channel,) = summary.channels.values()
        assert channel.topic == "/scene"
        assert summary.schemas[channel.schema_id].name == "foxglove.SceneUpdate"
        return [(m.log_time, _fields(m.data)) for _, _, m in reader.iter_messages()]


def _entity_ids(update: list[tuple[int, bytes]]) -> list[str]:
    """The ids (field 3 of a ``SceneEntity``) of an update's entities."""
    return [dict(_fields(body))[3].decode() for num, body in update if num == 2]


def test_foxglove_file_has_one_scene_update_per_sample_with_every_entity(tmp_path):
    from probavoid.ros.foxglove_scene import write_episode_mcap

    walls = StaticMap(segments=[[[-2.0, -1.0], [-2.0, 1.0]]], circles=[[0.0, -3.0, 0.2]])
    sc, result, ran = _episode(static=walls)
    n = write_episode_mcap(tmp_path / "ep.mcap", result, sc, ran)
    updates = _scene_updates(tmp_path / "ep.mcap")
    assert n == len(updates) == result.steps + 1
    tr = result.tracks
    for i, (log_time, update) in enumerate(updates):
        assert log_time == round(i * sc.dt * 1e9)
        people = np.flatnonzero(tr.present[i]).tolist()
        ids = _entity_ids(update)
        assert sorted(ids) == sorted(["goal", "robot", "robot_path", "walls",
                                      *(f"person/{j}" for j in people),
                                      *(f"region/{j}" for j in people)])
    with pytest.raises(ValueError, match="exists already"):
        write_episode_mcap(tmp_path / "ep.mcap", result, sc, ran)


def test_cli_run_bag_then_replay_then_errors_exit_2(tmp_path):
    bag, again = tmp_path / "out" / "ep", tmp_path / "out" / "ep2"
    res = runner.invoke(app, ["run", "--pattern", "random", "--planner", "paper", "--seed", "3",
                              "--bag", str(bag), "--mcap", str(tmp_path / "ep.mcap"), "--json"])
    assert res.exit_code == 0, res.output
    steps = json.loads(res.stdout)["steps"]
    res = runner.invoke(app, ["replay", str(bag), "--planner", "paper", "--out", str(again),
                              "--json"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert d["commands"] == steps + 1 and d["messages_read"]["/odom"] == steps + 1
    assert read_bag(again)["/cmd_vel"]
    for args, message in [
        (["run", "--bag", str(bag)], "--bag: "),
        (["run", "--mcap", str(tmp_path / "ep.mcap")], "--mcap: "),
        (["replay", str(tmp_path / "none"), "--out", str(tmp_path / "x")], "does not exist"),
        (["replay", str(bag), "--out", str(again)], "--out: "),
        (["replay", str(bag), "--out", str(tmp_path / "x"), "--goal", "1"], "--goal: "),
        (["replay", str(bag), "--out", str(tmp_path / "x"), "--speed", "-1"], "--speed: "),
    ]:
        res = runner.invoke(app, args)
        assert res.exit_code == 2, (args, res.output)
        lines = res.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0]
    assert not (tmp_path / "x").exists()


def test_cli_bench_bag_writes_one_bag_per_planner_and_seed(tmp_path):
    res = runner.invoke(app, ["bench", "--suite", "paper", "--pattern", "random", "--planners",
                              "straight,paper", "--episodes", "2", "--bag",
                              str(tmp_path / "bags"), "--json", "--workers", "1"])
    assert res.exit_code == 0, res.output
    found = sorted(str(p.parent.relative_to(tmp_path / "bags"))
                   for p in (tmp_path / "bags").rglob("metadata.yaml"))
    assert found == ["paper/random/0", "paper/random/1", "straight/random/0",
                     "straight/random/1"]
    msgs = read_bag(tmp_path / "bags" / "paper" / "random" / "1")
    assert msgs["/cmd_vel"] and math.isfinite(msgs["/cmd_vel"][0][1].linear.x)
    res = runner.invoke(app, ["bench", "--pattern", "random", "--planners", "paper",
                              "--episodes", "1", "--bag", str(tmp_path / "bags")])
    assert res.exit_code == 2 and "--bag: " in res.stderr
