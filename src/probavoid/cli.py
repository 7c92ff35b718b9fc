"""The command line: ``probavoid paper | run | predict`` (SPEC §5).

The CLI is the only place that prints. A wrong input exits with code 2 and one line that
names the field and the problem — no traceback.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.table import Table

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Moving-obstacle avoidance with probabilistic prediction regions (Ishihara & Hashimoto).",
)
out = Console()
err = Console(stderr=True)


class UsageError(ValueError):
    """A bad command-line value."""


def _fail(message: str) -> None:
    err.print(f"error: {message}", markup=False, highlight=False, soft_wrap=True)
    raise typer.Exit(code=2)


def _json_safe(value: Any) -> Any:
    """JSON has no inf/NaN: write them as null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v) for v in value]
    return value


def _print_json(obj: Any) -> None:
    sys.stdout.write(json.dumps(_json_safe(obj), indent=2, allow_nan=False) + "\n")


def parse_params(items: list[str] | None) -> dict[str, Any]:
    """``["c1=0.02", "repulsion=gradient"]`` -> ``{"c1": 0.02, "repulsion": "gradient"}``."""
    params: dict[str, Any] = {}
    for item in items or []:
        name, sep, raw = item.partition("=")
        if not sep or not name:
            raise UsageError(f"--param: expected NAME=VALUE, got {item!r}")
        value: Any
        try:
            value = int(raw)
        except ValueError:
            try:
                value = float(raw)
            except ValueError:
                value = raw
        if isinstance(value, float) and not math.isfinite(value):
            raise UsageError(f"--param {name}: must be finite, got {raw!r}")
        params[name.strip()] = value
    return params


def _metrics_table(title: str, rows: dict[str, Any]) -> Table:
    table = Table(title=title)
    table.add_column("metric")
    table.add_column("value", justify="right")
    for key, value in rows.items():
        table.add_row(key, f"{value:.3f}" if isinstance(value, float) else str(value))
    return table


@app.command()
def paper(
    out_dir: Annotated[Path, typer.Option("--out", help="Directory for figures and summary.json.")],
    seed: Annotated[int, typer.Option(help="Seed of the episodes drawn in the figures.")] = 0,
    seeds: Annotated[int, typer.Option(help="Seeds 0..N-1 behind the rate table.")] = 100,
) -> None:
    """Reproduce the paper: Fig. 1, 5–8, 9–12, 13–14 as PNG, summary.json and results.md."""
    from probavoid.reproduce import reproduce_paper

    if seeds < 1:
        _fail(f"--seeds: must be >= 1, got {seeds}")
    try:
        summary = reproduce_paper(out_dir, seed=seed, seeds=seeds)
    except (ValueError, OSError) as exc:
        _fail(str(exc))
    table = Table(title=f"Paper planner, seed {seed} (sizes 0.3 + 0.3 m)")
    for col in ("pattern", "status", "collided", "min distance [m]", "path length [m]", "steps"):
        table.add_column(col)
    for pattern, by_planner in summary["patterns"].items():
        m = by_planner["paper"]
        table.add_row(pattern, m["status"], str(m["collided"]), f"{m['min_distance']:.3f}",
                      f"{m['path_length']:.2f}", str(m["steps"]))
    out.print(table)
    out.print(f"figures, summary.json and results.md written to {out_dir}")


@app.command()
def run(
    pattern: Annotated[str, typer.Option(help="Paper-suite pattern.")] = "linear",
    planner: Annotated[str, typer.Option(help="Planner name.")] = "paper",
    seed: Annotated[int, typer.Option(help="Episode seed.")] = 0,
    param: Annotated[
        list[str] | None, typer.Option("--param", help="Planner parameter NAME=VALUE.")
    ] = None,
    plot: Annotated[Path | None, typer.Option(help="Write the trajectory plot (PNG).")] = None,
    gif: Annotated[Path | None, typer.Option(help="Write an animation (GIF).")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Run one episode and report its metrics."""
    import probavoid as pa

    try:
        params = parse_params(param)
        scenario = pa.paper_scenario(pattern)
        result = pa.simulate(scenario, planner, seed=seed, **params)
    except ValueError as exc:
        _fail(str(exc))
    if plot is not None or gif is not None:
        from probavoid import plot as plotting

        try:
            if plot is not None:
                plotting.save(plotting.plot_episode(result), plot)
            if gif is not None:
                plotting.animate_episode(result, gif)
        except OSError as exc:
            _fail(f"--plot/--gif: {exc}")
    metrics = result.metrics()
    if as_json:
        _print_json(metrics)
    else:
        out.print(_metrics_table(f"{planner} on {pattern}, seed {seed}", metrics))


@app.command()
def predict(
    data: Annotated[Path, typer.Option(help="ETH/UCY-format file: frame id x y.")],
    window: Annotated[int, typer.Option(help="Movements in the region's statistics.")] = 5,
    k: Annotated[float, typer.Option(help="Mahalanobis radius of the region.")] = 2.0,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Constant-velocity prediction on real pedestrians: ADE/FDE (8/12) and region coverage."""
    from probavoid.evaluate import evaluate_prediction

    try:
        result = evaluate_prediction(data, window=window, k=k)
    except ValueError as exc:
        _fail(str(exc))
    if as_json:
        _print_json(result)
        return
    table = Table(title=f"Prediction on {data.name} ({result['windows']} windows)")
    table.add_column("metric")
    table.add_column("value", justify="right")
    table.add_row("ADE [m]", f"{result['ade']:.3f}")
    table.add_row("FDE [m]", f"{result['fde']:.3f}")
    for h, cov in result["coverage"].items():
        table.add_row(f"coverage h={h}", f"{cov:.3f}")
    table.add_row("nominal", f"{result['nominal']:.3f}")
    out.print(table)


def main() -> None:
    """Console-script entry point."""
    app()


if __name__ == "__main__":
    main()
