"""Command-line interface of pbxmat: parses, calls, prints and writes; no physics here."""

from __future__ import annotations

import functools
import hashlib
import math
import signal
import sys
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

from pbxmat.dropweight.limits import ELEMENT_SIZE, ELEMENT_SIZE_RANGE, MAX_DURATION, MAX_VELOCITY
from pbxmat.errors import InputError, PbxmatError, RunInterrupted, SolverError
from pbxmat.output import RunDirectory, claim_output
from pbxmat.parameters import load_parameters

#: exit status of every command (README, "Exit status")
EXIT_OK, EXIT_FAILURES, EXIT_INPUT, EXIT_SOLVER, EXIT_INTERRUPTED = 0, 1, 2, 3, 130

PARAMS_HELP = "parameter file (TOML); default: the shipped pbx_hmx95.toml"
OVERRIDE_HELP = "override a parameter, e.g. -p crack.mu_s=0.3 (repeatable)"


class FiniteRange(click.FloatRange):
    """A click.FloatRange that also refuses nan (which compares false with both ends)."""

    def convert(self, value: Any, param: click.Parameter | None,
                ctx: click.Context | None) -> Any:
        number = super().convert(value, param, ctx)
        if not math.isfinite(number):
            self.fail(f"{value!r} is not a finite number", param, ctx)
        return number

    def _describe_range(self) -> str:  # click writes "x<=None" for a range without ends
        return "finite" if self.min is None and self.max is None else super()._describe_range()


#: impact velocities the drop-weight column accepts [m/s]
VELOCITY = FiniteRange(0.0, MAX_VELOCITY, min_open=True)
#: output times of a material-point run: each costs about 1 ms (CVODE output, control solve,
#: hot-spot forcing grid), so the upper end is about 10 s of outputs
N_OUT = click.IntRange(2, 10_001)


def _stop(signum: int, _frame: Any) -> None:
    """SIGTERM and SIGHUP stop a run as Ctrl-C does (its finished evaluations are kept)."""
    raise RunInterrupted(f"stopped by {signal.Signals(signum).name}")


