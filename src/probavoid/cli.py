"""The command line: ``probavoid paper | run | predict | bench`` (SPEC §5).

The CLI is the only place that prints. A wrong input exits with code 2 and one line that
names the field and the problem — no traceback.
"""

from __future__ import annotations

import importlib
import json
import math
import sys
import warnings
from pathlib import Path
from typing import Annotated, Any, NoReturn, cast

import typer
import typer.core
from rich.console import Console
from rich.markup import escape
from rich.table import Table

out = Console()
err = Console(stderr=True)


def _click_exceptions(name: str) -> tuple[type[BaseException], ...]:
    """The exception class ``name`` of click and of the copy of click that typer may vendor."""
    found = []
    for module in ("click.exceptions", "typer._click.exceptions"):
        try:
            cls = getattr(importlib.import_module(module), name, None)
        except ImportError:
            continue
        if isinstance(cls, type) and issubclass(cls, BaseException):
            found.append(cls)
    return tuple(dict.fromkeys(found))


_NO_ARGS = _click_exceptions("NoArgsIsHelpError")
_CLICK_ERRORS = _click_exceptions("ClickException")
_ABORT = _click_exceptions("Abort")


def _show_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: Any = None,
    line: str | None = None,
) -> None:
    """A library warning as one line ``warning: ...`` on stderr, not a source excerpt."""
    err.print(f"warning: {_one_line(str(message))}", markup=False, highlight=False, soft_wrap=True)


class _OneLineErrors(typer.core.TyperGroup):
    """Click's usage errors (a bad option value, an unknown option or command) as one line
    ``error: ...`` with exit code 2, like every other wrong input — not a usage box."""

    def main(
        self,
        args: Any = None,
        prog_name: str | None = None,
        complete_var: str | None = None,
        standalone_mode: bool = True,
        windows_expand_args: bool = True,
        **extra: Any,
    ) -> Any:
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, False, windows_expand_args, **extra)
        try:
            with warnings.catch_warnings():
                warnings.showwarning = _show_warning
                rv = super().main(
                    args, prog_name, complete_var, False, windows_expand_args, **extra
                )
        except _NO_ARGS as exc:
            exc.show()  # type: ignore[attr-defined]
            sys.exit(exc.exit_code)  # type: ignore[attr-defined]
        except _CLICK_ERRORS as exc:
            message = _one_line(exc.format_message())  # type: ignore[attr-defined]
            err.print(f"error: {message}", markup=False, highlight=False, soft_wrap=True)
            sys.exit(exc.exit_code)  # type: ignore[attr-defined]
        except _ABORT:
            err.print("aborted", markup=False, highlight=False)
            sys.exit(1)
        sys.exit(rv if isinstance(rv, int) else 0)


app = typer.Typer(
    cls=_OneLineErrors,
    add_completion=False,
    no_args_is_help=True,
    help="Moving-obstacle avoidance with probabilistic prediction regions (Ishihara & Hashimoto).",
)


class UsageError(ValueError):
    """A bad command-line value."""


def _one_line(message: str) -> str:
    return " ".join(message.split())


def _fail(message: str) -> NoReturn:
    err.print(f"error: {_one_line(message)}", markup=False, highlight=False, soft_wrap=True)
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
    """``["c1=0.02", "repulsion=gradient", "safety=false"]`` -> ``{"c1": 0.02, "repulsion":
    "gradient", "safety": False}`` (``true``/``false`` in any case are booleans)."""
    from probavoid._checks import parse_scalar

    params: dict[str, Any] = {}
    for item in items or []:
        name, sep, raw = item.partition("=")
        if not sep or not name:
            raise UsageError(f"--param: expected NAME=VALUE, got {item!r}")
        value: Any = parse_scalar(raw)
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
    """Reproduce the paper: its figures as PNG, summary.json and results.md.

    Writes Fig. 1 (the density), Figs. 5 to 8 (the obstacle's paths), 9 to 12 (robot and
    obstacle), 13 and 14 (the prediction regions at closest approach) and the
    three-obstacle variant, with the metrics of every pattern.
    """
    from probavoid.reproduce import reproduce_paper

    if seeds < 1:
        _fail(f"--seeds: must be >= 1, got {seeds}")
    try:
        summary = reproduce_paper(out_dir, seed=seed, seeds=seeds)
    except (ValueError, OSError) as exc:
        _fail(str(exc))
    table = Table(title=f"Paper planner, seed {seed} (sizes 0.3 + 0.3 m)")
    for col in ("pattern", "status", "collided", "min distance [m]", "path length [m]", "steps"):
        table.add_column(escape(col))
    for pattern, by_planner in summary["patterns"].items():
        m = by_planner["paper"]
        table.add_row(
            pattern,
            m["status"],
            str(m["collided"]),
            f"{m['min_distance']:.3f}",
            f"{m['path_length']:.2f}",
            str(m["steps"]),
        )
    out.print(table)
    out.print(f"figures, summary.json and results.md written to {out_dir}")


PerceptionOpt = Annotated[
    str | None,
    typer.Option(
        help="What the robot's tracker reports instead of the truth, e.g. "
        "noise=0.1,dropout=0.2,latency=0.2 (names: noise m, dropout, latency s, range m, "
        "occlusion 0/1, switch, false per frame, keep s; docs/perception.md). The same "
        "faults for every planner; the metrics use the truth."
    ),
]


def _perception_arg(text: str) -> Any:
    """``--perception``'s value as a :class:`~probavoid.sim.perception.Perception`; a bad
    name or value is a usage error naming it."""
    from probavoid.sim.perception import parse_perception

    try:
        return parse_perception(text)
    except ValueError as exc:
        raise UsageError(f"--perception: {exc}".replace("perception: ", "", 1)) from None


def _check_new_outputs(*, bag: Path | None = None, mcap: Path | None = None) -> None:
    """Fail before the work (one line naming the option) if an output exists already."""
    if bag is not None and bag.exists():
        raise UsageError(f"--bag: {bag} exists already (a bag is never overwritten)")
    if mcap is not None:
        if mcap.exists():
            raise UsageError(f"--mcap: {mcap} exists already (not overwritten)")


