"""probavoid's benchmarks (``make bench``): one run, one table, one JSON.

    python benchmarks/run.py --out out/bench [--quick] [--full-study] [--skip-sweep]
    python benchmarks/run.py --readme README.md --from-json out/bench/bench.json

``--readme`` writes the full table and its notes to ``docs/performance.md`` (beside the
README, between ``<!-- perf-results:start/end -->``) and a short table into the README
between ``<!-- perf-summary:start/end -->`` when it has those markers.

(0) end to end: ``simulate_batch`` of 10,000 episodes x 10 obstacles (paper planner, one
    thread; the obstacles' motion and the results included, and building every
    ``EpisodeResult`` besides) and the command ``probavoid bench --suite paper --planners
    paper --episodes 1000`` as a whole, in a fresh process;
(a) planning-step latency, one robot, N = 1, 10, 100, 1000 obstacles (``plan()``, full
    algorithm: regions, ellipse solves, field, step), compiled and numpy;
(b) batch throughput in ns per obstacle-step (the whole engine: prediction, region, X_d,
    field, step, swept collision check, metrics) at 10,000 episodes x 10 obstacles, and its
    scaling in episodes (1 ... 100,000) and obstacles (1 ... 1,000), log-log plot;
(c) wall time of the paper suite (4 patterns x 1000 seeds) and the crowd suite (500
    episodes, ORCA humans included);
(d) the same kind of work done by a pure-Python step (``benchmarks/pyref.py``), pyrvo's
    ORCA and pysocialforce, per agent-step, and the ratios;
(e) peak memory of (b), and a chunked study of 100,000 episodes x 10 obstacles (1,000,000
    with ``--full-study``) in bounded memory, with a progress bar;
plus the dask sweep's speed-up on 2 workers over 1, ``import probavoid`` and ``probavoid
--help`` (median wall clock of 5 fresh processes each) and compilation.

Medians of repeated runs, wall clock, on whatever machine runs it (stated in the JSON).
Timing lives here, never in the tests.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import tracemalloc
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

import probavoid as pa
from probavoid import kernel
from probavoid.bench import run_bench, suite_episodes
from probavoid.region import principal_axes
from probavoid.scenarios.crossing import crossing_scenario
from probavoid.sim.batch import BatchEpisodes, run_batch, run_study

sys.path.insert(0, str(Path(__file__).resolve().parent))
import pyref  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
console = Console(width=130)
RESULTS: dict[str, dict[str, Any]] = {}


def record(key: str, value: float, unit: str, target: str | None = None,
           ok: bool | None = None, note: str = "") -> None:
    RESULTS[key] = {"value": value, "unit": unit, "target": target, "ok": ok, "note": note}


def median_time(fn: Callable[[], object], repeat: int = 7, min_s: float = 0.05) -> float:
    """Median seconds per call over ``repeat`` rounds (each round at least ``min_s``)."""
    fn()
    t0 = time.perf_counter()
    fn()
    once = max(time.perf_counter() - t0, 1e-7)
    number = max(1, int(min_s / once))
    rounds = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        rounds.append((time.perf_counter() - t0) / number)
    return statistics.median(rounds)


def machine() -> dict[str, Any]:
    model = platform.processor()
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    import numba

    return {
        "cpus": os.cpu_count(),
        "cpu": model,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "platform": platform.platform(),
        "load_average_at_start": list(os.getloadavg()),
    }


# --- (0) end to end ---------------------------------------------------------------------------


def _probavoid_command() -> list[str]:
    """The installed ``probavoid`` script beside this interpreter (else ``-m``)."""
    exe = Path(sys.executable).with_name("probavoid")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "probavoid.cli"]


def e2e_run(n_obs: int, n_ep: int, repeat: int = 5) -> dict[str, float]:
    """``simulate_batch(crossing_scenario(n_obs), "paper", range(n_ep))`` on one thread,
    the obstacles' motion and the scores included: median seconds, and seconds to build
    every ``EpisodeResult`` of it afterwards, per obstacle-step too."""
    sc = crossing_scenario(n_obs)
    kernel.set_threads(1)
    try:
        pa.simulate_batch(sc, "paper", range(min(n_ep, 50)))  # kernels loaded
        calls, items = [], []
        for _ in range(repeat):
            t0 = time.perf_counter()
            res = pa.simulate_batch(sc, "paper", range(n_ep))
            t1 = time.perf_counter()
            list(res)
            t2 = time.perf_counter()
            calls.append(t1 - t0)
            items.append(t2 - t1)
            work = int(res.columns()["steps"].sum()) * n_obs
            del res
    finally:
        kernel.set_threads(None)
    call, item = statistics.median(calls), statistics.median(items)
    return {"s": call, "items_s": item, "obstacle_steps": work,
            "ns": call / max(work, 1) * 1e9, "ns_items": (call + item) / max(work, 1) * 1e9,
            "best_s": min(calls)}


def end_to_end(quick: bool) -> None:
    E = 2_000 if quick else 10_000
    r = e2e_run(10, E, repeat=5 if quick else 9)
    record("0.e2e.simulate_batch", r["s"], "s", "<= 0.5 s", r["s"] <= 0.5,
           f"simulate_batch(crossing_scenario(10), 'paper', seeds=range({E:,})), one thread: "
           f"{r['obstacle_steps']:,} obstacle-steps, the obstacles' motion drawn and every "
           f"episode scored; median of {5 if quick else 9}, best {r['best_s']:.3f} s")
    record("0.e2e.simulate_batch.per_step", r["ns"], "ns/obstacle-step", "<= 300",
           r["ns"] <= 300, "the same, per obstacle-step")
    record("0.e2e.all_results", r["s"] + r["items_s"], "s", None, None,
           f"the same and then every EpisodeResult built (list(results): "
           f"{r['items_s'] / E * 1e6:.1f} us each, tracks drawn when read); "
           f"{r['ns_items']:.0f} ns/obstacle-step")
    cmd = [*_probavoid_command(), "bench", "--suite", "paper", "--planners", "paper",
           "--episodes", "200" if quick else "1000"]
    subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT)  # caches warm
    runs = []
    for _ in range(3 if quick else 5):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT)
        runs.append(time.perf_counter() - t0)
    record("0.e2e.bench_paper_command", statistics.median(runs), "s", None, None,
           f"`probavoid {' '.join(cmd[-7:])}` as a whole (a fresh process: imports, numba "
           f"cache load, 5 patterns x {cmd[-1]} seeds with paper and straight, the tables); "
           f"median of {len(runs)}, best {min(runs):.2f} s")


# --- (a) latency ------------------------------------------------------------------------------


def crowd_histories(rng: np.random.Generator, n: int, t: int = 20) -> np.ndarray:
    """(n, t, 2) pedestrians now within 3 m of a robot at the origin, having walked at
    ~0.2 m per step (0.4 s steps) with some jitter."""
    heading = rng.uniform(0, 2 * np.pi, (n, 1))
    vel = 0.2 * np.stack([np.cos(heading), np.sin(heading)], axis=-1)
    moves = vel + rng.normal(0, 0.05, (n, t - 1, 2))
    path = np.concatenate([np.zeros((n, 1, 2)), np.cumsum(moves, axis=1)], axis=1)
    return rng.uniform(-3, 3, (n, 1, 2)) + path - path[:, -1:]


def near_fraction(hist: np.ndarray, x: np.ndarray) -> float:
    """Fraction of obstacles whose region comes within p0 of the robot (the ellipse is
    solved for those)."""
    r = pa.predict_region(hist[:, -6:])
    lam1, _, _ = principal_axes(r.cov)
    d = np.hypot(*(x - r.mean).T)
    return float(np.mean(d <= 1.0 + 2.0 * np.sqrt(lam1)))


def latency(quick: bool) -> None:
    rng = np.random.default_rng(0)
    planner = pa.make_planner("paper")
    x, goal = np.zeros(2), np.array([10.0, 10.0])
    for n in (1, 10, 100, 1000):
        hist = crowd_histories(rng, n)
        t_jit = median_time(lambda h=hist: planner.plan(x, goal, h))
        with kernel.use_backend("numpy"):
            t_np = median_time(lambda h=hist: planner.plan(x, goal, h), repeat=3 if quick else 5)
        target = {10: 10e-6, 100: 25e-6}.get(n)
        record(f"a.latency.numba.N={n}", t_jit * 1e6, "us",
               f"<= {target * 1e6:.0f} us" if target else None,
               t_jit <= target if target else None,
               f"{near_fraction(hist, x):.0%} of regions within p0 (ellipse solved)")
        record(f"a.latency.numpy.N={n}", t_np * 1e6, "us")
    hist = crowd_histories(rng, 10)
    regions = pa.predict_region(hist[:, -6:])
    field = pa.PotentialField()
    t = median_time(lambda: field.step(x, goal, regions))
    record("a.field_step.numpy.N=10", t * 1e6, "us", note="PotentialField.step, regions given")


def erratic_walkers(rng: np.random.Generator, n: int, t: int = 8, dt: float = 0.25) -> np.ndarray:
    """(n, t, 2) walkers at 1 m/s within 4 m of a robot at the origin whose heading turns
    at random every step (0.8 rad standard deviation): the paper suite's erratic movers,
    which send ``predictive`` to its sampled MPC."""
    heading = rng.uniform(0, 2 * np.pi, (n, 1)) + np.cumsum(rng.normal(0, 0.8, (n, t - 1)), 1)
    moves = dt * np.stack([np.cos(heading), np.sin(heading)], axis=-1)
    path = np.concatenate([np.zeros((n, 1, 2)), np.cumsum(moves, axis=1)], axis=1)
    return rng.uniform(-4, 4, (n, 1, 2)) + path - path[:, -1:]


#: Planners and crowd sizes of the planning-latency measurement (issue 22's targets: the
#: recommended planner within 2 / 5 ms (median / 99th percentile) at 20 people, 5 / 10 at 100).
LATENCY_PLANNERS = ("paper", "predictive", "sampled")
LATENCY_PEOPLE = (5, 20, 100)


def planning_latency(quick: bool) -> None:
    """One robot's ``plan()`` among erratic walkers (a fresh crowd each call), after a
    warm-up: median and 99th percentile."""
    from probavoid.planners.base import EpisodeInfo

    calls = 40 if quick else 200
    targets = {20: (2.0, 5.0), 100: (5.0, 10.0)}
    for name in LATENCY_PLANNERS:
        for n in LATENCY_PEOPLE:
            rng = np.random.default_rng(n)
            planner = pa.make_planner(name)
            planner.reset(EpisodeInfo(dt=0.25, speed=1.0))
            x, goal = np.zeros(2), np.array([10.0, 0.0])
            times = []
            for k in range(calls + 5):
                hist = list(erratic_walkers(rng, n))
                t0 = time.perf_counter()
                planner.plan(x, goal, hist)
                if k >= 5:
                    times.append(time.perf_counter() - t0)
            med, p99 = (float(np.percentile(times, q)) * 1e3 for q in (50, 99))
            target = targets.get(n) if name == "predictive" else None
            met = None if target is None else bool(med <= target[0] and p99 <= target[1])
            record(f"h.plan.{name}.N={n}", med, "ms",
                   f"<= {target[0]:g} / {target[1]:g} ms" if target else None, met,
                   f"median of {calls} calls, 99th percentile {p99:.2f} ms")
            record(f"h.plan.{name}.N={n}.p99", p99, "ms")


def bench_speedup(quick: bool) -> None:
    """``probavoid bench`` as a whole on one worker and on two: wall time and the JSON."""
    n = "40" if quick else "500"  # the acceptance runs' size
    cmd = [*_probavoid_command(), "bench", "--suite", "crowd", "--planners",
           "orca,predictive", "--episodes", n, "--first-seed", "100", "--json"]  # fmt: skip
    walls, outs = {}, {}
    for w in (1, 2):
        t0 = time.perf_counter()
        run = subprocess.run([*cmd, "--workers", str(w)], check=True, capture_output=True,
                             text=True)  # fmt: skip
        walls[w], outs[w] = time.perf_counter() - t0, json.loads(run.stdout)
    same = outs[1] == outs[2]
    speedup = walls[1] / walls[2]
    record("h.bench.speedup", speedup, "x", ">= 1.7x, same JSON", bool(speedup >= 1.7 and same),
           f"`probavoid bench --suite crowd --planners orca,predictive --episodes {n}` as a "
           f"whole: {walls[1]:.1f} s on --workers 1, {walls[2]:.1f} s on 2; "
           f"JSON {'identical' if same else 'DIFFERENT'}")


# --- (b) batch throughput ---------------------------------------------------------------------


def engine_run(n_obs: int, n_ep: int, threads: int = 1, repeat: int = 3,
               planner: str = "paper", chunk: int = 10_000) -> dict[str, float]:
    """Median seconds of the engine (episode setup + run) on the crossing scenario, and
    the obstacle-steps done; the tracks are generated beforehand (not timed)."""
    sc = crossing_scenario(n_obs)
    p = pa.make_planner(planner)
    kernel.set_threads(threads)
    try:
        chunks = [range(lo, min(lo + chunk, n_ep)) for lo in range(0, n_ep, chunk)]
        setup, run, best, work = [], [], [], 0
        gen = 0.0
        for c in chunks:
            t0 = time.perf_counter()
            tracks = sc.obstacles.batch(c) if len(c) > 1 else None
            gen += time.perf_counter() - t0
            s_runs, r_runs = [], []
            for _ in range(repeat if len(chunks) == 1 else 1):
                t0 = time.perf_counter()
                b = BatchEpisodes(sc, tracks if tracks is not None else [sc.obstacles(c[0])],
                                  list(c))
                t1 = time.perf_counter()
                run_batch(b, p)
                t2 = time.perf_counter()
                s_runs.append(t1 - t0)
                r_runs.append(t2 - t1)
            setup.append(statistics.median(s_runs))
            run.append(statistics.median(r_runs))
            best.append(min(r_runs))
            work += int((b.steps * n_obs).sum())
            del b, tracks
    finally:
        kernel.set_threads(None)
    return {"setup_s": sum(setup), "run_s": sum(run), "obstacle_steps": work,
            "generate_s": gen, "ns_run": sum(run) / max(work, 1) * 1e9,
            "ns_best": sum(best) / max(work, 1) * 1e9,
            "ns_total": (sum(setup) + sum(run)) / max(work, 1) * 1e9}


def throughput(quick: bool, out: Path) -> dict[str, Any]:
    engine_run(3, 20, repeat=1)  # compile / load the kernels
    engine_run(3, 20, threads=2, repeat=1)
    E = 2_000 if quick else 10_000
    head = engine_run(10, E, repeat=7)
    record("b.throughput.numba.1thread", head["ns_run"], "ns/obstacle-step", "<= 25",
           head["ns_run"] <= 25,
           f"{E} episodes x 10 obstacles (crossing scenario, paper planner), "
           f"{head['obstacle_steps']:,} obstacle-steps; {head['ns_total']:.1f} incl. the "
           f"episodes' setup; best of 7 {head['ns_best']:.1f}")
    head2 = engine_run(10, E, threads=2, repeat=7)
    record("b.throughput.numba.2threads", head2["ns_run"], "ns/obstacle-step", "<= 25",
           head2["ns_run"] <= 25, f"{head2['ns_total']:.1f} incl. setup; best of 7 "
           f"{head2['ns_best']:.1f} (the second core is shared with whatever else runs)")
    with kernel.use_backend("numpy"):
        npy = engine_run(10, 500 if quick else 2_000, repeat=1)
    record("b.throughput.numpy", npy["ns_run"], "ns/obstacle-step",
           note="the numpy path, lockstep (2,000 episodes x 10)")
    record("b.generate_tracks", head["generate_s"] / E * 1e6, "us/episode",
           note="crossing scenario, 10 obstacles x 100 steps (not in the throughput)")
    scaling: dict[str, Any] = {"episodes": {}, "obstacles": {}, "e2e_episodes": {},
                               "e2e_obstacles": {}}
    for n_ep in ([1, 10, 100, 1_000, 10_000] if quick else [1, 10, 100, 1_000, 10_000, 100_000]):
        r = head if n_ep == E else engine_run(10, n_ep, repeat=3 if n_ep <= 10_000 else 1)
        scaling["episodes"][n_ep] = r["ns_run"]
        scaling["e2e_episodes"][n_ep] = e2e_run(10, n_ep, repeat=3 if n_ep <= 10_000 else 1)["ns"]
    for n_obs in (1, 10, 100, 1000):
        n_ep = int(min(10_000, max(100, 100_000 // n_obs)))
        if quick:
            n_ep //= 5
        r = head if (n_obs == 10 and n_ep == E) else engine_run(n_obs, n_ep)
        scaling["obstacles"][n_obs] = r["ns_run"]
        scaling["e2e_obstacles"][n_obs] = e2e_run(n_obs, n_ep, repeat=3)["ns"]
    _plot_scaling(scaling, out / "scaling.png")
    return scaling


def _plot_scaling(scaling: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8), sharey=True)
    for ax, key, label in ((axes[0], "episodes", "episodes (10 obstacles)"),
                           (axes[1], "obstacles", "obstacles per episode")):
        e2e = scaling.get(f"e2e_{key}", {})
        if e2e:
            xs = sorted(e2e, key=float)
            ax.loglog([float(x) for x in xs], [e2e[k] for k in xs], "s-", color="C1",
                      label="simulate_batch, end to end")
            ax.axhline(300, color="C1", ls=":", lw=1, label="target 300 ns")
        xs = sorted(scaling[key], key=float)
        ax.loglog([float(x) for x in xs], [scaling[key][k] for k in xs], "o-", color="C0",
                  label="kernel alone (tracks given)")
        ax.axhline(25, color="C3", ls="--", lw=1, label="target 25 ns")
        ax.set_xlabel(label)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("ns per obstacle-step (1 thread)")
    axes[0].legend(fontsize=7)
    fig.suptitle("probavoid batch engine, paper planner, crossing scenario")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


# --- (c) suites --------------------------------------------------------------------------------


def suites(quick: bool) -> None:
    seeds = 200 if quick else 1000
    specs = [s for p in pa.PATTERNS[:4] for s in suite_episodes("paper", seeds, 0, p)]
    run_bench(specs[:8], ["paper"])  # warm
    for planner in ("straight", "apf", "paper"):
        t0 = time.perf_counter()
        df = run_bench(specs, [planner])
        t = time.perf_counter() - t0
        target = "<= 5 s" if planner == "paper" else None
        record(f"c.paper_suite.{planner}", t, "s", target, t <= 5 if target else None,
               f"4 patterns x {seeds} seeds = {len(df)} episodes, tracks included")
    n = 100 if quick else 500
    crowd = suite_episodes("crowd", n)
    t0 = time.perf_counter()
    for s in crowd:
        s.scenario.obstacles(s.seed)
    record("c.crowd_tracks", time.perf_counter() - t0, "s",
           note=f"{n} episodes of 5 ORCA humans (pyrvo), 100 steps")
    for planner in ("paper", "orca"):
        t0 = time.perf_counter()
        run_bench(crowd, [planner])
        t = time.perf_counter() - t0
        record(f"c.crowd_suite.{planner}", t, "s", "<= 60 s", t <= 60,
               f"{n} episodes, ORCA humans included")


# --- (d) peers ---------------------------------------------------------------------------------


def _check_pyref() -> float:
    rng = np.random.default_rng(5)
    planner = pa.make_planner("paper")
    worst = 0.0
    for _ in range(200):
        hist = crowd_histories(rng, 5, 8)
        x = rng.uniform(-2, 2, 2)
        want = planner.plan(x, np.array([10.0, 10.0]), hist)
        got, _ = pyref.step((x[0], x[1]), (10.0, 10.0), [list(map(tuple, h)) for h in hist],
                            [tuple(h[-1]) for h in hist])
        worst = max(worst, float(np.max(np.abs(np.array(got) - want))))
    return worst


def _orca(n: int, steps: int) -> tuple[float, float]:
    """Seconds per agent-step of pyrvo ORCA: the full Python-driven step (preferred
    velocities set, do_step, velocities read) and do_step alone."""
    import pyrvo

    from probavoid.scenarios.crowd import ORCA_PARAMS

    nd, mn, th, tho = ORCA_PARAMS
    sim = pyrvo.RVOSimulator(0.25, nd, mn, th, tho, 0.31, 1.0)
    ang = np.linspace(0, 2 * np.pi, n, endpoint=False)
    radius = max(4.0, 0.8 * n / (2 * np.pi))
    start = radius * np.stack([np.cos(ang), np.sin(ang)], axis=-1)
    for p in start:
        sim.add_agent((float(p[0]), float(p[1])), nd, mn, th, tho, 0.31, 1.0)
    goal = -start
    full = do = 0.0
    for _ in range(steps):
        t0 = time.perf_counter()
        for i in range(n):
            pos = sim.get_agent_position(i)
            d = goal[i] - (pos.x, pos.y)
            d = d / max(1.0, float(np.hypot(*d)))
            sim.set_agent_pref_velocity(i, (float(d[0]), float(d[1])))
        t1 = time.perf_counter()
        sim.do_step()
        t2 = time.perf_counter()
        for i in range(n):
            sim.get_agent_velocity(i)
        t3 = time.perf_counter()
        full += t3 - t0
        do += t2 - t1
    return full / (steps * n), do / (steps * n)


def _social_force(n: int, steps: int) -> float:
    from probavoid.planners.peers import import_pysocialforce

    with tempfile.TemporaryDirectory() as tmp, contextlib.chdir(tmp):
        psf = import_pysocialforce()
        ang = np.linspace(0, 2 * np.pi, n, endpoint=False)
        radius = max(4.0, 0.8 * n / (2 * np.pi))
        pos = radius * np.stack([np.cos(ang), np.sin(ang)], axis=-1)
        state = np.concatenate([pos, -0.5 * pos / radius, -pos], axis=1)
        with np.errstate(all="ignore"):
            sim = psf.Simulator(state)
            sim.step()  # warm (numba inside pysocialforce)
            t0 = time.perf_counter()
            for _ in range(steps):
                sim.step()
            return (time.perf_counter() - t0) / (steps * n)


def _pyref_time(n: int, rng: np.random.Generator) -> float:
    hist = crowd_histories(rng, n, 20)
    hl = [list(map(tuple, h)) for h in hist]
    nxt = [tuple(h[-1] + 0.1) for h in hist]
    return median_time(lambda: pyref.step((0.0, 0.0), (10.0, 10.0), hl, nxt), repeat=5) / n


def peers(quick: bool) -> None:
    worst = _check_pyref()
    rng = np.random.default_rng(1)
    ours = RESULTS["b.throughput.numba.1thread"]["value"]
    ours2 = RESULTS["b.throughput.numba.2threads"]["value"]
    for n in (10, 100):
        py = _pyref_time(n, rng)
        record(f"d.pure_python.N={n}", py * 1e9, "ns/obstacle-step",
               note=f"benchmarks/pyref.py, agrees with plan() to {worst:.1e} m")
        full, do = _orca(n, 50 if quick else 200)
        record(f"d.orca.full.N={n}", full * 1e9, "ns/agent-step",
               note="pyrvo: preferred velocities set from Python, do_step, velocities read")
        record(f"d.orca.do_step.N={n}", do * 1e9, "ns/agent-step", note="pyrvo do_step alone")
        sf = _social_force(n, 10 if quick else 30)
        record(f"d.social_force.N={n}", sf * 1e9, "ns/agent-step", note="pysocialforce step")
        if n == 10:
            record("d.ratio.orca_full_vs_ours", full * 1e9 / ours, "x", "~50x",
                   full * 1e9 / ours >= 50, "ORCA full agent-step / our obstacle-step (1 thread)")
            record("d.ratio.orca_do_step_vs_ours", do * 1e9 / ours, "x", "~50x",
                   do * 1e9 / ours >= 50, "ORCA do_step agent-step / our obstacle-step (1 thread)")
            record("d.ratio.orca_do_step_vs_ours_2threads", do * 1e9 / ours2, "x")
            record("d.ratio.pure_python_vs_ours", py * 1e9 / ours, "x")
            record("d.ratio.social_force_vs_ours", sf * 1e9 / ours, "x")


# --- (e) memory and the chunked study --------------------------------------------------------


@contextlib.contextmanager
def rss_peak() -> Iterator[dict[str, float]]:
    """Peak resident memory above the start, sampled every 20 ms (MB)."""
    import psutil

    proc = psutil.Process()
    base = proc.memory_info().rss
    out = {"peak_mb": 0.0}
    stop = threading.Event()

    def sample() -> None:
        while not stop.is_set():
            out["peak_mb"] = max(out["peak_mb"], (proc.memory_info().rss - base) / 2**20)
            time.sleep(0.02)

    th = threading.Thread(target=sample, daemon=True)
    th.start()
    try:
        yield out
    finally:
        stop.set()
        th.join()


def memory(quick: bool, full_study: bool) -> None:
    E = 2_000 if quick else 10_000
    sc = crossing_scenario(10)
    tracemalloc.start()
    tracks = sc.obstacles.batch(range(E))
    b = BatchEpisodes(sc, tracks, list(range(E)))
    run_batch(b, pa.make_planner("paper"))
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    del b, tracks
    record("e.peak_memory.throughput", peak / 2**20, "MB",
           note=f"tracemalloc peak of (b): {E} x 10 tracks generated, padded, run")
    tracemalloc.start()
    res = pa.simulate_batch(sc, "paper", range(E))
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    del res
    record("e.peak_memory.simulate_batch", peak / 2**20, "MB",
           note=f"tracemalloc peak of (0), allocated (the motion's buffer is touched only as "
                f"far as the episodes go): {E} x 10, chunks of 4,096")
    n = 1_000_000 if full_study else (20_000 if quick else 100_000)
    chunk = 10_000
    with Progress(TextColumn("[bold]study"), BarColumn(), TextColumn("{task.completed:,}/"
                  "{task.total:,} episodes"), TimeRemainingColumn(), console=console,
                  transient=True) as progress, rss_peak() as mem:
        task = progress.add_task("study", total=n)
        t0 = time.perf_counter()
        summary = run_study(sc, "paper", range(n), chunk=chunk,
                            on_chunk=lambda done, total: progress.update(task, completed=done))
        wall = time.perf_counter() - t0
    s = summary.as_dict()
    record("e.study.wall", wall, "s", "bounded memory", None,
           f"{n:,} episodes x 10 obstacles in chunks of {chunk:,} "
           f"({'full' if full_study else 'reduced; --full-study for 1,000,000'}); "
           f"success {s['success_rate']:.3f}, collision {s['collision_rate']:.3f}")
    record("e.study.episodes_per_s", n / wall, "episodes/s",
           note="incl. generating the obstacle motion")
    record("e.study.peak_rss", mem["peak_mb"], "MB", None, None,
           f"peak resident memory above the start; one chunk of {chunk:,} episodes")
    RESULTS["e.study.summary"] = {"value": s, "unit": "", "target": None, "ok": None,
                                  "note": ""}


# --- dask, import, compilation --------------------------------------------------------------------


def _warm_worker() -> None:
    pa.simulate(pa.paper_scenario("random"), "paper", seed=0)  # kernels loaded


def sweep_speedup(quick: bool) -> None:
    """The dask sweep on 1 and 2 local workers: wall time from a cold start (cluster and
    kernels loaded inside), and on a started, warmed cluster (the steady state)."""
    from dask.distributed import Client, LocalCluster

    from probavoid.sweep import run_sweep

    grid = {"c2": [0.0035, 0.01], "k": [1.0, 2.0]}
    n = 100 if quick else 500
    cold, warm = {}, {}
    for w in (1, 2):
        t0 = time.perf_counter()
        run_sweep("crowd", "paper", grid, episodes=n, workers=w, chunk=50)
        cold[w] = time.perf_counter() - t0
        with LocalCluster(n_workers=w, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            client.run(_warm_worker)
            t0 = time.perf_counter()
            run_sweep("crowd", "paper", grid, episodes=n, scheduler=cluster.scheduler_address,
                      chunk=50)
            warm[w] = time.perf_counter() - t0
    note = f"crowd suite, paper planner, 4 grid points x {n} episodes, tasks of 50"
    record("f.sweep.1worker", warm[1], "s", note=note + "; a started, warmed cluster")
    record("f.sweep.2workers", warm[2], "s")
    record("f.sweep.speedup", warm[1] / warm[2], "x", note="2 workers over 1, warmed cluster")
    record("f.sweep.speedup_cold", cold[1] / cold[2], "x",
           note=f"from a cold start (cluster start and kernel loading included): "
                f"{cold[1]:.1f} s -> {cold[2]:.1f} s")


def _python(code: str, env: dict[str, str] | None = None) -> str:
    return subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                          text=True, env={**os.environ, **(env or {})}, cwd=ROOT).stdout


def _wall(cmd: list[str], repeat: int = 5) -> tuple[float, float]:
    """Median and best wall-clock seconds of ``cmd`` in ``repeat`` fresh processes (after
    one unmeasured, so the files are in the page cache)."""
    subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT)
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT)
        runs.append(time.perf_counter() - t0)
    return statistics.median(runs), min(runs)


def startup() -> None:
    med, best = _wall([sys.executable, "-c", "import probavoid"])
    record("g.import", med, "s", "<= 0.3 s", med <= 0.3,
           f"`python -c 'import probavoid'`, wall clock of a fresh process (the interpreter's "
           f"start included), median of 5, best {best:.3f} s")
    med, best = _wall([*_probavoid_command(), "--help"])
    record("g.help", med, "s", "<= 0.5 s", med <= 0.5,
           f"`probavoid --help`, wall clock of a fresh process, median of 5, best {best:.3f} s")
    code = (
        "import time, numpy as np, probavoid as pa\n"
        "t = time.perf_counter()\n"
        "pa.make_planner('paper').plan(np.zeros(2), np.ones(2), np.zeros((3, 6, 2)))\n"
        "pa.simulate_batch(pa.paper_scenario('random'), 'paper', [0, 1])\n"
        "print(time.perf_counter() - t)\n"
    )
    with tempfile.TemporaryDirectory() as cache:
        env = {"NUMBA_CACHE_DIR": cache}
        cold = float(_python(code, env))
        warm = float(_python(code, env))
    record("g.first_call.compile", cold, "s", note="fresh numba cache: compiles the kernels")
    record("g.first_call.cached", warm, "s", note="next process: loads them from the cache")


# --- report ---------------------------------------------------------------------------------------


def print_table(report: dict[str, Any]) -> None:
    m = report["machine"]
    table = Table(title=f"probavoid benchmarks — {m['cpus']} cores, {m['cpu']}, medians")
    for col in ("measurement", "value", "unit", "target", ""):
        table.add_column(col, justify="right" if col == "value" else "left")
    for key, r in report["results"].items():
        if isinstance(r["value"], dict):
            continue
        mark = "" if r["ok"] is None else ("[green]ok[/]" if r["ok"] else "[red]missed[/]")
        table.add_row(key, f"{r['value']:,.2f}", r["unit"], r["target"] or "", mark)
    console.print(table)
    for key, r in report["results"].items():
        if r.get("note") and not isinstance(r["value"], dict):
            console.print(f"  [dim]{key}: {r['note']}[/]")


def _formatters(report: dict[str, Any]) -> tuple[Callable[..., str], Callable[[str], str]]:
    """``v(key, fmt)``: a result's value formatted ('–' if not measured); ``ok(key)``:
    'met', '**missed**' or nothing."""
    r = report["results"]

    def v(key: str, fmt: str = ".1f") -> str:
        return format(r[key]["value"], fmt) if key in r else "–"

    def ok(key: str) -> str:
        if key not in r or r[key]["ok"] is None:
            return ""
        return "met" if r[key]["ok"] else "**missed**"

    return v, ok


def performance_block(report: dict[str, Any]) -> str:
    """docs/performance.md's generated block (every figure, then the notes), from a bench
    JSON."""
    m, r = report["machine"], report["results"]
    v, ok = _formatters(report)
    load = ", ".join(f"{x:.1f}" for x in m["load_average_at_start"])
    lines = [
        f"Generated by `make bench` (`benchmarks/run.py`, then `make bench-readme`) on "
        f"{m['cpus']} cores ({m['cpu']}), Python {m['python']}, numpy {m['numpy']}, "
        f"numba {m['numba']}; medians of repeated runs, wall clock; load average at the "
        f"start {load}. Compiled kernel on one thread unless stated.",
        "",
        "| measurement | result | target |",
        "| --- | ---: | --- |",
        f"| (0) **end to end**: `simulate_batch`, 10,000 episodes × 10 obstacles, paper "
        f"planner, 1 thread — the obstacles' motion and the scores included | "
        f"{v('0.e2e.simulate_batch', '.3f')} s = "
        f"{v('0.e2e.simulate_batch.per_step', '.0f')} ns / obstacle-step | ≤ 0.5 s, ≤ 300 ns "
        f"({ok('0.e2e.simulate_batch')}) |",
        f"| (0) the same, then every `EpisodeResult` built (`list(results)`) | "
        f"{v('0.e2e.all_results', '.3f')} s | |",
        f"| (0) **end to end**: `probavoid bench --suite paper --planners paper "
        f"--episodes 1000`, the whole command | {v('0.e2e.bench_paper_command', '.2f')} s | |",
        f"| (b) the kernel alone (tracks given, no setup): 10,000 episodes × 10 obstacles, "
        f"1 thread | {v('b.throughput.numba.1thread')} ns / obstacle-step | ≤ 25 "
        f"({ok('b.throughput.numba.1thread')}) |",
        f"| (b) the kernel alone on 2 threads | {v('b.throughput.numba.2threads')} ns | ≤ 25 "
        f"({ok('b.throughput.numba.2threads')}) |",
        f"| (b) the engine on the numpy path (lockstep) | {v('b.throughput.numpy', '.0f')} ns "
        f"| |",
        f"| (a) `plan()` latency, N = 1 / 10 / 100 / 1000 obstacles | "
        f"{v('a.latency.numba.N=1', '.2f')} / {v('a.latency.numba.N=10', '.2f')} / "
        f"{v('a.latency.numba.N=100', '.2f')} / {v('a.latency.numba.N=1000', '.0f')} µs | "
        f"≤ 10 µs at 10 ({ok('a.latency.numba.N=10')}), ≤ 25 µs at 100 "
        f"({ok('a.latency.numba.N=100')}) |",
        f"| (a) the same on the numpy path | {v('a.latency.numpy.N=1', '.0f')} / "
        f"{v('a.latency.numpy.N=10', '.0f')} / {v('a.latency.numpy.N=100', '.0f')} / "
        f"{v('a.latency.numpy.N=1000', '.0f')} µs | |",
        f"| (c) paper suite, 4 patterns × 1000 seeds, `paper` (in process) | "
        f"{v('c.paper_suite.paper', '.2f')} s | ≤ 5 s ({ok('c.paper_suite.paper')}) |",
        f"| (c) crowd suite, 500 episodes, ORCA humans included, `paper` / `orca` robot | "
        f"{v('c.crowd_suite.paper')} / {v('c.crowd_suite.orca')} s | ≤ 60 s "
        f"({ok('c.crowd_suite.paper')}) |",
        f"| (d) pure-Python step, N = 10 | {v('d.pure_python.N=10', ',.0f')} ns / "
        f"obstacle-step | |",
        f"| (d) pyrvo ORCA, 10 agents: full step / `do_step` alone | "
        f"{v('d.orca.full.N=10', ',.0f')} / {v('d.orca.do_step.N=10', ',.0f')} ns / "
        f"agent-step | |",
        f"| (d) pysocialforce, 10 / 100 agents | {v('d.social_force.N=10', ',.0f')} / "
        f"{v('d.social_force.N=100', ',.0f')} ns / agent-step | |",
        f"| (d) ratios to our obstacle-step (kernel): ORCA full / ORCA `do_step` / pure "
        f"Python / social force | {v('d.ratio.orca_full_vs_ours', '.0f')}× / "
        f"{v('d.ratio.orca_do_step_vs_ours', '.0f')}× / "
        f"{v('d.ratio.pure_python_vs_ours', '.0f')}× / "
        f"{v('d.ratio.social_force_vs_ours', '.0f')}× | ~50× vs ORCA "
        f"({ok('d.ratio.orca_do_step_vs_ours')}) |",
        f"| (e) peak memory of (b) / of (0) | {v('e.peak_memory.throughput', '.0f')} / "
        f"{v('e.peak_memory.simulate_batch', '.0f')} MB | |",
        f"| (e) study in chunks of 10,000 | {v('e.study.wall')} s, "
        f"{v('e.study.episodes_per_s', ',.0f')} episodes/s, peak "
        f"{v('e.study.peak_rss', '.0f')} MB | bounded |",
        f"| dask sweep, 2 workers over 1 | {v('f.sweep.speedup', '.2f')}× "
        f"({v('f.sweep.1worker')} s → {v('f.sweep.2workers')} s; from a cold start "
        f"{v('f.sweep.speedup_cold', '.2f')}×) | |",
        *[
            f"| (h) `{name}.plan()` among erratic walkers, N = 5 / 20 / 100: median (99th "
            f"percentile) | " + " / ".join(
                f"{v(f'h.plan.{name}.N={n}', '.2f')} ({v(f'h.plan.{name}.N={n}.p99', '.1f')})"
                for n in LATENCY_PEOPLE
            ) + " ms | " + (
                f"≤ 2 (5) at 20 ({ok('h.plan.predictive.N=20')}), ≤ 5 (10) at 100 "
                f"({ok('h.plan.predictive.N=100')})" if name == "predictive" else ""
            ) + " |"
            for name in LATENCY_PLANNERS
        ],
        f"| (h) `probavoid bench` on 2 workers over 1, crowd suite | "
        f"{v('h.bench.speedup', '.2f')}× | ≥ 1.7× ({ok('h.bench.speedup')}) |",
        f"| `import probavoid` (a fresh process) | {v('g.import', '.3f')} s | ≤ 0.3 s "
        f"({ok('g.import')}) |",
        f"| `probavoid --help` (a fresh process) | {v('g.help', '.3f')} s | ≤ 0.5 s "
        f"({ok('g.help')}) |",
        f"| first call: compiling / from the cache | {v('g.first_call.compile')} / "
        f"{v('g.first_call.cached', '.2f')} s | once |",
        "",
        "Notes (from the same run):",
        "",
    ]
    for key, res in r.items():
        if res.get("note") and not isinstance(res["value"], dict):
            lines.append(f"- `{key}`: {res['note']}")
    lines += ["", "![Scaling of the batch engine](figures/bench_scaling.png)"]
    return "\n".join(lines)


def summary_block(report: dict[str, Any]) -> str:
    """The README's short table (the figures worth quoting), from a bench JSON."""
    m = report["machine"]
    v, ok = _formatters(report)

    def target(text: str, key: str) -> str:
        mark = ok(key)
        return f"{text} ({mark})" if mark else text

    return "\n".join([
        "| measurement (one thread) | result | target |",
        "| --- | ---: | --- |",
        f"| `simulate_batch`, 10,000 episodes × 10 obstacles, end to end (motion and "
        f"scores) | {v('0.e2e.simulate_batch', '.2f')} s, "
        f"{v('0.e2e.simulate_batch.per_step', '.0f')} ns / obstacle-step | "
        f"{target('≤ 0.5 s', '0.e2e.simulate_batch')} |",
        f"| `probavoid bench --suite paper --planners paper --episodes 1000` | "
        f"{v('0.e2e.bench_paper_command', '.1f')} s | |",
        f"| `plan()` latency, 10 obstacles | {v('a.latency.numba.N=10', '.2f')} µs | "
        f"{target('≤ 10 µs', 'a.latency.numba.N=10')} |",
        f"| the compiled kernel alone | {v('b.throughput.numba.1thread')} ns / "
        f"obstacle-step | {target('≤ 25 ns', 'b.throughput.numba.1thread')} |",
        f"| `import probavoid` | {v('g.import', '.2f')} s | {target('≤ 0.3 s', 'g.import')} |",
        f"| `probavoid --help` | {v('g.help', '.2f')} s | {target('≤ 0.5 s', 'g.help')} |",
        "",
        f"On {m['cpus']} cores ({m['cpu']}), medians of wall-clock runs; `make bench` "
        f"measures, `make bench-readme` writes this table and "
        f"[docs/performance.md](docs/performance.md).",
    ])


