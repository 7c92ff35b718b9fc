"""Fuzzing the two loaders of user files: over 10,000 generated inputs, no exception escapes
but the documented one (a one-line ScenarioError / DataError), and what loads is right.

The inputs are mutations of valid files drawn from a seeded generator (deterministic in
CI, fast): structural mutations of scenario mappings serialised as YAML or JSON, raw text
mutations of YAML, TOML and JSON files, and row/token/byte mutations of ETH/UCY files.
"""

from __future__ import annotations

import copy
import json
import random
import shutil
import tempfile
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from probavoid.data.ethucy import DataError, load_ethucy
from probavoid.scenarios.file import ScenarioError, ScenarioSpec, parse_scenario, parse_text

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
N_SCENARIO = 6000
N_ETHUCY = 5000

VALID: list[dict[str, Any]] = [
    {"robot": {"start": [0, 0], "goal": [10, 10]}},
    {
        "name": "multi",
        "dt": 0.5,
        "robot": {"start": [0.0, -4.0], "goal": [0.0, 4.0], "radius": 0.3, "speed": 1.0},
        "limits": {"max_steps": 40, "stuck_time_s": 5.0},
        "planner": {"name": "apf", "params": {"c2": 0.01}},
        "obstacles": [
            {"pattern": "random", "start": [3, 0], "heading_deg": 180, "max_speed": 1.2},
            {"pattern": "linear", "start": [-3, 0], "heading_deg": 0, "speed": 0.3},
            {"waypoints": [[1, 1], [2, 2], [1, 3]], "speed": 0.5, "loop": True},
            {"track": [[2, -2], [2, -1.5], [2, -1]], "start_step": 2, "after_end": "vanish"},
        ],
    },
    yaml.safe_load((EXAMPLES / "crossing.yaml").read_text()),
]
TEXTS = [
    ("yaml", (EXAMPLES / "crossing.yaml").read_text()),
    ("toml", (EXAMPLES / "crossing.toml").read_text()),
    ("json", json.dumps(VALID[1], indent=1)),
]
ODD_VALUES: list[Any] = [
    None, True, False, 0, -1, 1, 2.5, -0.0, 1e-320, 1e308, -1e308, 10**400, -(10**30),
    float("nan"), float("inf"), float("-inf"), "", "x", "1.0", "nan", [], [1], [1, 2],
    [1, 2, 3], ["a", "b"], [[0, 0]], [[1, 1], [2, 2]], {}, {"a": 1}, {"pattern": "linear"},
    [float("nan"), 0], [0, float("inf")], "linear", "random", "paper", "straight", "stay",
]
KEYS = ["name", "dt", "robot", "limits", "planner", "obstacles", "start", "goal", "radius",
        "speed", "pattern", "heading_deg", "waypoints", "track", "params", "max_steps",
        "time_s", "loop", "after_end", "start_step", "colour", "c1", "k", "window"]


def _containers(node: Any, out: list[Any]) -> list[Any]:
    if isinstance(node, dict | list):
        out.append(node)
        for v in node.values() if isinstance(node, dict) else node:
            _containers(v, out)
    return out


def _mutate(rng: random.Random, data: dict[str, Any]) -> dict[str, Any]:
    data = copy.deepcopy(data)
    for _ in range(rng.randint(1, 4)):
        box = rng.choice(_containers(data, []))
        op = rng.random()
        if isinstance(box, dict):
            if box and op < 0.3:
                del box[rng.choice(list(box))]
            elif box and op < 0.8:
                box[rng.choice(list(box))] = copy.deepcopy(rng.choice(ODD_VALUES))
            else:
                box[rng.choice(KEYS)] = copy.deepcopy(rng.choice(ODD_VALUES + VALID[1:2]))
        else:
            if box and op < 0.3:
                del box[rng.randrange(len(box))]
            elif box and op < 0.7:
                box[rng.randrange(len(box))] = copy.deepcopy(rng.choice(ODD_VALUES))
            elif box:
                box.append(copy.deepcopy(rng.choice(box)))
            else:
                box.append(copy.deepcopy(rng.choice(ODD_VALUES)))
    return data