def _write_episode_files(
    result: Any, scenario: Any, planner: str, params: dict[str, Any], *,
    bag: Path | None = None, mcap: Path | None = None, quiet: bool = False,
) -> None:
    """The episode as a rosbag2 directory and / or a Foxglove MCAP file, with the regions
    of the planner that ran (one of the same name and parameters, told what the simulator
    told it)."""
    from probavoid.planners import make_planner
    from probavoid.sim.batch import episode_info

    ran = make_planner(planner, **params)
    ran.reset(episode_info(scenario, result.tracks))
    try:
        if bag is not None:
            from probavoid.ros.bag import write_episode_bag

            counts = write_episode_bag(bag, result, scenario, ran)
            if not quiet:
                err.print(f"rosbag2 written to {bag} ({sum(counts.values())} messages)",
                          markup=False, highlight=False, soft_wrap=True)
        if mcap is not None:
            from probavoid.ros.foxglove_scene import write_episode_mcap

            n = write_episode_mcap(mcap, result, scenario, ran)
            if not quiet:
                err.print(f"Foxglove MCAP written to {mcap} ({n} scene updates)",
                          markup=False, highlight=False, soft_wrap=True)
    except ImportError as exc:
        _fail(f"{'--bag' if bag is not None else '--mcap'}: needs the ros / foxglove extra "
              f"(pip install 'probavoid[ros,foxglove]'): {exc}")
    except (ValueError, OSError) as exc:
        _fail(f"{'--bag' if bag is not None else '--mcap'}: {exc}")


@app.command()
def run(
    pattern: Annotated[
        str | None, typer.Option(help="Paper-suite pattern (default linear).")
    ] = None,
    scenario_file: Annotated[
        Path | None,
        typer.Option(
            "--scenario", help="Scenario file (.yaml, .toml, .json) instead of a pattern."
        ),
    ] = None,
    planner: Annotated[
        str | None, typer.Option(help="Planner name (default: the scenario's, else paper).")
    ] = None,
    seed: Annotated[int, typer.Option(help="Episode seed.")] = 0,
    kinematics: Annotated[
        str | None,
        typer.Option(
            help="The robot's motion model: holonomic, unicycle, diff-drive or "
            "crowdnav-unicycle (default: the scenario file's robot.kinematics, else "
            "holonomic). Limits with --param robot.NAME=VALUE (e.g. robot.w_max=1.0; "
            "defaults: the robot's speed, 60 deg/s, track 0.5 m)."
        ),
    ] = None,
    param: Annotated[
        list[str] | None,
        typer.Option(
            "--param",
            help="Planner parameter NAME=VALUE; robot.NAME=VALUE: a limit of the robot's "
            "model (see --kinematics).",
        ),
    ] = None,
    plot: Annotated[Path | None, typer.Option(help="Write the trajectory plot (PNG).")] = None,
    gif: Annotated[Path | None, typer.Option(help="Write an animation (GIF).")] = None,
    html: Annotated[
        Path | None,
        typer.Option(help="Write a self-contained HTML page that plays the episode."),
    ] = None,
    bag: Annotated[
        Path | None,
        typer.Option(
            help="Write the episode as a rosbag2 directory (MCAP; /odom, /tracked_persons, "
            "/goal_pose, /cmd_vel, /prediction_regions; docs/rosbag.md). Must not exist."
        ),
    ] = None,
    mcap: Annotated[
        Path | None,
        typer.Option(
            help="Write the episode as a Foxglove MCAP file (robot, people, regions and "
            "walls as scene entities). Must not exist."
        ),
    ] = None,
    model_file: Annotated[
        Path | None,
        typer.Option(
            "--model-file",
            help="Model file (written by probavoid fit --out) for a planner that takes a "
            "calibrated model (predictive): the same as --param model=FILE.",
        ),
    ] = None,
    perception: PerceptionOpt = None,
    as_json: JsonOpt = False,
) -> None:
    """Run one episode (a paper pattern or a scenario file) and report its metrics."""
    import dataclasses
    import inspect

    import probavoid as pa
    from probavoid.robot import ROBOT_MODELS
    from probavoid.scenarios.file import make_kinematics, with_kinematics

    try:
        param, robot_limits = _robot_params(param)
        params = parse_params(param)
        given = set(params)
        if kinematics is not None and kinematics not in ROBOT_MODELS:
            raise UsageError(
                f"--kinematics: unknown robot model {kinematics!r} "
                f"(known: {', '.join(ROBOT_MODELS)})"
            )
        if scenario_file is not None:
            from probavoid.scenarios.file import load_scenario

            if pattern is not None:
                raise UsageError("--pattern: not with --scenario (the file has the obstacles)")
            spec = load_scenario(scenario_file)
            scenario = with_kinematics(spec, kinematics, robot_limits)
            if planner is None or planner == spec.planner:
                planner, params = spec.planner, {**spec.params, **params}
        else:
            scenario = pa.paper_scenario("linear" if pattern is None else pattern)
            if kinematics is not None or robot_limits:
                model = make_kinematics(kinematics, robot_limits, scenario.robot_speed, "robot")
                scenario = dataclasses.replace(scenario, robot_model=model)
        planner = "paper" if planner is None else planner
        if perception is not None:
            scenario = dataclasses.replace(scenario, perception=_perception_arg(perception))
        if seed < 0:
            raise UsageError(f"--seed: must be >= 0, got {seed}")
        if model_file is not None:
            from probavoid.calibration import CalibratedModel, calibrated_model_planners

            if not calibrated_model_planners([planner]):
                raise UsageError(
                    f"--model-file: planner {planner!r} takes no calibrated model (predictive does)"
                )
            if "model" in given:
                raise UsageError("--model-file: --param model is given too; give one of them")
            CalibratedModel.load(model_file)  # a bad file is one line naming it, now
            params["model"] = str(model_file)
        _check_new_outputs(bag=bag, mcap=mcap)
        result = pa.simulate(scenario, planner, seed=seed, **params)
    except ValueError as exc:
        _fail(str(exc))

    def walls(draw: Any) -> dict[str, Any]:
        """``static=`` for a drawing function that takes the walls."""
        takes = "static" in inspect.signature(draw).parameters
        return {"static": scenario.static} if takes and scenario.static is not None else {}

    if plot is not None:
        from probavoid import plot as plotting

        try:
            figure = plotting.plot_episode(
                result, goal=scenario.goal, robot_radius=scenario.robot_radius,
                **walls(plotting.plot_episode),
            )  # fmt: skip
            plotting.save(figure, plot)
        except OSError as exc:
            _fail(f"--plot: {exc}")
    if gif is not None or html is not None:
        from probavoid.envs.render import write_episode_gif, write_episode_html
        from probavoid.sim.batch import episode_info

        # The animations draw the regions of the planner that ran: one of the same name
        # and parameters, told what the simulator told it (dt, radii).
        ran = pa.make_planner(planner, **params)
        ran.reset(episode_info(scenario, result.tracks))
        for option, target, write in (("--gif", gif, write_episode_gif),
                                      ("--html", html, write_episode_html)):
            if target is None:
                continue
            try:
                write(result, target, planner=ran, goal=scenario.goal,
                      robot_radius=scenario.robot_radius, **walls(write))
            except OSError as exc:
                _fail(f"{option}: {exc}")
    if bag is not None or mcap is not None:
        _write_episode_files(result, scenario, planner, params, bag=bag, mcap=mcap)
    metrics = result.metrics()
    if as_json:
        _print_json(metrics)
    else:
        out.print(_metrics_table(f"{planner} on {scenario.name}, seed {seed}", metrics))


