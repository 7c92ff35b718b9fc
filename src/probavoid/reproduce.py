"""Reproduce the paper's Section IV: its figures, its four patterns' metrics, and rates.

:func:`reproduce_paper` writes into one folder:

==========================  =================================================================
file                        content
==========================  =================================================================
``fig01_density.png``       Fig. 1: a prediction density (the random-heading obstacle's
                            roundest full-window region along its path)
``fig05..fig08_*.png``      Figs. 5–8: the obstacle path of each paper pattern (seed ``seed``)
``fig09..fig12_*.png``      Figs. 9–12: the ``paper`` planner's episode for each pattern
``fig13_region_linear.png`` Fig. 13: the region at the closest approach of Fig. 9's episode
``fig14_region_random-heading.png``  Fig. 14: the same for Fig. 11's episode
``fig_multi.png``           the multi-obstacle variant (the paper's future work)
``summary.json``            per-pattern metrics for seed ``seed`` and rates over ``seeds`` seeds
``results.md``              two tables generated from ``summary.json``
==========================  =================================================================

Two protocols, on purpose:

- The *drawn* episodes (and the per-seed metrics under ``"patterns"``) run with
  ``stop_on_collision=False``, so the whole trajectory is shown as in the paper, which
  plans for points and keeps going; ``collided`` still reports a contact of the sized
  discs (robot 0.3 m, obstacle 0.3 m) and the status is then ``collision``.
- The *rates* use the suite's default: the episode ends at the first collision.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from probavoid.plot import (
    plot_density,
    plot_episode,
    plot_obstacle_paths,
    plot_region_at_closest,
    region_at_step,
    save,
)
from probavoid.region import PredictionRegion
from probavoid.scenarios.paper import PAPER_PATTERNS, PATTERNS, paper_scenario, paper_tracks
from probavoid.sim.engine import EpisodeResult, simulate
from probavoid.sim.scenario import ObstacleTracks, Scenario

__all__ = ["reproduce_paper", "episode_rates", "results_markdown", "FIGURE_FILES"]

#: Figure number (paper) of each paper pattern's obstacle path; the episode is number + 4.
_PATH_FIG = {"linear": 5, "random-speed": 6, "random-heading": 7, "random": 8}
WINDOW = 5
K = 2.0


def _path_file(pattern: str) -> str:
    return f"fig{_PATH_FIG[pattern]:02d}_obstacle_{pattern}.png"


def _episode_file(pattern: str) -> str:
    return f"fig{_PATH_FIG[pattern] + 4:02d}_episode_{pattern}.png"


#: Every file :func:`reproduce_paper` writes.
FIGURE_FILES: tuple[str, ...] = (
    ("fig01_density.png",)
    + tuple(_path_file(p) for p in PAPER_PATTERNS)
    + tuple(_episode_file(p) for p in PAPER_PATTERNS)
    + ("fig13_region_linear.png", "fig14_region_random-heading.png", "fig_multi.png")
)


def _drawn_scenario(pattern: str) -> Scenario:
    return dataclasses.replace(paper_scenario(pattern), stop_on_collision=False)


def episode_rates(results: Sequence[EpisodeResult]) -> dict[str, float | int]:
    """Rates over episodes: the outcome fractions and mean minimum distance / path length."""
    n = len(results)
    if n == 0:
        raise ValueError("results: no episodes")

    def frac(status: str) -> float:
        return sum(r.status == status for r in results) / n

    return {
        "episodes": n,
        "success_rate": frac("success"),
        "collision_rate": frac("collision"),
        "timeout_rate": frac("timeout"),
        "stuck_rate": frac("stuck"),
        "mean_min_distance": float(np.mean([r.min_distance for r in results])),
        "mean_path_length": float(np.mean([r.path_length for r in results])),
    }


def _density_region(tracks: ObstacleTracks) -> tuple[int, PredictionRegion]:
    """Fig. 1's region: of the regions built from a full window along the obstacle's path,
    the roundest (largest minor / major semi-axis), so the density reads as 2-D."""
    best: tuple[float, int, PredictionRegion] | None = None
    for step in range(WINDOW, tracks.n_samples - 1):
        region, _ = region_at_step(tracks, step, 0, WINDOW, K)
        a, b, _ = region.semi_axes()
        ratio = float(b) / float(a) if float(a) > 0 else 0.0
        if ratio > 0 and (best is None or ratio > best[0]):
            best = (ratio, step, region)
    if best is None:
        raise ValueError("tracks: no non-degenerate region to draw the density of")
    return best[1], best[2]


def _fmt(v: float, digits: int = 3) -> str:
    return f"{v:.{digits}f}"


def results_markdown(summary: dict[str, Any]) -> str:
    """``results.md``: (a) the ``paper`` planner per pattern for one seed, (b) the rates."""
    seed = summary["seed"]
    lines = [
        "# Reproduction of the paper's Section IV",
        "",
        f"## (a) Seed {seed}: the `paper` planner per pattern",
        "",
        "Whole trajectories (`stop_on_collision=False`), as drawn in Figs. 9–12. "
        "`collided` uses the sizes (robot 0.3 m + obstacle 0.3 m: a contact is a centre "
        "distance under 0.6 m); the paper's planner plans for points.",
        "",
        "| pattern | status | collided (0.3 + 0.3 m) | min centre distance [m] "
        "| min clearance [m] | path length [m] | steps |",
        "| --- | --- | --- | ---: | ---: | ---: | ---: |",
    ]
    for pattern, per_planner in summary["patterns"].items():
        m = per_planner.get("paper")
        if m is None:
            continue
        lines.append(
            f"| {pattern} | {m['status']} | {'yes' if m['collided'] else 'no'} "
            f"| {_fmt(m['min_distance'])} | {_fmt(m['min_clearance'])} "
            f"| {_fmt(m['path_length'], 2)} | {m['steps']} |"
        )
    rates = summary["rates"]
    n_eps = next(iter(next(iter(rates.values())).values()))["episodes"] if rates else 0
    lines += [
        "",
        f"## (b) Rates over seeds 0–{n_eps - 1} ({n_eps} episodes per cell)",
        "",
        "Episodes end at the first collision. The `straight` planner ignores obstacles: its "
        "collision rate is the pattern's difficulty.",
        "",
        "| pattern | planner | episodes | success | collision | timeout | stuck "
        "| mean min distance [m] | mean path length [m] |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for pattern, per_planner in rates.items():
        for planner, r in per_planner.items():
            lines.append(
                f"| {pattern} | {planner} | {r['episodes']} | {_fmt(r['success_rate'], 2)} "
                f"| {_fmt(r['collision_rate'], 2)} | {_fmt(r['timeout_rate'], 2)} "
                f"| {_fmt(r['stuck_rate'], 2)} | {_fmt(r['mean_min_distance'])} "
                f"| {_fmt(r['mean_path_length'], 2)} |"
            )
    return "\n".join(lines) + "\n"


def reproduce_paper(
    out_dir: str | Path,
    seed: int = 0,
    seeds: int = 100,
    planners: Sequence[str] = ("straight", "apf", "paper"),
) -> dict[str, Any]:
    """Write the paper's figures, ``summary.json`` and ``results.md`` into ``out_dir``.

    Parameters
    ----------
    seed : the seed of the drawn episodes and of ``summary["patterns"]``.
    seeds : the rates use seeds ``0 .. seeds - 1`` for every pattern and planner.
    planners : registered planner names; the figures use ``paper``.

    Returns
    -------
    The summary written to ``summary.json``: ``{"seed", "patterns": {pattern: {planner:
    metrics}}, "rates": {pattern: {planner: rates}}, "protocol"}``.
    """
    if seeds < 1:
        raise ValueError(f"seeds: must be >= 1, got {seeds!r}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    planners = tuple(planners)

    drawn: dict[str, dict[str, EpisodeResult]] = {}
    for pattern in PATTERNS:
        sc = _drawn_scenario(pattern)
        names = planners if "paper" in planners else (*planners, "paper")
        drawn[pattern] = {p: simulate(sc, p, seed=seed) for p in names}

    for pattern in PAPER_PATTERNS:
        sc = paper_scenario(pattern)
        n = _PATH_FIG[pattern]
        res = drawn[pattern]["paper"]
        fig = plot_obstacle_paths(
            res.tracks, upto=res.steps, start=sc.start, goal=sc.goal,
            title=f"Fig. {n}: obstacle path, pattern '{pattern}' (seed {seed}), "
                  f"steps 0–{res.steps} (the duration of Fig. {n + 4})",
        )
        save(fig, out / _path_file(pattern))
        fig = plot_episode(res, goal=sc.goal, window=WINDOW, k=K)
        fig.axes[0].set_title(f"Fig. {n + 4}: " + fig.axes[0].get_title(), fontsize=9.5)
        save(fig, out / _episode_file(pattern))

    save(plot_region_at_closest(drawn["linear"]["paper"], WINDOW, K,
                                title="Fig. 13: prediction region at the closest approach, "
                                      f"'linear' (Fig. 9, seed {seed})"),
         out / "fig13_region_linear.png")
    fig11 = drawn["random-heading"]["paper"]
    save(plot_region_at_closest(fig11, WINDOW, K,
                                title="Fig. 14: prediction region at the closest approach, "
                                      f"'random-heading' (Fig. 11, seed {seed})"),
         out / "fig14_region_random-heading.png")
    step, region = _density_region(paper_tracks("random-heading", seed))
    save(plot_density(region,
                      title="Fig. 1: prediction density of eq (2) — the 'random-heading' "
                            f"obstacle's region at step {step} (seed {seed}; the roundest "
                            "region of its path)"),
         out / "fig01_density.png")
    multi = drawn["multi"]["paper"]
    save(plot_episode(multi, goal=paper_scenario("multi").goal, window=WINDOW, k=K),
         out / "fig_multi.png")

    rates: dict[str, dict[str, dict[str, float | int]]] = {}
    for pattern in PATTERNS:
        sc = paper_scenario(pattern)
        rates[pattern] = {
            p: episode_rates([simulate(sc, p, seed=s) for s in range(seeds)]) for p in planners
        }

    summary: dict[str, Any] = {
        "seed": int(seed),
        "patterns": {
            pattern: {p: drawn[pattern][p].metrics() for p in planners} for pattern in PATTERNS
        },
        "rates": rates,
        "protocol": {
            "patterns": "one episode per pattern and planner at `seed`, stop_on_collision=False "
                        "(whole trajectory, as drawn)",
            "rates": f"seeds 0..{seeds - 1}, episodes end at the first collision",
            "radii_m": {"robot": 0.3, "obstacle": 0.3},
            "window": WINDOW,
            "k": K,
        },
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    (out / "results.md").write_text(results_markdown(summary))
    return summary
