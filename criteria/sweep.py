"""Velocity sweep: the verdict of docs/model.md section 10 at each of a list of impact velocities.

For each velocity one drop-weight run (column and points A-G) is made and judged by
:mod:`criteria.dropweight`; the sweep keeps a tidy table (one row per velocity and monitored
point: verdict, ignition time, P-jump time, peak pressure, peak crack hot-spot temperature), the
tablet's :class:`~criteria.critical_velocity.Evaluation` per velocity, and the pressure and crack
hot-spot temperature histories of the trace points (C on the axis, F at the sleeve wall) for the
figures.  Only those traces are kept, so a long sweep does not hold every run in memory.  A
velocity whose run fails in a solver (:class:`~pbxmat.errors.SolverError`) is recorded with the
solver's message in ``failures`` and the sweep goes on to the next velocity: a long sweep does not
lose its other velocities to one failure, and the failure is reported, never hidden.  Each
velocity's run is reduced to what the sweep keeps where it ran (:class:`SweepPoint`), so a worker
sends back, and a journal keeps, the verdict and the traces rather than the whole run.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Iterable, Sequence
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import pandas as pd
from matplotlib.figure import Figure

from criteria.critical_velocity import Evaluation, plot_ignition_times
from criteria.dropweight import PRESSURE, T_CRACK, TIME, evaluation_of_run
from criteria.executor import Executor, open_executor
from criteria.monotone import describe, monotonicity
from pbxmat.dropweight.column import MAX_VELOCITY
from pbxmat.errors import InputError
from pbxmat.parameters import Parameters
from pbxmat.progress import ProgressBar

TRACE_POINTS = ("C", "F")
"""Points whose histories the figures show: C (axis L1, mid-height), F (boundary L2)."""

US, MPA = 1e6, 1e-6


def parse_velocities(text: str) -> list[float]:
    """Impact velocities from a comma-separated list such as "4.0,4.5,6.3" [m/s].

    Parameters
    ----------
    text : str
        Comma-separated numbers [m/s], each 0 < v <= MAX_VELOCITY (the column's limit), no
        repeats, no empty items.

    Returns
    -------
    list of float
        The velocities in the order given [m/s].

    Raises
    ------
    InputError
        On an empty list or item, a non-number, a velocity out of range, or a repeat.
    """
    allowed = f"allowed 0 < v <= {MAX_VELOCITY:g} [m/s]"
    items = [s.strip() for s in text.split(",")]
    if not any(items):
        raise InputError(f"--velocities: give at least one velocity, e.g. 4.0,4.5; {allowed}")
    velocities = []
    for k, item in enumerate(items, start=1):
        if not item:
            raise InputError(f"--velocities {text!r}: item {k} is empty; give numbers separated "
                             "by single commas")
        try:
            v = float(item)
        except ValueError:
            raise InputError(f"--velocities: {item!r} is not a number; {allowed}") from None
        if not (math.isfinite(v) and 0.0 < v <= MAX_VELOCITY):
            raise InputError(f"--velocities: {item} m/s is out of range; {allowed}")
        if v in velocities:
            raise InputError(f"--velocities: {item} m/s appears twice")
        velocities.append(v)
    return velocities


@dataclass(frozen=True)
class SweepResult:
    """Outcome of :func:`sweep`.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per velocity and point: velocity_m_s, and the keys of
        :func:`criteria.dropweight.point_records` (times [s], pressures [Pa], temperatures [K]).
    traces : pandas.DataFrame
        velocity_m_s, point, "time [s]", "pressure [Pa]", "T_crack [K]" of the trace points.
    evaluations : tuple of Evaluation
        The tablet's verdict per velocity that ran to the end, in the order swept.
    failures : tuple of (float, str)
        Velocity [m/s] and solver message of each run that failed.
    """

    table: pd.DataFrame
    traces: pd.DataFrame
    evaluations: tuple[Evaluation, ...]
    failures: tuple[tuple[float, str], ...] = ()

    def as_summary(self) -> dict[str, Any]:
        """JSON-ready summary: per velocity the tablet's verdict and the point records, and the
        failed velocities with their solver messages."""
        points = {v: g.drop(columns="velocity_m_s").to_dict("records")
                  for v, g in self.table.groupby("velocity_m_s", sort=False)}
        return {"velocities_m_s": [e.velocity_m_s for e in self.evaluations],
                **monotonicity(self.evaluations).as_summary(),
                "evaluations": [{**e.as_summary(), "verdict": e.describe(),
                                 "points": points[e.velocity_m_s]} for e in self.evaluations],
                "failures": [{"velocity_m_s": v, "error": why} for v, why in self.failures]}


@dataclass(frozen=True)
class SweepPoint:
    """``point(v)``: the run ``run_at(v)`` reduced to the tablet's :class:`Evaluation` (with its
    point records) and the histories of ``trace_points`` ("time [s]", "pressure [Pa]",
    "T_crack [K]", velocity_m_s, point); picklable when ``run_at`` is."""

    run_at: Callable[[float], Any]
    params: Parameters
    trace_points: tuple[str, ...]

    def __call__(self, v: float) -> tuple[Evaluation, pd.DataFrame | None]:
        run = self.run_at(v)
        traces = [run.points[name].history[[TIME, PRESSURE, T_CRACK]].assign(velocity_m_s=v,
                                                                              point=name)
                  for name in self.trace_points]
        return (evaluation_of_run(v, run, self.params),
                pd.concat(traces, ignore_index=True) if traces else None)


def sweep(velocities: Sequence[float], run_at: Callable[[float], Any], params: Parameters, *,
          trace_points: Iterable[str] = TRACE_POINTS, progress: bool = True,
          stream: TextIO | None = None, executor: Executor | None = None) -> SweepResult:
    """Drop-weight verdicts over a list of impact velocities (docs/model.md section 10).

    Parameters
    ----------
    velocities : sequence of float
        Impact velocities [m/s], each > 0 (see :func:`parse_velocities`).
    run_at : callable
        ``run_at(v)`` returns the drop-weight run at v [m/s] with its points integrated
        (e.g. :meth:`criteria.dropweight.DropWeightEvaluator.run`).
    params : Parameters
        For the verdict thresholds (params.criteria).
    trace_points : iterable of str, optional
        Points whose pressure and crack hot-spot temperature histories are kept.
    progress : bool, optional
        Show a progress bar over the velocities (on ``stream``, stderr by default).
    stream : text stream, optional
        Where the progress bar goes.
    executor : criteria.executor.Executor, optional
        Where the runs are made (a process pool or a Dask cluster; ``run_at`` must then be
        picklable); default: one after the other in this process.  The results are taken in
        the order of ``velocities`` whichever worker made them.

    Returns
    -------
    SweepResult
        The tidy table, the traces, the tablet's verdict per velocity and the solver failures.

    Raises
    ------
    InputError
        If no velocity is given or one is not positive, or as
        :func:`criteria.dropweight.run_verdicts`.
    """
    if not velocities:
        raise InputError("velocities: give at least one (m/s, > 0)")
    for v in velocities:
        if not (math.isfinite(v) and 0.0 < v <= MAX_VELOCITY):
            raise InputError(f"velocity = {v!r} m/s: allowed 0 < v <= {MAX_VELOCITY:g}")
    point = SweepPoint(run_at, params, tuple(trace_points))
    bar = ProgressBar("sweep", len(velocities), (stream or sys.stderr) if progress else None)
    rows: list[dict[str, Any]] = []
    traces: list[pd.DataFrame] = []
    evaluations: list[Evaluation] = []
    failures: list[tuple[float, str]] = []
    try:
        bar.show(f"running v = {velocities[0]:.4g} m/s")
        with (open_executor(None, 1) if executor is None else nullcontext(executor)) as runner:
            for v, outcome in zip(velocities, runner.outcomes(point, velocities), strict=True):
                if not outcome.ok:
                    failures.append((v, outcome.error))
                    bar.advance(f"v = {v:.4g} m/s solver failed")
                    continue
                ev, trace = outcome.value
                evaluations.append(ev)
                rows.extend({"velocity_m_s": v, **rec} for rec in ev.payload["points"])
                if trace is not None:
                    traces.append(trace)
                bar.advance(f"v = {v:.4g} m/s {ev.describe()}")
    finally:
        bar.close()
    columns = ["velocity_m_s", "point", TIME, PRESSURE, T_CRACK]
    table = pd.DataFrame(rows) if rows else pd.DataFrame(columns=["velocity_m_s", "point"])
    trace_table = (pd.concat(traces, ignore_index=True)[columns] if traces
                   else pd.DataFrame(columns=columns))
    return SweepResult(table, trace_table, tuple(evaluations), tuple(failures))


def _trace_figure(result: SweepResult, column: str, scale: float, label: str,
                  path: Path) -> None:
    names = list(dict.fromkeys(result.traces["point"]))
    fig = Figure(figsize=(5 * len(names), 4))
    axes = fig.subplots(1, len(names), sharey=True, squeeze=False)
    for ax, name in zip(axes[0], names, strict=True):
        for v, g in result.traces[result.traces["point"] == name].groupby("velocity_m_s"):
            ax.plot(g[TIME] * US, g[column] * scale, label=f"{v:g} m/s")
        ax.set_title(f"point {name}")
        ax.set_xlabel("time [us]")
    axes[0][0].set_ylabel(label)
    _save(fig, axes[0][-1], path)


def _hotspot_figure(result: SweepResult, path: Path) -> None:
    """Peak hot-spot temperature per mechanism (hottest point) against velocity."""
    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    for column, label in (("peak_T_crack_K", "shear crack"), ("peak_T_void_K", "void collapse"),
                          ("peak_T_wall_K", "sleeve wall")):
        hottest = (result.table.astype({column: float}).dropna(subset=[column])
                   .sort_values(column).groupby("velocity_m_s").tail(1).sort_values(
                       "velocity_m_s"))
        if hottest.empty:
            continue
        ax.plot(hottest["velocity_m_s"], hottest[column], "o-", label=label)
        for v, T, name in zip(hottest["velocity_m_s"], hottest[column], hottest["point"],
                              strict=True):
            ax.annotate(str(name), (v, T), textcoords="offset points", xytext=(3, 3), fontsize=7)
    ax.set_xlabel("impact velocity [m/s]")
    ax.set_ylabel("peak hot-spot temperature [K] (hottest point)")
    _save(fig, ax, path)


def _ignition_figure(result: SweepResult, path: Path) -> None:
    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    plot_ignition_times(ax, result.evaluations)
    _save(fig, ax, path)


def _save(fig: Any, ax: Any, path: Path) -> None:
    """Legend on ``ax`` (when anything is labelled), then write the PNG and close."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def sweep_figures(result: SweepResult, directory: str | Path) -> list[str]:
    """Write the sweep's figures (PNG) into ``directory``.

    Parameters
    ----------
    result : SweepResult
        From :func:`sweep`.
    directory : path-like
        An existing directory.

    Returns
    -------
    list of str
        The names written: sweep_T_crack.png (crack hot-spot temperature [K] against time at the
        trace points, one line per velocity; with trace points only), sweep_pressure.png
        (pressure [MPa]), sweep_ignition_time.png (tablet ignition time [us] against
        velocity; non-igniting velocities marked on the axis) and sweep_peak_hotspot.png (peak
        crack, void and wall hot-spot temperatures [K] of the hottest point per velocity).
    """
    directory = Path(directory)
    names = []
    if not result.traces.empty:
        _trace_figure(result, T_CRACK, 1.0, "crack hot-spot temperature [K]",
                      directory / "sweep_T_crack.png")
        _trace_figure(result, PRESSURE, MPA, "pressure [MPa]", directory / "sweep_pressure.png")
        names += ["sweep_T_crack.png", "sweep_pressure.png"]
    _ignition_figure(result, directory / "sweep_ignition_time.png")
    names.append("sweep_ignition_time.png")
    if not result.table.empty:
        _hotspot_figure(result, directory / "sweep_peak_hotspot.png")
        names.append("sweep_peak_hotspot.png")
    return names


def sweep_text(result: SweepResult) -> str:
    """A readable table of a sweep: per velocity the tablet's verdict, then each point's row."""
    def us(x: Any) -> str:
        return "-" if x is None or x != x else f"{x * US:.4g}"

    lines = []
    for e in result.evaluations:
        lines.append(f"v = {e.velocity_m_s:.4g} m/s: {e.describe()}")
        lines.append("  point  ignited  t_ign [us]  t_Pjump [us]  peak p [MPa]  peak T_crack [K]")
        for r in result.table[result.table["velocity_m_s"] == e.velocity_m_s].itertuples():
            lines.append(f"  {r.point:>5}  {str(r.ignited):>7}  {us(r.ignition_time_s):>10}  "
                         f"{us(r.pjump_time_s):>12}  {r.peak_pressure_Pa * MPA:12.4g}  "
                         f"{r.peak_T_crack_K:16.4g}")
    lines += [f"v = {v:.4g} m/s: {why}" for v, why in result.failures]
    order = describe(monotonicity(result.evaluations).as_summary())
    return "\n".join(lines + ([order] if order else []))