@app.command()
def replay(
    bag: Annotated[Path, typer.Argument(help="A rosbag2 directory with people and odometry.")],
    out_dir: Annotated[
        Path, typer.Option("--out", help="The new rosbag2 directory (must not exist).")
    ],
    planner: Annotated[str, typer.Option(help="Planner name.")] = "paper",
    param: Annotated[
        list[str] | None, typer.Option("--param", help="Planner parameter NAME=VALUE.")
    ] = None,
    dt: Annotated[
        float | None,
        typer.Option(help="The planner's interval, s (default: the bag's episode's, else the "
                     "median interval of its people frames)."),
    ] = None,
    speed: Annotated[
        float | None,
        typer.Option(help="The robot's speed, m/s (default: the bag's episode's; needed for "
                     "a bag probavoid did not write)."),
    ] = None,
    kinematics: Annotated[
        str | None,
        typer.Option(help="holonomic, unicycle, diff-drive or crowdnav-unicycle (default: the "
                     "bag's episode's, else holonomic)."),
    ] = None,
    goal: Annotated[
        str | None, typer.Option(help="X,Y in the odometry frame instead of the bag's goal.")
    ] = None,
    as_json: JsonOpt = False,
) -> None:
    """Feed a bag's people and odometry to a planner and write its commands to a new bag.

    Each people frame goes into a tracker; at each odometry message the planner is asked
    for a command from the recorded robot state, written to /cmd_vel (base_link) with its
    /prediction_regions; the inputs are copied. The recorded robot does not follow these
    commands: the new bag says what the planner would have commanded (docs/rosbag.md).
    """
    from probavoid.robot import ROBOT_MODELS
    from probavoid.ros.bag import replay_bag

    try:
        params = parse_params(param)
        for name, value in (("--dt", dt), ("--speed", speed)):
            if value is not None and not (math.isfinite(value) and value > 0):
                raise UsageError(f"{name}: must be finite and > 0, got {value}")
        if kinematics is not None and kinematics not in ROBOT_MODELS:
            raise UsageError(f"--kinematics: unknown robot model {kinematics!r} "
                             f"(known: {', '.join(ROBOT_MODELS)})")
        xy: tuple[float, float] | None = None
        if goal is not None:
            parts = goal.split(",")
            try:
                gx, gy = (float(v) for v in parts)
            except ValueError:
                raise UsageError(f"--goal: expected X,Y, got {goal!r}") from None
            if not (math.isfinite(gx) and math.isfinite(gy)):
                raise UsageError(f"--goal: must be finite, got {goal!r}")
            xy = (gx, gy)
        summary = replay_bag(bag, out_dir, planner, params, dt=dt, speed=speed,
                             kinematics=kinematics, goal=xy)
    except ImportError as exc:
        _fail(f"replay: needs the ros extra (pip install 'probavoid[ros]'): {exc}")
    except ValueError as exc:
        _fail(str(exc))
    result = summary.to_dict()
    if as_json:
        _print_json(result)
        return
    read = ", ".join(f"{n} {t}" for t, n in summary.messages_read.items())
    out.print(
        f"{planner} on {bag}: read {sum(summary.messages_read.values())} messages ({read}); "
        f"wrote {summary.commands} commands on {summary.topics['cmd_vel']} and "
        f"{summary.regions} region arrays to {out_dir} (dt {summary.dt:g} s, "
        f"{summary.kinematics}; {summary.bad_messages} bad messages, "
        f"{summary.non_finite_commands} non-finite commands)",
        markup=False, highlight=False, soft_wrap=True,
    )


@app.command(name="scenario")
def scenario_command(
    file: Annotated[Path | None, typer.Argument(help="A scenario file to check.")] = None,
    schema: Annotated[
        bool, typer.Option("--schema", help="Print the JSON schema of scenario files.")
    ] = False,
) -> None:
    """Check a scenario file, or print the JSON schema of scenario files.

    Examples are in examples/ (crossing.yaml documents every key; corridor.yaml the walls
    and the robot's kinematics).
    """
    from probavoid.scenarios.file import load_scenario, scenario_schema

    if schema:
        if file is not None:
            _fail("--schema: takes no FILE")
        sys.stdout.write(json.dumps(scenario_schema(), indent=2) + "\n")
        return
    if file is None:
        _fail("scenario: give a FILE to check, or --schema")
    try:
        spec = load_scenario(file)
    except ValueError as exc:
        _fail(str(exc))
    sc = spec.scenario
    n = sc.tracks(0).n_obstacles
    walls = len(spec.model.static) if spec.model is not None else 0
    robot = "holonomic" if sc.robot_model is None else sc.robot_model.name
    out.print(
        f"{file}: ok - {sc.name!r}, {n} obstacle(s), {walls} static entr"
        f"{'y' if walls == 1 else 'ies'}, a {robot} robot, planner {spec.planner}, "
        f"dt {sc.dt:g} s, {sc.max_steps} steps",
        markup=False,
        highlight=False,
        soft_wrap=True,
    )