def _mutate_text(rng: random.Random, text: str) -> str:
    chars = list(text)
    for _ in range(rng.randint(1, 5)):
        op = rng.random()
        i = rng.randrange(len(chars) + 1)
        if op < 0.35 and chars:
            del chars[min(i, len(chars) - 1)]
        elif op < 0.7:
            chars.insert(i, rng.choice("[]{}:,-#'\"\n\t =.0123456789eE\\&*!|>?%@`\x00\u00e9"))
        elif chars:
            j = rng.randrange(len(chars))
            chars[min(i, len(chars) - 1)], chars[j] = chars[j], chars[min(i, len(chars) - 1)]
    return "".join(chars)


def _check_loaded(spec: ScenarioSpec) -> None:
    sc = spec.scenario
    assert np.all(np.isfinite(sc.start)) and np.all(np.isfinite(sc.goal))
    assert sc.dt > 0 and sc.max_steps >= 1 and sc.robot_speed > 0 and sc.robot_radius >= 0
    model = spec.model
    assert model is not None
    if (sc.max_steps + 1) * max(1, len(model.obstacles)) <= 20_000:
        tracks = sc.obstacles(0)
        assert tracks.n_samples == sc.max_steps + 1
        assert tracks.n_obstacles == len(model.obstacles)
        assert np.all(np.isfinite(tracks.positions[tracks.present]))
        # no obstacle starts on the robot
        p0 = tracks.present[0]
        d = np.hypot(*(tracks.positions[0, p0] - sc.start).T)
        assert np.all(d >= sc.robot_radius + tracks.radius[p0] - 1e-12)


def _one_scenario(parse: Any) -> str:
    try:
        spec = parse()
    except ScenarioError as exc:
        msg = str(exc)
        assert msg and "\n" not in msg, msg
        return "error"
    _check_loaded(spec)
    return "ok"


def test_fuzz_the_scenario_loader():
    rng = random.Random(6)
    outcomes = {"ok": 0, "error": 0}
    for i in range(N_SCENARIO):
        kind = i % 3
        if kind < 2:  # a structurally mutated mapping, as YAML or JSON text
            data = _mutate(rng, rng.choice(VALID))
            if kind == 0:
                text = yaml.safe_dump(data, allow_unicode=True)
                outcome = _one_scenario(lambda t=text: parse_text(t, "yaml", "fuzz.yaml"))
            else:
                outcome = _one_scenario(lambda d=data: parse_scenario(d, "fuzz"))
        else:  # raw text mutations of YAML, TOML, JSON files
            fmt, text = rng.choice(TEXTS)
            mutated = _mutate_text(rng, text)
            outcome = _one_scenario(lambda t=mutated, f=fmt: parse_text(t, f, f"fuzz.{f}"))
        outcomes[outcome] += 1
    # The generator reaches both sides: valid files and every kind of invalid one.
    assert outcomes["ok"] > 200 and outcomes["error"] > 2000, outcomes


@settings(max_examples=300, deadline=None)
@given(
    data=st.recursive(
        st.none() | st.booleans() | st.floats() | st.integers() | st.text(max_size=5),
        lambda children: st.lists(children, max_size=4)
        | st.dictionaries(st.sampled_from(KEYS), children, max_size=4),
        max_leaves=12,
    )
)
def test_any_parsed_value_is_a_scenario_or_a_one_line_error(data):
    _one_scenario(lambda: parse_scenario(data, "h"))


# --- ETH/UCY -----------------------------------------------------------------------------------

TOKENS = ["nan", "inf", "-inf", "1e30", "1e400", "abc", "0x10", "1.5", "-0", "1_0", "\u0661",
          "9223372036854775808", "1e18", "-3", "+5", ".5", "5.", "1,5", "0.0.1", "", "#"]


def _valid_rows(rng: random.Random) -> list[list[str]]:
    rows = []
    for ped in range(1, rng.randint(2, 5)):
        start = rng.randrange(0, 60, 10)
        for f in range(rng.randint(1, 8)):
            x, y = rng.uniform(-20, 20), rng.uniform(-20, 20)
            rows.append([str(start + 10 * f), str(ped), f"{x:.3f}", f"{y:.3f}"])
    rng.shuffle(rows)
    return rows