PERF_INTRO = """# Performance

What it costs to run probavoid, measured by `make bench` (`benchmarks/run.py`, a few
minutes) on the machine named below. The figures that matter to a user come first: the
**end-to-end** cost of `simulate_batch` (10,000 episodes of the crossing scenario with 10
obstacles, the paper's planner, one thread) with the obstacles' motion drawn and every
episode scored, and of the command `probavoid bench --suite paper --planners paper
--episodes 1000` run as a whole in a fresh process; the compiled kernel alone (obstacle
tracks given, no setup) stands beside them, then the planning latency of one robot, the
suites, the peers, memory, the chunked study, the dask sweep, the import and `--help`
times of a fresh process, and compilation. Every figure is a median of repeated
wall-clock runs; timing lives in `benchmarks/run.py`, never in the tests. To rerun:
`make bench` (`BENCH_ARGS=--quick` for a smoke test, `--full-study` for the
1,000,000-episode study), then `make bench-readme` to rewrite the block below, the
figure and the README's short table.
"""


def _replace_block(text: str, name: str, body: str) -> str | None:
    """``text`` with the block between ``<!-- name:start -->`` / ``<!-- name:end -->``
    replaced by ``body``; None without the markers."""
    pattern = re.compile(rf"(<!-- {name}:start -->\n).*?(<!-- {name}:end -->)", re.S)
    if not pattern.search(text):
        return None
    return pattern.sub(lambda m: m.group(1) + body + "\n" + m.group(2), text)