@app.command()
def predict(
    data: Annotated[Path, typer.Option(help="ETH/UCY-format file: frame id x y.")],
    window: Annotated[int, typer.Option(help="Movements in the region's statistics.")] = 5,
    k: Annotated[float, typer.Option(help="Mahalanobis radius of the region.")] = 2.0,
    model: Annotated[
        str, typer.Option(help="Region model: paper (eq 7-14, cov x h) | calibrated.")
    ] = "paper",
    plot: Annotated[
        Path | None,
        typer.Option(help="Write the calibration plot (coverage vs horizon, both models; PNG)."),
    ] = None,
    adapt: Annotated[
        bool,
        typer.Option(
            "--adapt/--no-adapt",
            help="Calibrated model: rescale it online to the recording (causal; default) "
            "or use the fitted offline model alone.",
        ),
    ] = True,
    dt: Annotated[
        float | None,
        typer.Option(
            help="Seconds between consecutive annotations (one frame step) of the file. "
            "Default: the frame step x 0.04 s, the standard files' clock (0.4 s for them)."
        ),
    ] = None,
    model_file: Annotated[
        Path | None,
        typer.Option(
            "--model-file",
            help="Calibrated model: the model file to use (written by probavoid fit --out) "
            "instead of the shipped fit.",
        ),
    ] = None,
    as_json: JsonOpt = False,
) -> None:
    """Score the prediction regions on a recording of real pedestrians.

    Constant-velocity prediction (eq 1): ADE/FDE over 8 observed and 12 predicted
    positions, the coverage of the region at each horizon 1 to 12, and its negative
    log-likelihood. The calibrated model adapts online to the recording (coverage) and
    also reports its offline figures (coverage_offline); it is the shipped fit, or the
    model file given with --model-file. Each coverage has its 95 % interval, resampling
    whole tracks (coverage_ci95; in brackets in the table).
    """
    from probavoid.calibration import MODELS, CalibratedModel, PredictionModel, evaluate_model
    from probavoid.data.ethucy import load_ethucy

    try:
        if model not in MODELS:
            raise UsageError(f"--model: unknown name {model!r} (known: {', '.join(MODELS)})")
        if model_file is not None and model != "calibrated":
            raise UsageError(f"--model-file: only with --model calibrated, not --model {model}")
        fitted = CalibratedModel()
        if model_file is not None:
            from probavoid.calibration import read_model_file

            stored = read_model_file(model_file)
            fitted = stored.model
            if stored.k != k:
                warnings.warn(
                    f"{model_file}: the model was calibrated for k = {stored.k:g}, "
                    f"used here with --k {k:g}",
                    stacklevel=1,
                )
        calibration = fitted if adapt else fitted.offline()
        chosen = cast(PredictionModel, model)
        rec = load_ethucy(data, dt=dt)
        result = evaluate_model(rec, chosen, k=k, window=window, calibration=calibration)
        if plot is not None:
            from probavoid.calibration_plot import plot_calibration
            from probavoid.plot import save

            other: PredictionModel = "calibrated" if model == "paper" else "paper"
            both: dict[str, Any] = {
                model: result,
                other: evaluate_model(rec, other, k=k, window=window, calibration=calibration),
            }
            save(plot_calibration(both, title=f"Calibration on {data.name}"), plot)
    except (ValueError, OSError) as exc:
        _fail(str(exc))
    if as_json:
        _print_json(result)
        return
    table = Table(title=f"Prediction on {data.name} ({result['windows']} windows, {model} model)")
    table.add_column("metric")
    table.add_column("value", justify="right")
    offline = result.get("coverage_offline") if adapt else None
    if offline is not None:
        table.add_column("offline", justify="right")

    def row(name: str, value: str, off: str = "") -> None:
        table.add_row(escape(name), value, *((off,) if offline is not None else ()))

    def nats(v: float) -> str:
        return f"{v:.3f}" if math.isfinite(v) else "inf (singular regions)"

    row("ADE [m]", f"{result['ade']:.3f}")
    row("FDE [m]", f"{result['fde']:.3f}")
    ci = result["coverage_ci95"]
    for h, cov in result["coverage"].items():
        value = f"{cov:.3f} [{ci[h][0]:.3f}–{ci[h][1]:.3f}]"
        row(f"coverage h={h}", value, f"{offline[h]:.3f}" if offline else "")
    row("nominal", f"{result['nominal']:.3f}")
    row("NLL [nats]", nats(result["nll"]), nats(result["nll_offline"]) if offline else "")
    row("singular regions", f"{result['singular_fraction']:.3f}")
    out.print(table)
    if plot is not None:
        out.print(f"calibration plot written to {plot}")