def user_errors(func: Callable[..., Any]) -> Callable[..., Any]:
    """Report the errors a user meets in one line on stderr, without a traceback, with the exit
    status that names them: bad input (InputError) 2, a solver failure on valid input
    (SolverError) 3, Ctrl-C, SIGTERM, SIGHUP or a lost worker 130 (the worker processes are
    stopped by the executor; the line says how to resume when evaluations were kept)."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        main_thread = threading.current_thread() is threading.main_thread()
        handlers = {s: signal.signal(s, _stop) for s in (signal.SIGTERM, signal.SIGHUP)
                    } if main_thread else {}
        try:
            return func(*args, **kwargs)
        except PbxmatError as exc:
            for line in str(exc).splitlines():
                click.echo(f"error: {line}", err=True)
            sys.exit(EXIT_SOLVER if isinstance(exc, SolverError) else EXIT_INPUT)
        except KeyboardInterrupt as exc:
            click.echo(f"error: {exc if isinstance(exc, RunInterrupted) else 'interrupted'}",
                       err=True)
            sys.exit(EXIT_INTERRUPTED)
        finally:
            for number, handler in handlers.items():
                signal.signal(number, handler)

    return wrapper


#: options that say how or where a run computes, not what: a resumed run may change them
EXECUTION_OPTIONS = frozenset({"out_dir", "overwrite", "resume", "as_json", "workers",
                               "scheduler"})


def run_inputs(command: str, options: dict[str, Any]) -> dict[str, Any]:
    """What a run computes, for its journal (pbxmat.journal): the command, every option but
    the EXECUTION_OPTIONS, and the SHA-256 of each input file named."""
    ctx = click.get_current_context()
    files = {p.name for p in ctx.command.params if isinstance(p.type, click.Path)}
    inputs: dict[str, Any] = {"command": command}
    for name, value in sorted(options.items()):
        if name in EXECUTION_OPTIONS:
            continue
        inputs[name] = value
        if name in files and value is not None and Path(value).is_file():
            inputs[f"{name} sha256"] = hashlib.sha256(Path(value).read_bytes()).hexdigest()
    return inputs


def output_directory(command: str, resumable: bool = False
                     ) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Claim the command's --out before it does anything (pbxmat.output.claim_output: checked,
    proved writable, locked against a second run) and pass it as ``run``; ``resumable``
    commands also take --resume and open the run's journal (``run.journal``, for the
    executor), which keeps every finished evaluation until the results are written."""

    def decorate(func: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(func)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            resume = kwargs.pop("resume", False)
            if kwargs["out_dir"] is None:
                if resume:
                    raise InputError("--resume: continues a run written to --out; give --out")
                return func(*args, run=None, **kwargs)
            with claim_output(kwargs["out_dir"], overwrite=kwargs["overwrite"], resume=resume,
                              command=f"pbxmat {command}") as run:
                if resumable:
                    run.open_journal(run_inputs(command, kwargs))
                return func(*args, run=run, **kwargs)

        return wrapper

    return decorate


def resume_option(func: Callable[..., Any]) -> Callable[..., Any]:
    """The --resume flag of the commands that journal their evaluations (pbxmat.journal)."""
    return click.option("--resume", is_flag=True,
                        help="continue an interrupted run onto the same --out from its journal "
                             "of finished evaluations (same inputs and code)")(func)


def overwrite_option(func: Callable[..., Any]) -> Callable[..., Any]:
    """The --overwrite flag of every command that writes a directory (pbxmat.output)."""
    return click.option("--overwrite", is_flag=True,
                        help="replace the --out directory of an earlier pbxmat run (never a "
                             "directory pbxmat did not write)")(func)


def workers_option(func: Callable[..., Any]) -> Callable[..., Any]:
    """The --workers option: evaluations at once, capped at the usable cores."""
    return click.option("--workers", default=2, show_default=True, type=click.IntRange(min=1),
                        help="velocities per round, in parallel: 1 bisection, 2 trisection "
                             "(at most the usable cores)")(func)


def usable_workers(workers: int, scheduler: str | None = None) -> int:
    """``workers`` capped at the usable cores (the local kinds of ``scheduler``), with the
    one-line notice on stderr."""
    from criteria.executor import check_workers

    workers, notice = check_workers(workers, scheduler)
    if notice:
        click.echo(notice, err=True)
    return workers


def params_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """The --params FILE and -p key=value options shared by every command."""
    func = click.option("-p", "overrides", multiple=True, metavar="KEY=VALUE",
                        help=OVERRIDE_HELP)(func)
    return click.option("--params", "params_file", type=click.Path(dir_okay=False),
                        default=None, help=PARAMS_HELP)(func)


class OneLineUsageErrors(click.Command):
    """A command whose option errors (missing value, not a number, out of range) print one
    ``error:`` line on stderr and exit with status 2, like a PbxmatError."""

    def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
        try:
            return super().parse_args(ctx, args)
        except click.UsageError as exc:
            click.echo(f"error: {exc.format_message()}", err=True)
            ctx.exit(EXIT_INPUT)


class PbxmatGroup(click.Group):
    """The command group: every command, and an unknown command, report usage errors in one
    line."""

    command_class = OneLineUsageErrors

    def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
        given = bool(args)  # the parser consumes the list
        try:
            return super().parse_args(ctx, args)
        except click.UsageError as exc:
            if not given:  # no command at all: click shows the help
                raise
            click.echo(f"error: {exc.format_message()}", err=True)
            ctx.exit(EXIT_INPUT)

    def resolve_command(self, ctx: click.Context, args: list[str]) -> Any:
        try:
            return super().resolve_command(ctx, args)
        except click.UsageError as exc:
            click.echo(f"error: {exc.format_message()} (commands: "
                       f"{', '.join(self.list_commands(ctx))})", err=True)
            ctx.exit(EXIT_INPUT)


def column_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """The --cells and --duration options of the drop-weight column."""
    func = click.option("--duration", default=300e-6, show_default=True,
                        type=FiniteRange(1e-6, MAX_DURATION),
                        help="simulated time [s] (at least one 1 us sample of the points)")(func)
    return click.option("--cells", default=40, show_default=True, type=click.IntRange(4, 2000),
                        help="tablet cells of the column")(func)


def model_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """The --model and --element-size options of the commands that run the drop-weight test."""

    func = click.option("--element-size", "element_size", default=None,
                        type=FiniteRange(*ELEMENT_SIZE_RANGE),
                        help=f"element size of --model rz [m] [default: {ELEMENT_SIZE:g}, the "
                             "tablet in 20 x 10 elements]")(func)
    return click.option("--model", default="column", show_default=True,
                        type=click.Choice(["column", "rz"]),
                        help="drop-weight model: the 1D column or the 2D axisymmetric r-z "
                             "model (docs/model.md sections 9, 9.1)")(func)


def model_settings(model: str, cells: int, element_size: float | None) -> dict[str, Any]:
    """The checked settings of --model: {"model", "cells"} or {"model", "element_size_m"};
    --cells given with rz or --element-size with the column is one error line (exit 2)."""
    from click.core import ParameterSource

    from pbxmat.dropweight.run import model_options as check

    given = click.get_current_context().get_parameter_source("cells") != ParameterSource.DEFAULT
    options = check(model, cells if model == "column" or given else None, element_size)
    if model == "column":
        return {"model": model, **options}
    return {"model": model, "element_size_m": options["element_size"]}


def _evaluator_settings(settings: dict[str, Any]) -> dict[str, Any]:
    """The evaluators' keywords of ``model_settings``: model and element_size_m."""
    return {"model": settings["model"], "element_size_m": settings.get("element_size_m")}


def executor_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """The --scheduler option shared by the commands that run independent evaluations."""
    return click.option("--scheduler", default=None, metavar="ADDRESS",
                        help="where independent evaluations run: a local process pool "
                             "(default), local-dask (a Dask LocalCluster) or tcp://HOST:PORT "
                             "(a Dask scheduler)")(func)


@click.group(cls=PbxmatGroup)
@click.version_option(package_name="pbxmat")
def main() -> None:
    """pbxmat: drop-weight impact sensitivity of pressed PBX from physics.

    Exit status: 0 done, 1 done with failures (a sweep velocity, a fit that did not converge),
    2 bad input (nothing written), 3 a solver failure on valid input, 130 interrupted.
    """


@main.command("params")
@params_options
@user_errors
def params_cmd(params_file: str | None, overrides: tuple[str, ...]) -> None:
    """Validate a parameter file (with overrides) and print it."""
    params = load_parameters(params_file, overrides)
    click.echo(params.to_toml())


#: options of each mode of `pbxmat calibrate` (the other mode refuses them)
FIT_OPTIONS = ("meta_file", "fit_names", "bound_texts", "n_out")
TARGET_OPTIONS = ("levers_file", "design", "n_design", "seed", "starts", "full_budget",
                  "margin", "cells", "duration", "workers", "scheduler")


@main.command("calibrate")
@click.argument("data", type=click.Path(dir_okay=False), required=False)
@click.option("--targets", "targets_file", type=click.Path(dir_okay=False), default=None,
              help="calibrate to the targets of this TOML file (docs/calibration.md) instead of "
                   "fitting curves of DATA")
@click.option("--meta", "meta_file", type=click.Path(dir_okay=False), default=None,
              help="DATA: test metadata (TOML); default: NAME.meta.toml beside NAME.csv")
@click.option("--fit", "fit_names", default=None, metavar="NAMES",
              help="DATA: comma-separated parameters: sigma0,h,n,C,K0,c0,f0,mu_s or "
                   "section.name")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False),
              help="output directory (DATA: fitted.toml, fit.png, residuals.csv, summary.json; "
                   "--targets: calibration.csv, report.json, score.png, calibrated.toml)")