def _mutate_rows(rng: random.Random, rows: list[list[str]]) -> bytes:
    rows = [list(r) for r in rows]
    for _ in range(rng.randint(0, 3)):
        op = rng.random()
        r = rng.randrange(len(rows))
        if op < 0.25 and rows[r]:
            rows[r][rng.randrange(len(rows[r]))] = rng.choice(TOKENS)  # text in a number field
        elif op < 0.35 and rows[r]:
            del rows[r][rng.randrange(len(rows[r]))]  # a missing column
        elif op < 0.45:
            rows[r].append(rng.choice(TOKENS[:8]))  # an extra column
        elif op < 0.55:
            rows.append(list(rows[r]))  # a duplicate (frame, id)
        elif op < 0.7 and len(rows) > 1:
            del rows[r]  # a gap
        elif op < 0.8 and rows[r] and rows[r][0].isdigit():
            rows[r][0] = str(int(rows[r][0]) + rng.choice([5, 20, 10**6]))  # off-grid, far
        elif op < 0.9:
            rows.insert(r, [rng.choice(["", "# comment", "   "])])
        else:
            rows[r] = [rows[r][0] + rng.choice(["\t", "  ", ""])] + rows[r][1:]
    sep = rng.choice(["\n", "\r\n"])
    data = (sep.join(" ".join(r) for r in rows) + rng.choice([sep, ""])).encode()
    if rng.random() < 0.05:
        data = b"\xef\xbb\xbf" + data  # a byte-order mark
    if rng.random() < 0.05:
        i = rng.randrange(len(data) + 1)
        data = data[:i] + bytes([rng.randrange(256)]) + data[i:]
    return data


def _rows_of(data: bytes) -> list[tuple[int, float, float, float]]:
    """An independent reading of a file the loader accepted (to check it read it right)."""
    out = []
    for line in data.decode("utf-8-sig").splitlines():
        s = line.strip()
        if s and not s.startswith("#"):
            f, i, x, y = (float(t) for t in s.split())
            out.append((int(f), i, x, y))
    return out


def test_fuzz_the_ethucy_loader(tmp_path: Path):
    rng = random.Random(7)
    # Rewriting one file thousands of times is slow on some disks (ext4 flushes a file
    # truncated and rewritten); memory-backed /dev/shm when there is one.
    shm = Path("/dev/shm")
    where = Path(tempfile.mkdtemp(dir=shm)) if shm.is_dir() else tmp_path
    try:
        _fuzz_ethucy(rng, where / "peds.txt")
    finally:
        if where != tmp_path:
            shutil.rmtree(where, ignore_errors=True)


def _fuzz_ethucy(rng: random.Random, path: Path) -> None:
    outcomes = {"ok": 0, "error": 0}
    for _ in range(N_ETHUCY):
        data = _mutate_rows(rng, _valid_rows(rng))
        path.write_bytes(data)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)  # frame steps other than 10
                rec = load_ethucy(path)
        except DataError as exc:
            msg = str(exc)
            assert msg.startswith("peds.txt") and "\n" not in msg, msg
            outcomes["error"] += 1
            continue
        outcomes["ok"] += 1
        # What loaded is exactly the file's rows: nothing dropped, invented or merged.
        got = sorted(
            (int(f), float(t.ped_id), float(p[0]), float(p[1]))
            for t in rec.tracks
            for f, p in zip(t.frames, t.positions, strict=True)
        )
        assert got == sorted(_rows_of(data))
        for t in rec.tracks:  # every track uninterrupted; gaps split tracks
            assert np.all(np.diff(t.frames) == rec.frame_step)
            assert np.all(np.isfinite(t.positions))
        starts = [(t.start_frame, float(t.ped_id)) for t in rec.tracks]
        assert starts == sorted(starts)
        if (rec.last_frame - rec.first_frame) // rec.frame_step < 10_000:
            _, pos, present = rec.positions_by_frame()
            assert np.all(np.isfinite(pos[present])) and present.sum() == rec.num_rows
    assert outcomes["ok"] > 500 and outcomes["error"] > 500, outcomes
    assert N_SCENARIO + N_ETHUCY >= 10_000