def write_docs(report: dict[str, Any], readme: Path) -> list[Path]:
    """The full block into ``docs/performance.md`` beside ``readme`` (created with its
    introduction if missing) and the short table into ``readme`` if it has the
    ``perf-summary`` markers. Returns the files written."""
    doc = readme.parent / "docs" / "performance.md"
    text = doc.read_text() if doc.exists() else (
        PERF_INTRO + "\n<!-- perf-results:start -->\n<!-- perf-results:end -->\n"
    )
    new = _replace_block(text, "perf-results", performance_block(report))
    if new is None:  # a hand-written page without the block: append it
        new = text.rstrip("\n") + "\n\n<!-- perf-results:start -->\n" + (
            performance_block(report) + "\n<!-- perf-results:end -->\n"
        )
    doc.parent.mkdir(parents=True, exist_ok=True)
    doc.write_text(new)
    written = [doc]
    summary = _replace_block(readme.read_text(), "perf-summary", summary_block(report))
    if summary is not None:
        readme.write_text(summary)
        written.append(readme)
    return written


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=ROOT / "out" / "bench")
    ap.add_argument("--quick", action="store_true", help="smaller sizes (a smoke test)")
    ap.add_argument("--full-study", action="store_true",
                    help="the study at 1,000,000 episodes (default 100,000)")
    ap.add_argument("--skip-sweep", action="store_true", help="no dask sweep")
    ap.add_argument("--from-json", type=Path, help="report an earlier run's JSON")
    ap.add_argument("--readme", type=Path,
                    help="write docs/performance.md beside this README, and the README's "
                         "perf-summary table if it has the markers")
    args = ap.parse_args()
    if args.from_json:
        report = json.loads(args.from_json.read_text())
    else:
        report = {"machine": machine(), "results": RESULTS}
        t0 = time.perf_counter()
        steps: list[tuple[str, Callable[[], object]]] = [
            ("import and compilation", startup),
            ("(0) end to end", lambda: end_to_end(args.quick)),
            ("(a) latency", lambda: latency(args.quick)),
            ("(h) planning latency", lambda: planning_latency(args.quick)),
            ("(h) bench on every core", lambda: bench_speedup(args.quick)),
            ("(b) throughput and scaling", lambda: report.__setitem__(
                "scaling", throughput(args.quick, args.out))),
            ("(c) suites", lambda: suites(args.quick)),
            ("(d) peers", lambda: peers(args.quick)),
            ("(e) memory and study", lambda: memory(args.quick, args.full_study)),
        ]
        if not args.skip_sweep:
            steps.append(("dask sweep", lambda: sweep_speedup(args.quick)))
        for name, fn in steps:
            console.print(f"[bold]{name}[/] …")
            fn()
        report["wall_s"] = time.perf_counter() - t0
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "bench.json").write_text(json.dumps(report, indent=2, default=float))
        console.print(f"wrote {args.out / 'bench.json'} and {args.out / 'scaling.png'} "
                      f"({report['wall_s']:.0f} s)")
    print_table(report)
    if args.readme:
        png = (args.from_json.parent if args.from_json else args.out) / "scaling.png"
        if png.exists():
            dest = args.readme.parent / "docs" / "figures" / "bench_scaling.png"
            dest.parent.mkdir(parents=True, exist_ok=True)
            dest.write_bytes(png.read_bytes())
        for path in write_docs(report, args.readme):
            console.print(f"updated {path}")


if __name__ == "__main__":
    main()