@overwrite_option
@resume_option
@click.option("--bound", "bound_texts", multiple=True, metavar="NAME=LO:HI",
              help="DATA: search bounds in SI units, overriding the defaults (repeatable)")
@click.option("--max-evals", default=None, type=click.IntRange(1, 10_000),
              help="DATA: least-squares evaluation budget (finite-difference Jacobians on "
                   "top) [default: 40]; --targets: candidates per local optimisation "
                   "[default: 100]")
@click.option("--n-out", default=None, type=N_OUT,
              help="DATA: output times per model run [default: 40]")
@click.option("--levers", "levers_file", type=click.Path(dir_okay=False), default=None,
              help="--targets: the levers and their ranges (TOML), e.g. "
                   "data/calibration/levers_v4.toml")
@click.option("--design", type=click.Choice(["sobol", "lhs"]), default="sobol",
              show_default=True, help="--targets: design of experiments")
@click.option("--n-design", type=click.IntRange(min=1), default=64, show_default=True,
              help="--targets: design points (Sobol': a power of two)")
@click.option("--seed", type=click.IntRange(min=0), default=1, show_default=True,
              help="--targets: seed of the design")
@click.option("--starts", type=click.IntRange(min=0), default=2, show_default=True,
              help="--targets: local optimisations from the best design points")
@click.option("--full-budget", type=click.IntRange(min=1), default=8, show_default=True,
              help="--targets: design points taken through the expensive targets, at most")
@click.option("--margin", type=click.FloatRange(0.0), default=1.0, show_default=True,
              help="--targets: run the expensive targets for a set whose cheap and medium "
                   "score is within this of the best one's (inf: whenever it may still win)")
@column_options
@executor_options
@click.option("--workers", default=2, show_default=True, type=click.IntRange(min=1),
              help="--targets: model runs at once (at most the usable cores)")
@click.option("--json", "as_json", is_flag=True, help="print summary.json (DATA) or "
                                                       "report.json (--targets) instead of a table")
@params_options
@user_errors
@output_directory("calibrate", resumable=True)
def calibrate_cmd(data: str | None, targets_file: str | None, meta_file: str | None,
                  fit_names: str | None, out_dir: str, overwrite: bool,
                  bound_texts: tuple[str, ...], max_evals: int | None, n_out: int | None,
                  levers_file: str | None, design: str, n_design: int, seed: int, starts: int,
                  full_budget: int, margin: float, cells: int, duration: float,
                  scheduler: str | None, workers: int, as_json: bool,
                  params_file: str | None, overrides: tuple[str, ...],
                  run: RunDirectory) -> None:
    """Fit calibration parameters to compression tests at several strain rates (DATA,
    docs/data.md), or calibrate levers to material-point and drop-weight targets (--targets,
    docs/calibration.md).

    Exit status 0 if the fit converged (DATA) or the best set has a value for every target
    (--targets), 1 if not (outputs are still written), 2 on bad input (nothing written), 3 if
    the model failed at a trial parameter set (DATA).
    """
    from pbxmat.errors import InputError

    ctx = click.get_current_context()
    given = {name for name in (*FIT_OPTIONS, *TARGET_OPTIONS)
             if ctx.get_parameter_source(name) is not click.core.ParameterSource.DEFAULT}
    if (data is None) == (targets_file is None):
        raise InputError("calibrate: give either DATA (curve fitting, with --fit) or --targets "
                         "FILE (with --levers), not both")
    if targets_file is None:
        wrong = sorted(given & set(TARGET_OPTIONS))
        if wrong:
            raise InputError(f"--{wrong[0].removesuffix('_file').replace('_', '-')}: only with "
                             "--targets, not with DATA")
        if fit_names is None:
            raise InputError("--fit: required with DATA, e.g. --fit sigma0,h,n,C")
        _fit_curves(run, data, meta_file, fit_names, bound_texts,
                    40 if max_evals is None else max_evals, 40 if n_out is None else n_out,
                    as_json, params_file, overrides)
        return
    wrong = sorted(given & set(FIT_OPTIONS))
    if wrong:
        option = {"meta_file": "meta", "fit_names": "fit", "bound_texts": "bound"}.get(
            wrong[0], wrong[0].replace("_", "-"))
        raise InputError(f"--{option}: only with DATA, not with --targets")
    if levers_file is None:
        raise InputError("--levers: required with --targets, e.g. --levers "
                         "data/calibration/levers_v4.toml")
    _calibrate_to_targets(run, targets_file, levers_file,
                          100 if max_evals is None else max_evals, design, n_design, seed,
                          starts, full_budget, margin, cells, duration, scheduler, workers,
                          as_json, params_file, overrides)


def _fit_curves(run: RunDirectory, data: str, meta_file: str | None, fit_names: str,
                bound_texts: tuple[str, ...], max_evals: int, n_out: int, as_json: bool,
                params_file: str | None, overrides: tuple[str, ...]) -> None:
    """`pbxmat calibrate DATA --fit ...` (docs/data.md), its runs journalled in ``run``."""
    from pbxmat.calibration.data import load_dataset
    from pbxmat.calibration.fit import calibrate, parse_bound
    from pbxmat.calibration.objective import driver_forward
    from pbxmat.calibration.report import plot_fit
    from pbxmat.output import atomic_directory, dumps

    dataset = load_dataset(data, meta_file)
    params = load_parameters(params_file, overrides)
    bounds = dict(parse_bound(text) for text in bound_texts)
    result = calibrate(dataset, params, fit_names.split(","), bounds=bounds, n_out=n_out,
                       forward=run.journal.memoised(driver_forward), max_evaluations=max_evals,
                       progress=sys.stderr)
    summary = dumps(result.summary())
    with atomic_directory(run.text, overwrite=run.overwrite, command="pbxmat calibrate") as tmp:
        (tmp / "fitted.toml").write_text(result.params.to_toml(result.header()))
        plot_fit(result, tmp / "fit.png")
        result.residuals.to_csv(tmp / "residuals.csv", index=False)
        (tmp / "summary.json").write_text(summary + "\n")
    click.echo(summary if as_json else result.table())
    if not result.converged:
        click.echo(f"warning: {result.statement()}", err=True)
        sys.exit(EXIT_FAILURES)


