"""Benchmark suites × planners → one row per episode, and the per-planner table (SPEC §4–5).

Suites:

- ``paper``: the paper's patterns (SPEC §2.1), seeds ``S .. S+N-1`` for each pattern.
- ``crowd``: CrowdSim's circle crossing (SPEC §2.2), seeds ``S .. S+N-1``.
- ``ethucy``: replace-one-pedestrian on ETH/UCY files (SPEC §2.3); the "seed" is the
  index of the replaced pedestrian among the file's eligible ones.

Per planner (``summarize``): rates of the four statuses over all episodes;
``mean_time_s`` and ``mean_path_length`` over the successful episodes (CrowdNav reports
navigation time that way); ``mean_min_clearance`` over all episodes;
``discomfort_frequency`` = discomfort steps / all steps (CrowdNav's "frequency of being
in danger"). The suite's *difficulty* is the collision rate of ``straight``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from probavoid.planners.base import make_planner
from probavoid.sim.batch import simulate_batch
from probavoid.sim.engine import EpisodeResult, simulate
from probavoid.sim.perception import Perception, parse_perception
from probavoid.sim.scenario import ObstacleTracks, Scenario
from probavoid.stats import rate_interval

__all__ = [
    "SUITES",
    "EpisodeSpec",
    "suite_episodes",
    "run_episode",
    "run_bench",
    "bench_rows",
    "summarize",
    "SUMMARY_KEYS",
]

SUITES = ("paper", "crowd", "ethucy", "dense", "doorway")
DEFAULT_EPISODES = {"paper": 100, "crowd": 500, "ethucy": None, "dense": 500, "doorway": 500}
#: Suites whose humans can see the robot (``visible``; the doorway's always do).
VISIBLE_SUITES = ("crowd", "dense", "doorway")
#: Suites that take a number of humans, and its default.
HUMANS_DEFAULT = {"crowd": 5, "doorway": 3}


def robot_model_for(
    kinematics: str | None, limits: dict[str, Any] | None, speed: float, suite: str
) -> Any:
    """The robot model a suite's episodes run with: ``kinematics`` (a name of
    :data:`probavoid.robot.ROBOT_MODELS`; ``None``: the suite's own, holonomic but for the
    doorway's unicycle) with the suite's speed and turn limits unless ``limits`` give them
    (:data:`probavoid.robot.models` field names, e.g. ``{"w_max": 1.0}``). ``None`` for a
    holonomic robot without limits (the planner's output is the next position)."""
    from probavoid.robot import ROBOT_MODELS, default_limits, make_robot_model

    name = kinematics or ("unicycle" if suite == "doorway" else "holonomic")
    if name not in ROBOT_MODELS:
        raise ValueError(
            f"kinematics: unknown robot model {name!r} (known: {', '.join(ROBOT_MODELS)})"
        )
    limits = dict(limits or {})
    if name == "holonomic":
        if limits:
            raise ValueError(
                f"robot.{next(iter(limits))}: a holonomic robot has no limits but its speed"
            )
        return None
    return make_robot_model(name, **{**default_limits(name, speed), **limits})


def suite_planner_defaults(suite: str, planner: str) -> dict[str, Any]:
    """Parameters a suite's protocol gives a peer planner (the command line's override
    them): the dense suite's ``orca`` is CrowdNav++'s ORCA robot."""
    if suite == "dense" and planner == "orca":
        from probavoid.scenarios.dense import ORCA_ROBOT

        return dict(ORCA_ROBOT)
    return {}
SUMMARY_KEYS = (
    "episodes",
    "success_rate",
    "collision_rate",
    "first_sight_collision_rate",
    "timeout_rate",
    "stuck_rate",
    "mean_time_s",
    "mean_path_length",
    "mean_min_clearance",
    "discomfort_frequency",
    "success_ci95",
    "collision_ci95",
    "timeout_ci95",
    "stuck_ci95",
)
STATUSES = ("success", "collision", "timeout", "stuck")
#: The largest applied |v|, |omega| and their changes per second (``--json``, per planner).
KINEMATIC_MAXIMA = ("max_speed", "max_turn_rate", "max_acceleration", "max_angular_acceleration")


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode of a suite: a scenario and its seed (or replaced pedestrian)."""

    suite: str
    scenario: Scenario
    seed: int
    group: str  # pattern, "humans=N" or the recording's name


def suite_episodes(
    suite: str,
    episodes: int | None = None,
    first_seed: int = 0,
    pattern: str | None = None,
    data: Sequence[str | Path] | None = None,
    humans: int | None = None,
    dt: float | None = None,
    *,
    variant: str | None = None,
    visible: bool = False,
    kinematics: str | None = None,
    robot: dict[str, Any] | None = None,
    perception: str | Perception | None = None,
) -> list[EpisodeSpec]:
    """The episodes of a suite, in a fixed order. ``dt`` (ethucy only): seconds between
    the files' annotations, default from their frame step. ``humans``: the crowd suite's
    count (default 5). ``variant`` (dense only): ``randomised`` (default) or ``fixed``.
    ``visible`` (crowd, dense; the doorway's humans always do): the humans see the robot.
    ``kinematics``, ``robot``: the robot's motion model and limits
    (:func:`robot_model_for`). ``perception``: what the robot's tracker reports
    (:func:`probavoid.sim.perception.parse_perception`, e.g. ``"noise=0.1,dropout=0.2"``;
    the same faults for every planner)."""
    specs = _suite_specs(suite, episodes, first_seed, pattern, data, humans, dt, variant,
                         visible)  # fmt: skip
    speed = specs[0].scenario.robot_speed if specs else 1.0
    model = robot_model_for(kinematics, robot, speed, suite)
    seen_by = parse_perception(perception)
    replaced: dict[int, Scenario] = {}  # one new scenario per original (batches share them)
    out = []
    for sp in specs:
        if sp.scenario.robot_model == model and sp.scenario.perception == seen_by:
            out.append(sp)
            continue
        sc = replaced.get(id(sp.scenario))
        if sc is None:
            sc = replaced[id(sp.scenario)] = dataclasses.replace(
                sp.scenario, robot_model=model, perception=seen_by
            )
        out.append(dataclasses.replace(sp, scenario=sc))
    return out


def _suite_specs(
    suite: str,
    episodes: int | None,
    first_seed: int,
    pattern: str | None,
    data: Sequence[str | Path] | None,
    humans: int | None,
    dt: float | None,
    variant: str | None,
    visible: bool,
) -> list[EpisodeSpec]:
    if suite not in SUITES:
        raise ValueError(f"suite: unknown name {suite!r} (known: {', '.join(SUITES)})")
    if variant is not None and suite != "dense":
        raise ValueError(f"variant: only the dense suite has variants (suite {suite!r})")
    if visible and suite not in VISIBLE_SUITES:
        raise ValueError(
            f"visible: the humans of the {suite} suite cannot see the robot "
            f"(only {', '.join(VISIBLE_SUITES)})"
        )
    if humans is not None and suite not in HUMANS_DEFAULT:
        raise ValueError(
            f"humans: only the {' and '.join(HUMANS_DEFAULT)} suites take a number of humans "
            f"(suite {suite!r})"
        )
    if episodes is not None and episodes < 1:
        raise ValueError(f"episodes: must be >= 1, got {episodes}")
    if first_seed < 0:
        raise ValueError(f"first_seed: must be >= 0, got {first_seed}")
    if dt is not None and suite != "ethucy":
        raise ValueError(f"dt: only the ethucy suite reads it from files (suite {suite!r})")
    n = DEFAULT_EPISODES[suite] if episodes is None else episodes
    if suite == "paper":
        from probavoid.scenarios.paper import PATTERNS, paper_scenario

        if pattern is not None and pattern not in PATTERNS:
            raise ValueError(f"pattern: unknown name {pattern!r} (known: {', '.join(PATTERNS)})")
        patterns = PATTERNS if pattern is None else (pattern,)
        assert n is not None
        scenarios = {p: paper_scenario(p) for p in patterns}  # shared: tracks batch
        return [
            EpisodeSpec(suite, scenarios[p], s, p)
            for p in patterns
            for s in range(first_seed, first_seed + n)
        ]
    if pattern is not None:
        raise ValueError(f"pattern: only the paper suite has patterns (suite {suite!r})")
    assert n is not None or suite == "ethucy"
    if suite == "crowd":
        from probavoid.scenarios.crowd import crowd_scenario

        assert n is not None
        count = 5 if humans is None else humans
        if count < 1:
            raise ValueError(f"humans: must be >= 1, got {count}")
        sc = crowd_scenario(humans=count, visible=visible)
        return [
            EpisodeSpec(suite, sc, s, f"humans={count}" + (", visible" if visible else ""))
            for s in range(first_seed, first_seed + n)
        ]
    if suite == "doorway":
        from probavoid.scenarios.doorway import doorway_scenario

        assert n is not None
        count = HUMANS_DEFAULT["doorway"] if humans is None else humans
        if count < 0:
            raise ValueError(f"humans: must be >= 0, got {count}")
        sc = doorway_scenario(count)
        return [
            EpisodeSpec(suite, sc, s, f"humans={count}") for s in range(first_seed, first_seed + n)
        ]
    if suite == "dense":
        from probavoid.scenarios.dense import DENSE_VARIANTS, dense_episode

        assert n is not None
        v = "randomised" if variant is None else variant
        if v not in DENSE_VARIANTS:
            raise ValueError(f"variant: unknown name {v!r} (known: {', '.join(DENSE_VARIANTS)})")
        return [
            EpisodeSpec(
                suite, dense_episode(s, v, visible=visible),
                s, v + (", visible" if visible else ""),
            )
            for s in range(first_seed, first_seed + n)
        ]
    from probavoid.data.ethucy import default_data_files
    from probavoid.scenarios.ethucy import ethucy_episodes

    files = list(data) if data else default_data_files()
    if not files:
        raise ValueError("data: no ETH/UCY files given and none found in the default data dir")
    specs = []
    for f in files:
        for i, ep in enumerate(ethucy_episodes(f, n, first_seed, dt)):
            specs.append(EpisodeSpec(suite, ep.scenario, first_seed + i, ep.recording))
    return specs


def _with_fixed_tracks(scenario: Scenario, tracks: ObstacleTracks) -> Scenario:
    return dataclasses.replace(scenario, obstacles=lambda seed: tracks)


def row_of(spec: EpisodeSpec, result: EpisodeResult) -> dict[str, Any]:
    """The per-episode table row."""
    m = result.metrics()
    m.pop("first_collision_step")
    disc = int((result.step_clearance < spec.scenario.discomfort_dist).sum())
    return {
        "suite": spec.suite,
        "group": spec.group,
        **m,
        "success": result.success,
        "collision_at_first_sight": result.collision_at_first_sight,
        "discomfort_steps": disc,
        "n_steps": result.steps,
    }


def run_episode(
    spec: EpisodeSpec,
    planner: str,
    params: dict[str, Any] | None = None,
    tracks: ObstacleTracks | None = None,
) -> EpisodeResult:
    """One episode of ``spec`` with ``planner`` (fresh planner instance)."""
    sc = spec.scenario if tracks is None else _with_fixed_tracks(spec.scenario, tracks)
    return simulate(sc, make_planner(planner, **(params or {})), seed=spec.seed)


def run_bench(
    specs: Sequence[EpisodeSpec],
    planners: Sequence[str],
    params: dict[str, dict[str, Any]] | None = None,
    on_episode: Callable[[dict[str, Any]], None] | None = None,
    skip: Callable[[EpisodeSpec, str], bool] | None = None,
    chunk: int = 500,
) -> pd.DataFrame:
    """Every planner on every episode, on the batch engine (:func:`simulate_batch`), ``chunk``
    episodes at a time; the obstacle motion of an episode is generated once and shared by
    all planners. Rows come in the order of ``specs``, then ``planners``; ``on_episode`` is
    called with each finished row (a chunk's rows at once, when the chunk is done).
    On several processes: :func:`probavoid.parallel.run_bench_parallel`."""
    return pd.DataFrame(bench_rows(specs, planners, params, on_episode, skip, chunk))


def bench_rows(
    specs: Sequence[EpisodeSpec],
    planners: Sequence[str],
    params: dict[str, dict[str, Any]] | None = None,
    on_episode: Callable[[dict[str, Any]], None] | None = None,
    skip: Callable[[EpisodeSpec, str], bool] | None = None,
    chunk: int = 500,
) -> list[dict[str, Any]]:
    """:func:`run_bench`'s rows, as a list."""
    params = params or {}
    for p in planners:
        make_planner(p, **params.get(p, {}))  # fail fast on a bad name or parameter
    rows = []
    for lo in range(0, len(specs), chunk):
        block = list(specs[lo : lo + chunk])
        todo = [[p for p in planners if skip is None or not skip(s, p)] for s in block]
        need = [i for i, t in enumerate(todo) if t]
        tracks = _shared_tracks([block[i] for i in need])
        results: dict[tuple[int, str], EpisodeResult] = {}
        for p in planners:
            sel = [k for k, i in enumerate(need) if p in todo[i]]
            if not sel:
                continue
            res = simulate_batch(
                [block[need[k]].scenario for k in sel], p, [block[need[k]].seed for k in sel],
                tracks=[tracks[k] for k in sel], chunk=chunk, **params.get(p, {}),
            )
            results.update(((need[k], p), r) for k, r in zip(sel, res, strict=True))
        for i in need:
            for p in todo[i]:
                row = row_of(block[i], results[(i, p)])
                rows.append(row)
                if on_episode is not None:
                    on_episode(row)
    return rows


def _shared_tracks(specs: Sequence[EpisodeSpec]) -> list[ObstacleTracks | None]:
    """The obstacle motion of each episode, generated once (vectorised for the episodes
    of a scenario whose obstacles have a ``batch`` method); ``None`` for live obstacles,
    which move with the robot and are made anew for every planner."""
    out: list[ObstacleTracks | None] = [None] * len(specs)
    groups: dict[int, list[int]] = {}
    for i, s in enumerate(specs):
        if not s.scenario.is_live:
            groups.setdefault(id(s.scenario), []).append(i)
    for idx in groups.values():
        gen = getattr(specs[idx[0]].scenario.obstacles, "batch", None)
        if gen is not None and len(idx) > 1:
            batch = gen([specs[i].seed for i in idx])
            for e, i in enumerate(idx):
                out[i] = batch.episode(e)
        else:
            for i in idx:
                out[i] = specs[i].scenario.tracks(specs[i].seed)
    return out


def _mean(values: Iterable[float]) -> float | None:
    arr = np.array([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    return float(arr.mean()) if arr.size else None


def summarize(df: pd.DataFrame, reference: str | None = None) -> dict[str, dict[str, Any]]:
    """Per-planner metrics (the keys of SPEC §5), in the planners' first-seen order.

    Each ``<status>_rate`` comes with ``<status>_ci95``, its exact 95 % interval
    (:func:`probavoid.stats.rate_interval`).

    With ``reference`` (``straight`` or ``human``) also ``path_length_ratio`` and
    ``time_ratio``: the mean per-episode ratio to the reference over the episodes both
    finished successfully.
    """
    out: dict[str, dict[str, Any]] = {}
    if df.empty:
        return out
    ref = None
    if reference is not None and reference in set(df["planner"]):
        ref = df[df["planner"] == reference].set_index(["group", "seed"])
    for planner in dict.fromkeys(df["planner"]):
        d = df[df["planner"] == planner]
        ok = d[d["status"] == "success"]
        total_steps = int(d["n_steps"].sum())
        entry: dict[str, Any] = {"episodes": int(len(d))}
        for status in STATUSES:
            hits = int((d["status"] == status).sum())
            entry[f"{status}_rate"] = hits / len(d)
            entry[f"{status}_ci95"] = rate_interval(hits, len(d))
            if status == "collision":
                # Of those, with an obstacle seen fewer than two times (rows written
                # before the column existed count as not).
                first = d["collision_at_first_sight"] if "collision_at_first_sight" in d else None
                entry["first_sight_collision_rate"] = (
                    float(first.eq(True).mean()) if first is not None else 0.0
                )
        if "wall_collided" in d and d["wall_collided"].notna().any():  # a suite with walls
            entry["wall_collision_rate"] = float(d["wall_collided"].eq(True).mean())
        entry["mean_time_s"] = _mean(ok["time_s"])
        entry["mean_path_length"] = _mean(ok["path_length"])
        entry["mean_min_clearance"] = _mean(d["min_clearance"])
        entry["discomfort_frequency"] = (
            float(d["discomfort_steps"].sum()) / total_steps if total_steps else 0.0
        )
        if ref is not None:
            ref_ok = ref[ref["status"] == "success"][["time_s", "path_length"]]
            both = ok.set_index(["group", "seed"])[["time_s", "path_length"]].merge(
                ref_ok.add_suffix("_ref"), left_index=True, right_index=True, how="inner"
            )
            entry[f"path_length_ratio_vs_{reference}"] = _mean(
                both["path_length"] / both["path_length_ref"]
            )
            entry[f"time_ratio_vs_{reference}"] = _mean(both["time_s"] / both["time_s_ref"])
        if "kinematics" in d and d["kinematics"].notna().any():  # a robot with a motion model
            entry["kinematics"] = str(d["kinematics"].dropna().iloc[0])
            for key in KINEMATIC_MAXIMA:
                entry[key] = float(d[key].max())
            entry["commands_within_limits"] = bool(d["commands_within_limits"].eq(True).all())
        out[str(planner)] = entry
    return out


def difficulty(df: pd.DataFrame) -> float | None:
    """The collision rate of ``straight`` (the planner that ignores obstacles)."""
    d = df[df["planner"] == "straight"]
    return float((d["status"] == "collision").mean()) if len(d) else None


def straight_difficulty(specs: Sequence[EpisodeSpec]) -> float:
    """Run ``straight`` on the suite to measure its difficulty."""
    return difficulty(run_bench(specs, ["straight"])) or 0.0