@app.command()
def fit(
    data: Annotated[
        list[Path] | None,
        typer.Option(help="ETH/UCY file(s) to fit on (default: the development scenes)."),
    ] = None,
    k: Annotated[float, typer.Option(help="Mahalanobis radius to calibrate.")] = 2.0,
    max_evals: Annotated[int, typer.Option(help="Objective evaluations per pass.")] = 4000,
    loso: Annotated[
        bool,
        typer.Option("--loso", help="Also print the leave-one-scene-out coverage table."),
    ] = False,
    out_file: Annotated[
        Path | None,
        typer.Option(
            "--out",
            help="Write the fitted model to this model file (JSON), for --model-file of "
            "predict, run and bench.",
        ),
    ] = None,
    as_json: JsonOpt = False,
) -> None:
    """Fit the calibrated region model and print its parameters and coverage.

    The model (global terms, per-track adaptation) is fitted on the given files, by
    default every file of the data directory. With --out FILE the fitted model is written
    to a model file that predict, run and bench load with --model-file FILE; without it
    nothing is written. A fit never changes the shipped defaults. With --loso each scene
    is also scored by the model fitted on the others.
    """
    from probavoid.calibration import fit_calibration, loso_calibration
    from probavoid.data.ethucy import default_data_files

    try:
        files = list(data) if data else default_data_files()
        if not files:
            raise UsageError("--data: no files given and none found in the default data dir")
        if max_evals < 10:
            raise UsageError(f"--max-evals: must be >= 10, got {max_evals}")
        if out_file is not None:  # fail before the fit, not after it
            if out_file.is_dir():
                raise UsageError(f"--out: {out_file} is a directory, expected a file name")
            if not out_file.parent.is_dir():
                raise UsageError(f"--out: {out_file}: directory {out_file.parent} does not exist")
        result = fit_calibration(files, k=k, max_evals=max_evals)
        held = loso_calibration(files, k=k, max_evals=max_evals) if loso else None
    except ValueError as exc:
        _fail(str(exc))
    if out_file is not None:
        try:
            result.model.save(out_file, k=k, fitted_on=result.files)
        except OSError as exc:
            _fail(f"--out: {out_file}: cannot be written ({exc.strerror or exc})")
    obj: dict[str, Any] = {
        "files": result.files,
        "model": result.model.to_dict(),
        "objective": result.objective,
        "evaluations": result.evaluations,
        "coverage": result.coverage,
        "nominal": 1.0 - math.exp(-(k**2) / 2.0),
    }
    if out_file is not None:
        obj["out"] = str(out_file)
    if held is not None:
        obj["loso"] = {
            name: {
                "coverage": r["coverage"],
                "coverage_offline": r["coverage_offline"],
                "nll": r["nll"],
                "nll_offline": r["nll_offline"],
                "windows": r["windows"],
                "model": held.models[name].to_dict(),
            }
            for name, r in held.held_out.items()
        }
    if as_json:
        _print_json(obj)
        return
    table = Table(title="Fitted CalibratedModel")
    table.add_column("parameter")
    table.add_column("value", justify="right")
    for name, value in result.model.to_dict().items():
        table.add_row(name, "off" if value is None else f"{value:.6g}")
    out.print(table)
    cov_table = Table(title=f"Coverage after the fit, offline model (nominal {obj['nominal']:.3f})")
    cov_table.add_column("scene")
    for h in ("1", "4", "8", "12"):
        cov_table.add_column(f"h={h}", justify="right")
    for name, cov in result.coverage.items():
        cov_table.add_row(name, *(f"{cov[h]:.3f}" for h in ("1", "4", "8", "12")))
    out.print(cov_table)
    if held is not None:
        loso_table = Table(
            title="Leave-one-scene-out: each scene, model fitted on the others "
            "(adapted online to the scene; offline: without)"
        )
        loso_table.add_column("held-out scene")
        loso_table.add_column("model")
        for h in ("1", "4", "8", "12"):
            loso_table.add_column(f"h={h}", justify="right")
        loso_table.add_column("NLL", justify="right")
        for name, r in held.held_out.items():
            for label, cov, nll in (
                ("adapted", r["coverage"], r["nll"]),
                ("offline", r["coverage_offline"], r["nll_offline"]),
            ):
                loso_table.add_row(
                    name if label == "adapted" else "",
                    label,
                    *(f"{cov[h]:.3f}" for h in ("1", "4", "8", "12")),
                    f"{nll:.3f}",
                )
        out.print(loso_table)
    if out_file is not None:
        out.print(f"model written to {out_file}", markup=False, highlight=False, soft_wrap=True)