def _calibrate_to_targets(run: RunDirectory, targets_file: str, levers_file: str,
                          max_evals: int, design: str, n_design: int, seed: int, starts: int,
                          full_budget: int, margin: float, cells: int, duration: float,
                          scheduler: str | None, workers: int, as_json: bool,
                          params_file: str | None, overrides: tuple[str, ...]) -> None:
    """`pbxmat calibrate --targets FILE --levers FILE` (docs/calibration.md), every model run
    journalled in ``run``."""
    from criteria.calibration import (
        SearchSettings,
        calibrate_to_targets,
        check_levers,
        load_targets,
        read_levers,
    )
    from criteria.calibration.report import calibration_report, report_text, write_outputs
    from criteria.executor import check_scheduler, open_executor
    from pbxmat.dropweight.run import load_kernels
    from pbxmat.output import atomic_directory, dumps

    targets = load_targets(targets_file, cells=cells, duration_s=duration)
    params = load_parameters(params_file, overrides)
    box = check_levers(read_levers(levers_file), params, origin=f"--levers {levers_file}")
    settings = SearchSettings(design, n_design, seed, starts, max_evals, full_budget, margin)
    settings.check()
    scheduler = check_scheduler(scheduler)
    workers = usable_workers(workers, scheduler)
    load = functools.partial(load_kernels, params, stream=sys.stderr)  # before the pool forks
    with open_executor(scheduler, workers, prepare=load, journal=run.journal) as executor:
        result = calibrate_to_targets(targets, box, params, executor, settings,
                                      stream=sys.stderr)
        used = executor.workers
    report = calibration_report(result, {"cells": cells, "duration_s": duration,
                                         "scheduler": scheduler, "workers": used,
                                         "parameters": str(params.path)})
    text = dumps(report)
    with atomic_directory(run.text, overwrite=run.overwrite, command="pbxmat calibrate") as tmp:
        files = write_outputs(result, tmp, text)
    click.echo(text if as_json else report_text(report) + f"\nwrote {run.text}: "
               + ", ".join(files))
    if result.failed_runs:
        click.echo(f"warning: {result.failed_runs} model runs failed in a solver (see "
                   "calibration.csv 'notes')", err=True)
    missing = [a.target for a in result.best.assessments.values() if a.status == "missing"]
    if missing:
        click.echo(f"warning: the best set has no value for {', '.join(missing)}; exit "
                   "status 1", err=True)
        sys.exit(EXIT_FAILURES)


@main.command("critical-temperature")
@click.option("--geometry", type=click.Choice(["slab", "sphere"]), default="slab",
              show_default=True, help="slab (L = half-width) or sphere (L = radius)")
@click.option("--size", "size_m", type=FiniteRange(1e-8, 1e-2), default=None, metavar="L",
              help="hot-spot half-width (slab) or radius (sphere) in metres, 1e-8 <= L <= 1e-2")
@click.option("--table", "as_table", is_flag=True,
              help="both temperatures for 9 sizes from 0.1 um to 1 mm")
@click.option("--json", "as_json", is_flag=True, help="print JSON instead of text")
@params_options
@user_errors
def critical_temperature_cmd(geometry: str, size_m: float | None, as_table: bool, as_json: bool,
                             params_file: str | None, overrides: tuple[str, ...]) -> None:
    """Critical hot-spot temperature: Frank-Kamenetskii steady and transient (docs/hotspots.md)."""
    from pbxmat.hotspot import HotspotProperties
    from pbxmat.hotspot.table import critical_temperature_table, critical_temperatures
    from pbxmat.output import dumps

    if size_m is None and not as_table:
        raise InputError("--size: required unless --table; allowed 1e-8 <= L <= 1e-2 [m]")
    if size_m is not None and as_table:
        raise InputError("--size and --table: give one of them")
    props = HotspotProperties.from_parameters(load_parameters(params_file, overrides))
    if not as_table:
        row = critical_temperatures(props, geometry, size_m)
        if as_json:
            click.echo(dumps(row))
        else:
            click.echo(f"{geometry}, L = {size_m:g} m: T_fk = {row['T_fk_K']:.1f} K, "
                       f"T_transient = {row['T_transient_K']:.1f} K")
        return
    rows = critical_temperature_table(props, geometry)
    if as_json:
        click.echo(dumps({"geometry": geometry, "rows": rows}))
        return
    size_name = "half-width" if geometry == "slab" else "radius"
    click.echo(f"critical hot-spot temperature, {geometry} (L = {size_name})")
    click.echo(f"{'L [m]':>10}  {'T_fk [K]':>9}  {'T_transient [K]':>15}")
    for row in rows:
        click.echo(f"{row['size_m']:>10.3g}  {row['T_fk_K']:>9.1f}  {row['T_transient_K']:>15.1f}")


@main.command("dropweight")
@click.option("--velocity", type=VELOCITY, required=True,
              help=f"hammer impact velocity [m/s], 0 < v <= {MAX_VELOCITY:g}")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False),
              help="output directory (column.csv, energy.csv, point_inputs.csv, points.csv, "
                   "summary.json, PNG figures)")
@overwrite_option
@column_options
@model_options
@click.option("--elastic", is_flag=True,
              help="linear-elastic tablet of the analytic checks instead of the PBX model")
@click.option("--no-points", is_flag=True, help="skip the driver integrations of points A-G")
@click.option("--json", "as_json", is_flag=True, help="print summary.json instead of a table")
@params_options
@user_errors
@output_directory("dropweight")
def dropweight_cmd(velocity: float, out_dir: str, overwrite: bool, cells: int, duration: float,
                   model: str, element_size: float | None, elastic: bool, no_points: bool,
                   as_json: bool, params_file: str | None, overrides: tuple[str, ...],
                   run: RunDirectory) -> None:
    """Drop-weight test: the column or the r-z model and points A-G (docs/dropweight.md,
    docs/rz.md)."""
    from pbxmat.dropweight import ElasticTablet, run_dropweight, write_outputs
    from pbxmat.dropweight.run import summary_text
    from pbxmat.dropweight.warm_up import compile_kernels
    from pbxmat.output import dumps

    settings = model_settings(model, cells, element_size)
    params = load_parameters(params_file, overrides)
    if not elastic:
        compile_kernels(params, sys.stderr, model)  # on a cold cache, in two processes
    result = run_dropweight(params, velocity, model=model, cells=settings.get("cells"),
                            element_size=settings.get("element_size_m"), duration=duration,
                            tablet=ElasticTablet(params) if elastic else None,
                            with_points=not (no_points or elastic), progress=sys.stderr)
    write_outputs(result, out_dir, overwrite=overwrite, command="pbxmat dropweight")
    click.echo(dumps(result.summary) if as_json else summary_text(result.summary))


@main.command("point")
@click.option("--test", default=None, metavar="NAME",
              help="ready-made test: uniaxial-stress, uniaxial-tension, uniaxial-strain, shear, "
                   "hydrostatic or triaxial (with --confinement)")
@click.option("--rate", type=FiniteRange(), default=None,
              help="strain rate magnitude of --test [1/s], 1e-4 <= rate <= 1e8")
@click.option("--strain", type=FiniteRange(), default=None,
              help="final strain magnitude of --test [-], 0 < strain < 1")
@click.option("--confinement", type=FiniteRange(), default=None, metavar="P",
              help="lateral pressure of --test triaxial [Pa], 0 <= P <= 5e9")
@click.option("--path", "path_file", type=click.Path(dir_okay=False), default=None,
              help="loading path CSV ('time [s]', 'strain_ij [-]' or 'stress_ij [Pa]') "
                   "instead of --test/--rate/--strain")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False),
              help="output directory (history.csv, summary.json, PNG figures)")
@overwrite_option
@click.option("--n-out", default=201, show_default=True, type=N_OUT,
              help="output times (also the hot spots' forcing grid)")
@click.option("--method", default="cvode", show_default=True,
              help="cvode (production) or explicit (fixed-step reference)")
@click.option("--rtol", default=1e-6, show_default=True, type=FiniteRange(1e-10, 1e-2),
              help="CVODE relative tolerance")
@click.option("--hotspots/--no-hotspots", default=True, show_default=True,
              help="integrate the crack and void hot spots (docs/model.md section 7) and "
                   "their ignition")
@click.option("--json", "as_json", is_flag=True, help="print summary.json instead of a digest")
@params_options
@user_errors
@output_directory("point")
def point_cmd(test: str | None, rate: float | None, strain: float | None,
              confinement: float | None, path_file: str | None, out_dir: str, overwrite: bool,
              n_out: int, method: str, rtol: float, hotspots: bool, as_json: bool,
              params_file: str | None, overrides: tuple[str, ...], run: RunDirectory) -> None:
    """One material point along a ready-made test or a CSV loading path (issue 2)."""
    from pbxmat.output import atomic_directory, dumps
    from pbxmat.point.driver import TEST_AXIS, run_point
    from pbxmat.point.loading import LoadingPath, ready_made
    from pbxmat.point.plots import point_figures

    if path_file is not None and (test, rate, strain) != (None, None, None):
        raise InputError("--path: give either --path or --test/--rate/--strain, not both")
    if path_file is None and None in (test, rate, strain):
        raise InputError("--test, --rate and --strain: all three are required unless --path "
                         "is given")
    if (test == "triaxial") != (confinement is not None):
        raise InputError("--confinement: required with --test triaxial and only there; "
                         "allowed 0 <= P <= 5e9 [Pa]")
    params = load_parameters(params_file, overrides)
    if path_file is None:
        path = ready_made(test, rate, strain, confinement or 0.0, params.K_bulk)
        name, axis = test, TEST_AXIS[test]
    else:
        path, name, axis = LoadingPath.from_csv(path_file), "path", None
    result = run_point(params, path, name=name, axis=axis, n_out=n_out, method=method,
                       rtol=rtol, hotspots=hotspots)
    summary = dumps(result.summary)
    with atomic_directory(out_dir, overwrite=overwrite, command="pbxmat point") as tmp:
        result.history.to_csv(tmp / "history.csv", index=False)
        (tmp / "summary.json").write_text(summary + "\n")
        figures = point_figures(result.history, tmp, result.summary.get("loading_component"))
    if as_json:
        click.echo(summary)
        return
    s = result.summary
    if "peak_stress_Pa" in s:
        click.echo(f"peak stress_{s['loading_component']} = {s['peak_stress_Pa'] / 1e6:.2f} MPa "
                   f"at strain {s['strain_at_peak']:.4g}")
    click.echo(f"peak pressure = {s['peak_pressure_Pa'] / 1e6:.2f} MPa, peak von Mises = "
               f"{s['peak_von_mises_Pa'] / 1e6:.2f} MPa")
    click.echo(f"final damage = {s['final_damage']:.4g}, final crack type = "
               f"{s['final_crack_type']}, max T_bulk = {s['max_T_bulk_K']:.2f} K")
    if hotspots:
        ignition = s["hotspot_ignition"]
        click.echo("hot-spot ignition: none" if ignition is None else
                   f"hot-spot ignition: {ignition['mechanism']} at t = {ignition['time_s']:.4g} s")
    click.echo(f"wrote {out_dir}: history.csv, summary.json, {', '.join(figures)}")


@main.command("critical-velocity")
@click.option("--low", type=VELOCITY, default=1.0, show_default=True,
              help=f"non-igniting bracket end [m/s], 0 < low <= {MAX_VELOCITY:g}")
@click.option("--high", type=VELOCITY, default=12.0, show_default=True,
              help=f"igniting bracket end [m/s], low < high <= {MAX_VELOCITY:g}")
@click.option("--tol", default=0.05, show_default=True, type=FiniteRange(),
              help="final bracket width [m/s], 1e-3 <= tol < high - low")