def _progress() -> Any:
    """The progress bar of long runs, on stderr (stdout stays clean for --json)."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    return Progress(
        "[progress.description]{task.description}",
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=err,
        transient=True,
    )


# Options shared by the suite commands (bench, sweep): one declaration each.
SuiteOpt = Annotated[str, typer.Option(help="paper | crowd | ethucy | dense | doorway")]
FirstSeedOpt = Annotated[int, typer.Option("--first-seed", help="First seed S (seeds S..S+N-1).")]
PatternOpt = Annotated[str | None, typer.Option(help="Paper suite: only this pattern.")]
DataOpt = Annotated[list[Path] | None, typer.Option(help="ETH/UCY file(s) for the ethucy suite.")]
HumansOpt = Annotated[
    int | None,
    typer.Option(help="Crowd and doorway suites: number of humans (default 5 and 3)."),
]
KinematicsOpt = Annotated[
    str | None,
    typer.Option(
        help="The robot's motion model: holonomic, unicycle, diff-drive or crowdnav-unicycle "
        "(default: holonomic, the doorway's unicycle). Limits with --param robot.NAME=VALUE "
        "(e.g. robot.w_max=1.0)."
    ),
]
VariantOpt = Annotated[
    str | None, typer.Option(help="Dense suite: randomised (default) or fixed.")
]
VisibleOpt = Annotated[
    bool, typer.Option("--visible", help="Crowd and dense suites: the humans see the robot.")
]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print one JSON object.")]


def _split_planners(text: str) -> list[str]:
    names = [p.strip() for p in text.split(",") if p.strip()]
    if not names:
        raise UsageError("--planners: give at least one planner name")
    return list(dict.fromkeys(names))


def _robot_params(items: list[str] | None) -> tuple[list[str], dict[str, Any]]:
    """``--param robot.w_max=1.0`` sets a limit of the robot's model: those out of the
    ``--param`` items, and the rest."""
    rest, limits = [], {}
    for item in items or []:
        name, sep, _ = item.partition("=")
        if sep and name.strip().startswith("robot."):
            (key, value), = parse_params([item]).items()
            limits[key.removeprefix("robot.")] = value
        else:
            rest.append(item)
    return rest, limits


def _planner_params(items: list[str] | None, planners: list[str]) -> dict[str, dict[str, Any]]:
    """``--param paper.c1=0.02`` applies to one planner, ``--param c1=0.02`` to all listed."""
    out: dict[str, dict[str, Any]] = {p: {} for p in planners}
    for name, value in parse_params(items).items():
        planner, dot, key = name.rpartition(".")
        targets = [planner] if dot else planners
        for t in targets:
            if t not in out:
                raise UsageError(f"--param {name}: planner {t!r} is not in --planners")
            out[t][key] = value
    return out


@app.command()
def bench(
    suite: SuiteOpt = "paper",
    planners: Annotated[
        str, typer.Option(help="Comma-separated planner names.")
    ] = "straight,apf,paper",
    episodes: Annotated[
        int | None,
        typer.Option(
            help="Seeds per pattern (paper), episodes (crowd), "
            "pedestrians per file (ethucy; default all)."
        ),
    ] = None,
    first_seed: FirstSeedOpt = 0,
    pattern: PatternOpt = None,
    data: DataOpt = None,
    dt: Annotated[
        float | None,
        typer.Option(
            help="ethucy: seconds between the files' annotations. Default: the frame step "
            "x 0.04 s, the standard files' clock (0.4 s for them)."
        ),
    ] = None,
    humans: HumansOpt = None,
    variant: VariantOpt = None,
    visible: VisibleOpt = False,
    kinematics: KinematicsOpt = None,
    perception: PerceptionOpt = None,
    param: Annotated[
        list[str] | None, typer.Option("--param", help="Planner parameter [PLANNER.]NAME=VALUE.")
    ] = None,
    out_dir: Annotated[
        Path | None,
        typer.Option(
            "--out",
            help="Write per-episode tables and plots here; every finished episode is "
            "committed to SUITE_episodes.jsonl as it finishes.",
        ),
    ] = None,
    resume: Annotated[
        bool,
        typer.Option(help="Continue an interrupted run in --out: skip its finished episodes."),
    ] = False,
    bag_dir: Annotated[
        Path | None,
        typer.Option(
            "--bag",
            help="Also write every episode of the listed planners as a rosbag2 directory "
            "DIR/PLANNER/GROUP/SEED (docs/rosbag.md; each episode is run once more for it). "
            "DIR must not exist. Nothing is written without it.",
        ),
    ] = None,
    model_file: Annotated[
        Path | None,
        typer.Option(
            "--model-file",
            help="Model file (written by probavoid fit --out) for every planner that takes a "
            "calibrated model (predictive): the same as --param PLANNER.model=FILE for each.",
        ),
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option(
            help="Local processes the episodes are spread over (default: every core this "
            "process may use). The results do not depend on it."
        ),
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(
            help="Address of a dask.distributed scheduler to run the episodes on instead "
            "(its workers need probavoid and the data files)."
        ),
    ] = None,
    as_json: JsonOpt = False,
) -> None:
    """Run planners over a benchmark suite and report the per-planner table."""
    from probavoid import bench as B
    from probavoid import results as R
    from probavoid.parallel import SuiteRequest, default_workers, run_bench_parallel

    store: R.ResultStore | None = None
    try:
        names = _split_planners(planners)
        param, robot = _robot_params(param)
        params = _planner_params(param, names)
        for p in names:  # the suite protocol's peers, unless the command line says otherwise
            params[p] = {**B.suite_planner_defaults(suite, p), **params[p]}
        if model_file is not None:
            from probavoid.calibration import CalibratedModel, calibrated_model_planners

            takers = calibrated_model_planners(names)
            if not takers:
                raise UsageError(
                    f"--model-file: none of the planners {', '.join(names)} takes a calibrated "
                    "model (predictive does)"
                )
            CalibratedModel.load(model_file)  # a bad file is one line naming it, now
            for p in takers:
                if "model" in params[p]:
                    raise UsageError(
                        f"--model-file: --param {p}.model is given too; give one of them"
                    )
                params[p]["model"] = str(model_file)
        if humans is not None and humans < 1:
            raise UsageError(f"--humans: must be >= 1, got {humans}")
        if resume and out_dir is None:
            raise UsageError("--resume: needs --out DIR (the run to continue)")
        if bag_dir is not None and bag_dir.exists():
            raise UsageError(f"--bag: {bag_dir} exists already (bags are never overwritten)")
        if dt is not None and not (math.isfinite(dt) and dt > 0):
            raise UsageError(f"--dt: must be finite and > 0, got {dt}")
        if workers is not None and workers < 1:
            raise UsageError(f"--workers: must be >= 1, got {workers}")
        if workers is not None and scheduler is not None:
            raise UsageError("--workers: the --scheduler's cluster has its own; give one of them")
        if perception is not None:
            _perception_arg(perception)  # a bad name is one line naming it, now
        request = SuiteRequest.of(
            suite, episodes, first_seed, pattern, data, humans, dt, variant=variant,
            visible=visible, kinematics=kinematics, robot=robot, perception=perception,
        )  # fmt: skip
        specs = request.specs()
        n_workers = default_workers() if workers is None else workers
        probe = "straight" not in names
        run_names = names + (["straight"] if probe else [])
        for p in run_names:
            make_planner_checked(p, params.get(p, {}))
        total = len(specs) * len(run_names)
        if out_dir is not None:
            store = R.ResultStore(out_dir / f"{suite}_episodes.jsonl", resume=resume)
            total = R.pending_bench(specs, run_names, params, store)
        with _progress() as progress:
            task = progress.add_task(f"{suite}", total=total)
            if store is None:
                df = run_bench_parallel(
                    request, run_names, params, workers=n_workers, scheduler=scheduler,
                    on_episode=lambda row: progress.advance(task),
                )  # fmt: skip
            else:
                df = R.resumable_bench(
                    specs, run_names, params, store, lambda row: progress.advance(task),
                    request=request, workers=n_workers, scheduler=scheduler,
                )  # fmt: skip
    except ValueError as exc:
        _fail(str(exc))
    finally:
        if store is not None:
            store.close()
    reference = "human" if "human" in names else "straight"
    summary_all = B.summarize(df, reference=reference)
    result: dict[str, Any] = {
        "suite": suite,
        "planners": {n: summary_all[n] for n in names},
        "difficulty": {"planner": "straight", "collision_rate": B.difficulty(df)},
        "episodes": len(specs),
        "first_seed": first_seed,
    }
    if perception:
        result["perception"] = perception
    if df["group"].nunique() > 1:  # patterns or scenes, each on its own
        result["groups"] = {
            str(g): {
                "planners": B.summarize(d, reference=reference),
                "difficulty": B.difficulty(d),
            }
            for g, d in df.groupby("group", sort=False)
        }
    if out_dir is not None:
        _write_bench_outputs(out_dir, suite, df, specs, names)
    if bag_dir is not None:
        _write_bench_bags(bag_dir, specs, names, params)
    if as_json:
        _print_json(result)
        return
    table = Table(
        title=f"{suite} suite, {len(specs)} episodes per planner "
        f"(difficulty: straight collides in {result['difficulty']['collision_rate']:.1%})"
    )
    table.add_column("planner")
    for key in ("succ", "coll", "t/o", "stuck", "time s", "path m", "clear m", "disc"):
        table.add_column(key, justify="right")
    for name, m in result["planners"].items():

        def f(v: Any, spec: str = ".3f") -> str:
            return "-" if v is None else format(v, spec)

        table.add_row(
            name,
            f(m["success_rate"]),
            f(m["collision_rate"]),
            f(m["timeout_rate"]),
            f(m["stuck_rate"]),
            f(m["mean_time_s"], ".2f"),
            f(m["mean_path_length"], ".2f"),
            f(m["mean_min_clearance"]),
            f(m["discomfort_frequency"]),
        )
    table.caption = "collision rate, exact 95 % interval (--json: one per rate): " + ", ".join(
        f"{name} {lo:.3f}–{hi:.3f}"
        for name, (lo, hi) in ((n, m["collision_ci95"]) for n, m in result["planners"].items())
    )
    out.print(table)


def make_planner_checked(name: str, params: dict[str, Any]) -> None:
    """Fail fast (before any file is touched) on a bad planner name or parameter."""
    from probavoid.planners import make_planner

    try:
        make_planner(name, **params)
    except ValueError as exc:  # name the planner too, as the command line does
        text = str(exc)
        raise ValueError(text if text.startswith(("planner", "unknown planner"))
                         else f"planner {name!r}: {text}") from None  # fmt: skip


def _write_tables(df: Any, out_dir: Path, stem: str) -> None:
    """Parquet and CSV of ``df``, each written to a temporary file and renamed into place."""
    out_dir.mkdir(parents=True, exist_ok=True)
    for ext, write in (("parquet", df.to_parquet), ("csv", df.to_csv)):
        final = out_dir / f"{stem}.{ext}"
        tmp = final.with_name(f".{final.name}.tmp")
        write(tmp, index=False)
        tmp.replace(final)


def bench_bag_path(root: Path, planner: str, group: str, seed: int) -> Path:
    """Where ``bench --bag ROOT`` writes an episode: ``ROOT/PLANNER/GROUP/SEED`` (a group
    such as ``humans=5`` or a recording's file name kept to safe characters)."""
    import re

    safe = re.sub(r"[^A-Za-z0-9._=+-]", "_", str(group)) or "episodes"
    return root / planner / safe / str(seed)


def _write_bench_bags(
    root: Path, specs: Any, names: list[str], params: dict[str, dict[str, Any]]
) -> None:
    """Every episode of ``specs`` with each planner of ``names`` as a rosbag2 directory
    (the episode run once more, as :func:`probavoid.bench.run_episode` runs it)."""
    from probavoid import bench as B

    with _progress() as progress:
        task = progress.add_task("rosbag2", total=len(specs) * len(names))
        for spec in specs:
            for n in names:
                path = bench_bag_path(root, n, spec.group, spec.seed)
                try:
                    result = B.run_episode(spec, n, params.get(n, {}))
                except ValueError as exc:
                    _fail(str(exc))
                _write_episode_files(result, spec.scenario, n, params.get(n, {}), bag=path,
                                     quiet=True)
                progress.advance(task)
    err.print(f"{len(specs) * len(names)} rosbag2 episodes written to {root}", markup=False,
              highlight=False, soft_wrap=True)


def _write_bench_outputs(out_dir: Path, suite: str, df: Any, specs: Any, names: list[str]) -> None:
    from probavoid import bench as B
    from probavoid import plot as plotting

    _write_tables(df, out_dir, f"{suite}_episodes")
    plotting.save(
        plotting.plot_outcomes(df, title=f"{suite} suite"), out_dir / f"{suite}_outcomes.png"
    )
    plotting.save(
        plotting.plot_clearances(df, title=f"{suite} suite"), out_dir / f"{suite}_clearance.png"
    )
    spec = specs[0]
    sc = spec.scenario
    # Live humans (dense, doorway) react to each robot: every planner runs its own episode.
    tracks = None if sc.is_live else sc.tracks(spec.seed)
    results = {n: B.run_episode(spec, n, tracks=tracks) for n in names}
    drawn = {"goal": sc.goal, "robot_radius": sc.robot_radius, "static": sc.static}
    figure = plotting.plot_side_by_side if sc.is_live else plotting.plot_comparison
    plotting.save(figure(results, **drawn), out_dir / f"{suite}_trajectories.png")
    if sc.is_live:  # each planner met its own humans: a GIF each, with its own regions
        from probavoid.envs.render import write_episode_gif
        from probavoid.planners import make_planner
        from probavoid.sim.batch import episode_info

        for n, r in results.items():
            ran = make_planner(n)
            ran.reset(episode_info(sc, r.tracks))
            write_episode_gif(r, out_dir / f"{suite}_{n}_episode.gif", planner=ran, **drawn)
    else:
        plotting.animate_comparison(results, out_dir / f"{suite}_episode.gif", **drawn)
    # stderr: with --json, stdout holds the JSON object alone
    err.print(f"per-episode results and plots written to {out_dir}", soft_wrap=True)


@app.command()
def sweep(
    suite: SuiteOpt = "paper",
    planner: Annotated[str, typer.Option(help="Planner name.")] = "paper",
    grid: Annotated[
        list[str] | None, typer.Option("--grid", help="NAME=V1,V2,... (repeatable).")
    ] = None,
    episodes: Annotated[
        int | None, typer.Option(help="Episodes per grid point (per group).")
    ] = None,
    first_seed: FirstSeedOpt = 0,
    pattern: PatternOpt = None,
    data: DataOpt = None,
    humans: HumansOpt = None,
    variant: VariantOpt = None,
    visible: VisibleOpt = False,
    workers: Annotated[int, typer.Option(help="Local dask workers (processes).")] = 2,
    scheduler: Annotated[
        str | None, typer.Option(help="Address of an existing dask scheduler.")
    ] = None,
    out_dir: Annotated[
        Path | None,
        typer.Option(
            "--out",
            help="Write the rows here; finished episodes are committed to "
            "sweep_episodes.jsonl as they finish.",
        ),
    ] = None,
    resume: Annotated[
        bool,
        typer.Option(help="Continue an interrupted sweep in --out: skip its finished episodes."),
    ] = False,
    as_json: JsonOpt = False,
) -> None:
    """Run a grid of planner parameters over a suite's episodes on dask.distributed.

    Every grid point runs the same episodes; the table is the same for any number of
    workers.
    """
    from probavoid import results as R
    from probavoid import sweep as S

    store: R.ResultStore | None = None
    try:
        g = S.parse_grid(grid or [])
        n_points = len(S.grid_points(g))
        options = {"variant": variant, "visible": visible}
        if resume and out_dir is None:
            raise UsageError("--resume: needs --out DIR (the sweep to continue)")
        if out_dir is not None:
            for point in S.grid_points(g):
                make_planner_checked(planner, point)
            S.suite_episodes(  # validates
                suite, episodes, first_seed, pattern, data, humans, variant=variant,
                visible=visible,
            )  # fmt: skip
            store = R.ResultStore(out_dir / "sweep_episodes.jsonl", resume=resume)
        with _progress() as progress:
            task = progress.add_task(f"sweep {planner} on {suite}", total=None)
            if store is None:
                df = S.run_sweep(
                    suite,
                    planner,
                    g,
                    episodes,
                    first_seed,
                    pattern,
                    data,
                    humans,
                    workers=workers,
                    scheduler=scheduler,
                    on_task=lambda: progress.advance(task),
                    options=options,
                )
            else:
                df = R.resumable_sweep(
                    suite,
                    planner,
                    g,
                    store,
                    episodes,
                    first_seed,
                    pattern,
                    data,
                    humans,
                    workers=workers,
                    scheduler=scheduler,
                    chunk=10,  # a killed sweep loses at most one small task per worker
                    on_task=lambda: progress.advance(task),
                    options=options,
                )
        rows = S.sweep_table(df, g)
    except ValueError as exc:
        _fail(str(exc))
    finally:
        if store is not None:
            store.close()
    if out_dir is not None:
        _write_tables(df, out_dir, "sweep_episodes")
    if as_json:
        _print_json({"suite": suite, "planner": planner, "rows": rows})
        return
    table = Table(title=f"sweep: {planner} on {suite}, {n_points} grid points")
    for col in [*g, "success", "collision", "stuck", "time s", "clear m"]:
        table.add_column(col, justify="right")
    for r in rows:
        table.add_row(
            *[str(r[k]) for k in g],
            f"{r['success_rate']:.3f}",
            f"{r['collision_rate']:.3f}",
            f"{r['stuck_rate']:.3f}",
            "-" if r["mean_time_s"] is None else f"{r['mean_time_s']:.2f}",
            "-" if r["mean_min_clearance"] is None else f"{r['mean_min_clearance']:.3f}",
        )
    out.print(table)


# --- probavoid ros: the node on Zenoh (rmw_zenoh's wire format) ---------------------------

ros_app = typer.Typer(
    cls=_OneLineErrors,
    no_args_is_help=True,
    help="A planner as a ROS 2 node over Zenoh (rmw_zenoh's wire format; no ROS install).",
)


def _ros_extra() -> None:
    try:
        import rosbags  # noqa: F401
        import zenoh  # noqa: F401
    except ImportError as exc:
        _fail(f"the ros extra is not installed ({exc.name}): pip install 'probavoid[ros]'")


@ros_app.command(name="run")
def ros_run(
    config: Annotated[Path, typer.Argument(help="the node's YAML configuration")],
    stats_json: Annotated[Path | None, typer.Option(
        "--stats-json", help="write the node's statistics here on exit")] = None,
    seconds: Annotated[float | None, typer.Option(
        help="stop after this many seconds (default: at SIGINT / SIGTERM)")] = None,
) -> None:
    """Run the node until SIGINT / SIGTERM (zero velocity on the way out)."""
    import logging

    _ros_extra()
    from probavoid.ros.config import ConfigError, load_config
    from probavoid.ros.node import run as run_node

    try:
        cfg = load_config(config)
    except ConfigError as exc:
        _fail(str(exc))
    if seconds is not None and not (math.isfinite(seconds) and seconds > 0):
        _fail(f"--seconds: must be a positive number, got {seconds}")
    logging.basicConfig(level=logging.INFO, format="probavoid ros: %(message)s")
    stats = run_node(cfg, seconds=seconds, stats_path=str(stats_json) if stats_json else None)
    err.print(f"stopped: {stats.commands} commands, dropped {dict(stats.dropped) or 'nothing'}",
              markup=False, highlight=False)


@ros_app.command(name="config")
def ros_config() -> None:
    """Print an example configuration with every key and its default."""
    from probavoid.ros.config import EXAMPLE_YAML

    sys.stdout.write(EXAMPLE_YAML)


@ros_app.command(name="demo")
def ros_demo(
    seconds: Annotated[float, typer.Option(help="the episode's time limit")] = 30.0,
    as_json: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    garbage: Annotated[bool, typer.Option(
        "--garbage", help="a third publisher puts bad samples on the people and goal topics")
    ] = False,
    port: Annotated[int, typer.Option(help="the Zenoh router's port on 127.0.0.1")] = 7447,
    seed: Annotated[int, typer.Option(help="the crowd episode")] = 0,
    humans: Annotated[int, typer.Option(help="people in the crowd")] = 5,
    rate: Annotated[float, typer.Option(help="odometry and people rate, Hz")] = 20.0,
    planner: Annotated[str, typer.Option(help="the node's planner")] = "predictive",
    kinematics: Annotated[str, typer.Option(
        help="the robot: unicycle (v, omega) or holonomic (linear.x, linear.y)")] = "unicycle",
) -> None:
    """The node drives a simulated crowd-suite robot to its goal over Zenoh on localhost."""
    _ros_extra()
    from probavoid.planners import available_planners
    from probavoid.ros.demo import run_demo

    if not (math.isfinite(seconds) and 0 < seconds <= 3600):
        _fail(f"--seconds: must be in (0, 3600], got {seconds}")
    if not (math.isfinite(rate) and 0 < rate <= 200):
        _fail(f"--rate: must be in (0, 200] Hz, got {rate}")
    if not 1 <= port <= 65535:
        _fail(f"--port: must be in 1..65535, got {port}")
    if not 0 <= humans <= 50:
        _fail(f"--humans: must be in 0..50, got {humans}")
    if planner not in available_planners():
        _fail(f"--planner: unknown planner {planner!r} "
              f"(known: {', '.join(available_planners())})")
    if kinematics not in ("unicycle", "holonomic"):
        _fail(f"--kinematics: 'unicycle' or 'holonomic', got {kinematics!r}")
    try:
        summary = run_demo(seconds=seconds, port=port, seed=seed, humans=humans, rate=rate,
                           garbage=garbage, planner=planner, kinematics=kinematics)
    except (RuntimeError, TimeoutError) as exc:
        _fail(str(exc))
    if as_json:
        _print_json(summary)
        return
    lat = summary["latency_ms"]
    rows = {
        "reached goal": summary["reached_goal"], "collided": summary["collided"],
        "time to goal s": summary["time_to_goal_s"], "min clearance m": summary["min_clearance"],
        "commands": summary["commands"], "latency median ms": lat["median"],
        "latency p99 ms": lat["p99"], "late": summary["late"], "missing": summary["missing"],
        "dropped by the node": summary["node_dropped"] or "nothing",
    }
    out.print(_metrics_table(f"probavoid ros demo ({summary['router']})", rows))


app.add_typer(ros_app, name="ros")


def main() -> None:
    """Console-script entry point."""
    app()


if __name__ == "__main__":
    main()