@column_options
@model_options
@workers_option
@executor_options
@click.option("--out", "out_dir", default=None, type=click.Path(file_okay=False),
              help="output directory (summary.json, evaluations.csv, evaluations.png)")
@overwrite_option
@resume_option
@click.option("--json", "as_json", is_flag=True, help="print summary.json instead of a block")
@params_options
@user_errors
@output_directory("critical-velocity", resumable=True)
def critical_velocity_cmd(low: float, high: float, tol: float, cells: int, duration: float,
                          model: str, element_size: float | None, workers: int,
                          scheduler: str | None, out_dir: str | None, overwrite: bool,
                          as_json: bool, params_file: str | None,
                          overrides: tuple[str, ...], run: RunDirectory | None) -> None:
    """Critical impact velocity by bisection on the drop-weight verdict (docs/validation.md).

    Exit status 0 on a result, 2 on bad input or a bracket that does not hold (nothing written),
    3 on a solver failure.
    """
    from criteria.critical_velocity import MIN_TOL, critical_velocity, search_figure
    from criteria.dropweight import (
        DropWeightEvaluator,
        evaluations_table,
        search_summary,
        search_text,
    )
    from criteria.executor import check_scheduler, open_executor
    from pbxmat.dropweight.run import load_kernels
    from pbxmat.output import atomic_directory, dumps

    if low < high and not MIN_TOL <= tol < high - low:  # a bracket within tol: no search
        raise InputError(f"--tol = {tol:g} m/s is out of range: allowed {MIN_TOL:g} <= tol < "
                         f"high - low = {high - low:g} [m/s]")
    settings = model_settings(model, cells, element_size)
    scheduler = check_scheduler(scheduler)
    params = load_parameters(params_file, overrides)
    workers = usable_workers(workers, scheduler)
    evaluator = DropWeightEvaluator.from_parameters(params, cells=cells, duration_s=duration,
                                                    **_evaluator_settings(settings))
    load = functools.partial(load_kernels, params, settings["model"], sys.stderr)  # before the fork
    with open_executor(scheduler, workers, prepare=load,
                       journal=None if run is None else run.journal) as executor:
        result = critical_velocity(evaluator, low, high, tol, params.apparatus.M_hammer,
                                   workers=workers, executor=executor)
    summary = search_summary(result, evaluator)
    if out_dir is not None:
        with atomic_directory(out_dir, overwrite=overwrite,
                              command="pbxmat critical-velocity") as tmp:
            (tmp / "summary.json").write_text(dumps(summary) + "\n")
            evaluations_table(result).to_csv(tmp / "evaluations.csv", index=False)
            search_figure(result, tmp / "evaluations.png")
    click.echo(dumps(summary) if as_json else search_text(summary))


@main.command("sweep")
@click.option("--velocities", required=True, metavar="V1,V2,...",
              help=f"impact velocities [m/s], each 0 < v <= {MAX_VELOCITY:g}, e.g. "
                   "4.0,4.5,6.3,7.7,8.9,11.0")
@column_options
@model_options
@executor_options
@click.option("--workers", default=1, show_default=True, type=click.IntRange(min=1),
              help="velocities run at once (at most the usable cores)")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False),
              help="output directory (sweep.csv, traces.csv, summary.json, PNG figures)")
@overwrite_option
@resume_option
@click.option("--json", "as_json", is_flag=True, help="print summary.json instead of a table")
@params_options
@user_errors
@output_directory("sweep", resumable=True)
def sweep_cmd(velocities: str, cells: int, duration: float, model: str,
              element_size: float | None, scheduler: str | None, workers: int, out_dir: str,
              overwrite: bool, as_json: bool, params_file: str | None,
              overrides: tuple[str, ...], run: RunDirectory) -> None:
    """Drop-weight verdicts, times and peaks at several impact velocities (docs/validation.md).

    Exit status 0 when every velocity ran, 1 if a solver failed at some (the others are still
    written, the failures listed), 2 on bad input (nothing written).
    """
    from criteria.dropweight import DropWeightEvaluator
    from criteria.executor import check_scheduler, open_executor
    from criteria.sweep import parse_velocities, sweep, sweep_figures, sweep_text
    from pbxmat.dropweight.run import load_kernels
    from pbxmat.output import atomic_directory, dumps

    speeds = parse_velocities(velocities)
    settings = model_settings(model, cells, element_size)
    scheduler = check_scheduler(scheduler)
    params = load_parameters(params_file, overrides)
    workers = usable_workers(workers, scheduler)
    evaluator = DropWeightEvaluator.from_parameters(params, cells=cells, duration_s=duration,
                                                    pressure_jump=True,
                                                    **_evaluator_settings(settings))
    load = functools.partial(load_kernels, params, settings["model"], sys.stderr)  # before the fork
    with open_executor(scheduler, workers, prepare=load, journal=run.journal) as executor:
        result = sweep(speeds, evaluator.run, params, executor=executor)
    summary = {**result.as_summary(), **settings, "duration_s": duration}
    with atomic_directory(out_dir, overwrite=overwrite, command="pbxmat sweep") as tmp:
        result.table.to_csv(tmp / "sweep.csv", index=False)
        result.traces.to_csv(tmp / "traces.csv", index=False)
        (tmp / "summary.json").write_text(dumps(summary) + "\n")
        sweep_figures(result, tmp)
    click.echo(dumps(summary) if as_json else sweep_text(result))
    if result.failures:
        click.echo(f"warning: {len(result.failures)} velocities failed in a solver (see "
                   "summary.json 'failures'); exit status 1", err=True)
        sys.exit(EXIT_FAILURES)


@main.command("sensitivity")
@click.option("--vary", "vary_texts", multiple=True, metavar="NAME=LOW:HIGH",
              help="vary a parameter uniformly over [LOW, HIGH] in its SI unit, e.g. "
                   "crack.mu_s=0.2:0.5 (repeatable)")
@click.option("--ranges", "ranges_file", type=click.Path(dir_okay=False), default=None,
              help="TOML file of ranges (docs/sensitivity.md), e.g. data/sensitivity/levers.toml")
@click.option("--method", type=click.Choice(["morris", "sobol"]), default="morris",
              show_default=True, help="Morris screening or Sobol' indices")
@click.option("--n", "n", type=int, required=True,
              help="Morris: trajectories (>= 2, n (k + 1) samples); Sobol': base rows (a power "
                   "of two >= 4, n (2k + 2) samples, n (k + 2) with --no-second-order)")
@click.option("--quantity", required=True, metavar="Q",
              help="critical-velocity, peak-T-crack@V, peak-pressure@V or ignition-time@V "
                   "(V the impact velocity in m/s)")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False),
              help="output directory (samples.csv, indices.csv, summary.json, PNG figures)")
@overwrite_option
@resume_option
@click.option("--seed", type=int, default=1, show_default=True,
              help="seed of the sampling plan and of the bootstrap intervals")
@click.option("--levels", type=int, default=None, help="Morris grid levels, even [default: 4]")
@click.option("--second-order/--no-second-order", default=None,
              help="Sobol': the second-order design and S2 [default: on]")
@click.option("--low", type=VELOCITY, default=None,
              help="critical-velocity: non-igniting bracket end [m/s] [default: 1]")
@click.option("--high", type=VELOCITY, default=None,
              help="critical-velocity: igniting bracket end [m/s] [default: 12]")
@click.option("--tol", type=float, default=None,
              help="critical-velocity: final bracket width [m/s] [default: 0.05]")
@column_options
@executor_options
@click.option("--workers", default=2, show_default=True, type=click.IntRange(min=1),
              help="samples evaluated at once (local pool or local-dask; at most the usable "
                   "cores)")
@click.option("--json", "as_json", is_flag=True, help="print summary.json instead of a table")
@params_options
@user_errors
@output_directory("sensitivity", resumable=True)
def sensitivity_cmd(vary_texts: tuple[str, ...], ranges_file: str | None, method: str, n: int,
                    quantity: str, out_dir: str, overwrite: bool, seed: int, levels: int | None,
                    second_order: bool | None, low: float | None, high: float | None,
                    tol: float | None, cells: int, duration: float, scheduler: str | None,
                    workers: int, as_json: bool, params_file: str | None,
                    overrides: tuple[str, ...], run: RunDirectory) -> None:
    """Global sensitivity: Morris screening or Sobol' indices with SALib (docs/sensitivity.md).

    Exit status 0 when every sample has a value, 1 when some have none or no indices could be
    computed (the outputs are still written, the reasons listed), 2 on bad input (nothing
    written).
    """
    from criteria.executor import check_scheduler, open_executor
    from criteria.sensitivity import (
        check_ranges,
        check_samples,
        make_plan,
        parse_quantity,
        parse_vary,
        read_ranges,
        run_study,
    )
    from criteria.sensitivity.figures import study_figures
    from criteria.sensitivity.plan import DEFAULT_LEVELS
    from criteria.sensitivity.report import (
        indices_table,
        samples_table,
        study_summary,
        study_text,
    )
    from pbxmat.dropweight.run import load_kernels
    from pbxmat.output import atomic_directory, dumps

    if method == "sobol" and levels is not None:
        raise InputError("--levels: only for --method morris")
    if method == "morris" and second_order is not None:
        raise InputError("--second-order/--no-second-order: only for --method sobol")
    params = load_parameters(params_file, overrides)
    ranges = [parse_vary(t) for t in vary_texts]
    ranges += read_ranges(ranges_file) if ranges_file else []
    ranges = check_ranges(ranges, params)
    measure = parse_quantity(quantity, cells=cells, duration_s=duration, low=low, high=high,
                             tol=tol)
    plan = make_plan(ranges, method, n, seed=seed,
                     levels=DEFAULT_LEVELS if levels is None else levels,
                     second_order=second_order is not False)
    check_samples(plan, params)
    scheduler = check_scheduler(scheduler)
    workers = usable_workers(workers, scheduler)
    load = functools.partial(load_kernels, params, stream=sys.stderr)  # before the pool forks
    with open_executor(scheduler, workers, prepare=load, journal=run.journal) as executor:
        result = run_study(plan, measure, params, executor, stream=sys.stderr)
        used = executor.workers
    summary = dumps(study_summary(result, {"cells": cells, "duration_s": duration,
                                           "scheduler": scheduler, "workers": used}))
    with atomic_directory(out_dir, overwrite=overwrite, command="pbxmat sensitivity") as tmp:
        samples_table(result).to_csv(tmp / "samples.csv", index=False)
        indices_table(result).to_csv(tmp / "indices.csv", index=False)
        (tmp / "summary.json").write_text(summary + "\n")
        figures = study_figures(result, tmp)
    click.echo(summary if as_json else study_text(result) + f"\nwrote {out_dir}: samples.csv, "
               f"indices.csv, summary.json" + "".join(f", {f}" for f in figures))
    warnings = []
    if result.failed:
        warnings.append(f"{result.failed} of {len(result.samples)} samples have no value (see "
                        "summary.json 'without_value')")
    if result.indices.reason:
        warnings.append(f"no indices: {result.indices.reason}")
    for line in warnings:
        click.echo(f"warning: {line}; exit status 1", err=True)
    if warnings:
        sys.exit(EXIT_FAILURES)


@main.command("campaign")
@click.option("--design", type=click.Choice(["bruceton", "neyer", "langlie", "grid"]),
              required=True, help="go/no-go design (docs/campaign.md)")
@click.option("--shots", type=click.IntRange(min=1), required=True,
              help="shots per campaign (grid: a multiple of the number of heights)")
@click.option("--start", default=None, metavar="H",
              help="bruceton: first drop height [m] (or a velocity: 6.4m/s)")
@click.option("--step", type=float, default=None, metavar="S",
              help="bruceton: step in log10 of the height; neyer: guess of sigma (log10)")
@click.option("--low", default=None, metavar="H",
              help="langlie: lower limit; neyer: low guess of H50 [m] (or 6.0m/s)")
@click.option("--high", default=None, metavar="H",
              help="langlie: upper limit; neyer: high guess of H50 [m] (or 12m/s)")
@click.option("--heights", default=None, metavar="H1,H2,...", help="grid: drop heights [m]")
@click.option("--velocities", default=None, metavar="V1,V2,...",
              help="grid: impact velocities [m/s] instead of --heights")
@click.option("--scatter", "scatter_file", type=click.Path(dir_okay=False), default=None,
              help="scatter file (TOML); default: the shipped data/scatter_pbx_hmx95.toml")
@click.option("--seed", type=click.IntRange(min=0), default=1, show_default=True,
              help="seed of the samples (same seed, same campaign)")
@click.option("--replicates", type=click.IntRange(min=1), default=1, show_default=True,
              help="independent campaigns (the estimator's own scatter)")
@click.option("--shot-counts", default=None, metavar="N1,N2,...",
              help="shot counts of the shots-per-precision table (with --replicates)")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False),
              help="output directory (shots.csv, estimate.json, updown.png, probability.png; "
                   "with replicates replicates.csv, precision.csv, precision.png)")
@overwrite_option
@resume_option
@column_options
@model_options
@executor_options
@click.option("--workers", default=2, show_default=True, type=click.IntRange(min=1),
              help="evaluations at once (grid shots, replicates; at most the usable cores)")
@click.option("--json", "as_json", is_flag=True, help="print estimate.json instead of a block")
@params_options
@user_errors
@output_directory("campaign", resumable=True)
def campaign_cmd(design: str, shots: int, start: str | None, step: float | None,
                 low: str | None, high: str | None, heights: str | None,
                 velocities: str | None, scatter_file: str | None, seed: int, replicates: int,
                 shot_counts: str | None, out_dir: str, overwrite: bool, cells: int,
                 duration: float, model: str, element_size: float | None,
                 scheduler: str | None, workers: int, as_json: bool,
                 params_file: str | None, overrides: tuple[str, ...], run: RunDirectory) -> None:
    """Virtual go/no-go drop-weight campaign: H50, sigma and their intervals (docs/campaign.md).

    Exit status 0 on an estimate, 1 if a shot failed in a solver or the shots cannot identify
    sigma (outputs still written), 2 on bad input (nothing written).
    """
    from tqdm import tqdm

    from criteria.campaign.options import design_from_options, parse_shot_counts
    from criteria.campaign.outputs import write_outputs
    from criteria.campaign.precision import precision_table, replicate_estimates
    from criteria.campaign.run import ShotEvaluator, run_campaign
    from criteria.campaign.scatter import load_scatter
    from criteria.campaign.summary import campaign_summary, summary_text
    from criteria.dropweight import settings_text
    from criteria.energy import STANDARD_GRAVITY as G
    from criteria.executor import check_scheduler, open_executor
    from pbxmat.dropweight.run import load_kernels
    from pbxmat.output import dumps

    plan, options = design_from_options(design, shots, {
        "start": start, "step": step, "low": low, "high": high, "heights": heights,
        "velocities": velocities})
    counts = parse_shot_counts(shot_counts, shots)
    settings = model_settings(model, cells, element_size)
    scheduler = check_scheduler(scheduler)
    params = load_parameters(params_file, overrides)
    scatter = load_scatter(scatter_file, params)
    workers = usable_workers(workers, scheduler)
    evaluate = ShotEvaluator(params, cells=cells, duration_s=duration, g=G,
                             **_evaluator_settings(settings))
    load = functools.partial(load_kernels, params, settings["model"], sys.stderr)  # before the fork
    with open_executor(scheduler, workers, prepare=load, journal=run.journal) as executor, \
            tqdm(total=replicates * shots, desc="campaign", unit="shot", file=sys.stderr) as bar:
        campaign = run_campaign(plan, evaluate, scatter, shots=shots, seed=seed,
                                replicates=replicates, executor=executor, g=G,
                                progress=bar.update)
    summary = campaign_summary(campaign, plan, seed=seed, design_options=options,
                               scatter=scatter.as_summary(),
                               model={**settings, "duration_s": duration}, g=G)
    per_replicate = table = None
    if replicates > 1:
        per_replicate = replicate_estimates(campaign, counts, g=G)
        table = precision_table(per_replicate)
        summary["precision"] = table.to_dict("records")
    title = (f"{design}, {shots} shots, seed {seed} (replicate 0 of {replicates}); "
             f"{settings_text(settings)}, {duration * 1e6:g} us")
    write_outputs(out_dir, campaign, summary, plan, title, per_replicate, table, G,
                  overwrite=overwrite)
    click.echo(dumps(summary) if as_json else summary_text(summary))
    if campaign.failures or not summary["identified"]:
        why = (f"{len(campaign.failures)} shots failed in a solver" if campaign.failures
               else summary["message"])
        click.echo(f"warning: {why}; exit status 1", err=True)
        sys.exit(EXIT_FAILURES)


@main.command("cache")
@click.option("--info", "show", is_flag=True, help="show the cache directories (the default)")
@click.option("--clear", is_flag=True, help="remove every cached kernel directory")
@user_errors
def cache_cmd(show: bool, clear: bool) -> None:
    """The on-disk cache of the compiled kernels (docs/model.md, "Compiled kernels").

    --info lists its directories, one per source version, with sizes and last use; --clear
    removes them (nothing else under the cache root), so the next run compiles afresh.
    """
    from pbxmat import kernel_cache

    if clear:
        removed = kernel_cache.clear()
        size = sum(v.size_bytes for v in removed) / 1e6
        click.echo(f"removed {len(removed)} kernel cache director"
                   f"{'y' if len(removed) == 1 else 'ies'} ({size:.1f} MB) from "
                   f"{kernel_cache.cache_root()}")
        if not show:
            return
    click.echo(kernel_cache.info_text(kernel_cache.cache_info()))


if __name__ == "__main__":
    main()
