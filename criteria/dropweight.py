"""The verdict of a drop-weight run: point results -> PointSignals -> verdicts (docs/model.md
section 10).

Adapter between :func:`pbxmat.dropweight.run_dropweight` and :mod:`criteria.verdict`.  Per
monitored point, the driver's result gives the reactive history (burn term on after the point's
first critical event), the inert rerun of the same point (``inert``, computed only when a hot
spot reached its critical temperature and the run integrates the P-jump criterion, see
:class:`DropWeightEvaluator`) and the hot-spot summary ``hotspot_ignition`` (the first
critical event: time, mechanism, temperature, Frank-Kamenetskii cross-check).  Hence

- a point without a critical event has no Tc time and is not ignited;
- a point without an inert rerun has no reference, so no pressure jump: its reactive pressure is
  passed as its own reference (p - p_inert = 0 never exceeds dP_jump > 0).

:class:`DropWeightEvaluator` is the ``evaluate`` callable of
:func:`criteria.critical_velocity.critical_velocity`: one drop-weight run per velocity, picklable
so the trisection pool (``workers = 2``) can send it to worker processes.
:class:`DropWeightSearch` is a whole search as one picklable task (its outcome a
:class:`SearchRecord`, a bracket that does not hold included), for the studies that run one
search per parameter set.  :func:`search_summary`,
:func:`evaluations_table` and :func:`search_text` report a search (summary.json,
evaluations.csv, the printed block).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from criteria.critical_velocity import (
    BracketError,
    CriticalVelocityResult,
    Evaluation,
    critical_velocity,
)
from criteria.margin import point_margins, tablet_margin
from criteria.monotone import describe
from criteria.verdict import PointSignals, PointVerdict, TabletVerdict, assess, tablet_verdict
from pbxmat.errors import InputError, SolverError
from pbxmat.parameters import Parameters

TIME, PRESSURE, T_CRACK = "time [s]", "pressure [Pa]", "T_crack [K]"
T_VOID, T_WALL, CRACK_TYPE = "T_void [K]", "T_wall [K]", "crack_type [-]"


def point_signals(name: str, result: Any) -> PointSignals:
    """The verdict's view of one monitored point's driver result (docs/model.md section 10).

    Parameters
    ----------
    name : str
        Monitored point name ("A" ... "G").
    result : pbxmat.point.driver.PointResult
        Uses ``history`` ("time [s]", "pressure [Pa]", "T_crack [K]"), ``inert`` (the same columns
        without reaction, or None) and ``summary["hotspot_ignition"]`` (None, or a dict with
        "time_s" [s], "mechanism", "T_K" [K], "T_fk_K" [K]).

    Returns
    -------
    PointSignals
        Reactive and inert pressure histories and the Tc event of the point's first hot spot.

    Raises
    ------
    InputError
        If the point was integrated without hot spots (no "hotspot_ignition" in its summary).
    """
    if "hotspot_ignition" not in result.summary:
        raise InputError(f"point {name}: no hot-spot results; integrate the points with hot spots")
    event = result.summary["hotspot_ignition"]
    t = result.history[TIME].to_numpy(dtype=float)
    p = result.history[PRESSURE].to_numpy(dtype=float)
    reference = result.inert if result.inert is not None else result.history
    return PointSignals(
        point=name, t=t, pressure_Pa=p,
        t_inert=reference[TIME].to_numpy(dtype=float),
        pressure_inert_Pa=reference[PRESSURE].to_numpy(dtype=float),
        tc_time_s=None if event is None else float(event["time_s"]),
        T_at_tc_K=None if event is None else float(event["T_K"]),
        mechanism=None if event is None else str(event["mechanism"]),
        T_fk_K=None if event is None or event.get("T_fk_K") is None else float(event["T_fk_K"]))


def run_verdicts(run: Any, params: Parameters) -> tuple[list[PointVerdict], TabletVerdict]:
    """Point verdicts and the tablet verdict of one drop-weight run (docs/model.md section 10).

    Parameters
    ----------
    run : pbxmat.dropweight.DropWeightRun
        Uses ``run.points`` (point name -> driver result).
    params : Parameters
        Uses params.criteria.dP_jump [Pa], dt_jump [s], t_window [s].

    Returns
    -------
    (list of PointVerdict, TabletVerdict)
        The point verdicts in A..G order and the tablet's verdict.

    Raises
    ------
    InputError
        If the run has no point integrations, or as :func:`point_signals`.
    """
    if run.points is None:
        raise InputError("drop-weight run has no point integrations: run it with the points on")
    verdicts = assess([point_signals(n, r) for n, r in run.points.items()], params)
    return verdicts, tablet_verdict(verdicts)


def point_records(run: Any, verdicts: list[PointVerdict]) -> list[dict[str, Any]]:
    """One JSON-ready record per monitored point: verdict, times, peaks (docs/model.md section 10).

    Parameters
    ----------
    run : pbxmat.dropweight.DropWeightRun
        The run the verdicts belong to.
    verdicts : list of PointVerdict
        From :func:`run_verdicts`.

    Returns
    -------
    list of dict
        Keys: point, ignited, ignition_time_s [s] (the Tc time when ignited, else None),
        Tc_time_s [s], T_at_Tc_K [K], pjump_time_s [s], mechanism, T_fk_K [K],
        peak_pressure_Pa [Pa], peak_T_crack_K, peak_T_void_K and peak_T_wall_K [K] (None off
        the wall) of the reactive history, and crack_type_mode, the dominant crack's most
        frequent growth type (1-5, docs/model.md section 3) over the history.
    """
    records = []
    for v in verdicts:
        hist = run.points[v.point].history
        types = hist[CRACK_TYPE].to_numpy(dtype=int)
        records.append({
            "point": v.point, "ignited": v.ignited,
            "ignition_time_s": v.Tc_time_s if v.ignited else None,
            "Tc_time_s": v.Tc_time_s, "T_at_Tc_K": v.T_at_Tc_K,
            "pjump_time_s": v.pjump_time_s, "mechanism": v.mechanism, "T_fk_K": v.T_fk_K,
            "peak_pressure_Pa": float(hist[PRESSURE].max()),
            "peak_T_crack_K": float(hist[T_CRACK].max()),
            "peak_T_void_K": float(hist[T_VOID].max()),
            "peak_T_wall_K": float(hist[T_WALL].max()) if T_WALL in hist else None,
            "crack_type_mode": int(np.bincount(types).argmax()),
        })
    return records


def evaluation_of_run(velocity: float, run: Any, params: Parameters) -> Evaluation:
    """The tablet's :class:`Evaluation` of one drop-weight run (docs/model.md section 10).

    Parameters
    ----------
    velocity : float
        The impact velocity the run was made at [m/s] (the evaluation's key).
    run : pbxmat.dropweight.DropWeightRun
        Uses ``run.points``.
    params : Parameters
        As for :func:`run_verdicts`.

    Returns
    -------
    Evaluation
        Verdict at the run's velocity with its ignition margin (``criteria.margin``);
        ``payload["points"]`` holds :func:`point_records`, each with its site margins
        (``margin_by_site``).
    """
    verdicts, tablet = run_verdicts(run, params)
    margins = {name: point_margins(params, result) for name, result in run.points.items()}
    records = [{**record, "margin_by_site": margins[record["point"]]}
               for record in point_records(run, verdicts)]
    margin = tablet_margin(margins, {v.point for v in verdicts if v.ignited}, tablet.ignited)
    return Evaluation.from_verdict(velocity, tablet, {"points": records}, margin)


@dataclass(frozen=True)
class DropWeightEvaluator:
    """``evaluate(v)`` for the critical-velocity search: one drop-weight run at v [m/s].

    Picklable, so it can be sent to the worker processes of the trisection pool.

    Attributes
    ----------
    params : Parameters
        The validated parameter set.
    cells : int
        Tablet cells of the column (numerical setting of model "column").
    duration_s : float
        Simulated time [s] (numerical setting).
    model : str
        The drop-weight model: "column" (default) or "rz" (docs/model.md sections 9, 9.1).
    element_size_m : float or None
        Element size of model "rz" [m] (None: its default 0.5e-3).
    driver_options : mapping
        Passed to ``pbxmat.point.driver.run_points`` (e.g. ``rtol``).
    pressure_jump : bool or None
        After a point's first critical event, integrate the burn and the inert reference of the
        pressure-jump criterion (``run_points(burn=...)``).  None: only when the verdict needs
        them, i.e. with ``params.criteria.require_pressure_jump``; under the Tc verdict of the
        defaults a search then skips them (about a third of an igniting evaluation) and its
        point records carry no P-jump time.  The sweep asks for them (True).
    """

    params: Parameters
    cells: int = 40
    duration_s: float = 300e-6
    driver_options: Mapping[str, Any] = field(default_factory=dict)
    pressure_jump: bool | None = None
    model: str = "column"
    element_size_m: float | None = None

    @classmethod
    def from_parameters(cls, params: Parameters, *, cells: int = 40, duration_s: float = 300e-6,
                        pressure_jump: bool | None = None, model: str = "column",
                        element_size_m: float | None = None,
                        **driver_options: Any) -> DropWeightEvaluator:
        """The evaluator of ``params`` with the model's settings (the column's ``cells``, the
        r-z model's ``element_size_m`` [m]) and ``duration_s`` [s]."""
        from pbxmat.dropweight.run import model_options

        model_options(model, cells if model == "column" else None, element_size_m)
        return cls(params, cells, duration_s, dict(driver_options), pressure_jump, model,
                   element_size_m)

    @property
    def settings(self) -> dict[str, Any]:
        """The model's numerical settings (summary keys): model, cells or element_size_m."""
        if self.model == "column":
            return {"model": "column", "cells": self.cells}
        from pbxmat.dropweight.limits import ELEMENT_SIZE

        return {"model": self.model, "element_size_m": self.element_size_m or ELEMENT_SIZE}

    @property
    def integrates_pressure_jump(self) -> bool:
        """Whether the runs integrate the burn and the inert reference (see ``pressure_jump``)."""
        if self.pressure_jump is not None:
            return self.pressure_jump
        return bool(self.params.criteria.require_pressure_jump)

    def run(self, velocity: float) -> Any:
        """The drop-weight run (column and points A-G) at ``velocity`` [m/s], its column
        sampled at the points' interval (the point results are those of the default
        sampling)."""
        from pbxmat.dropweight import run_dropweight
        from pbxmat.dropweight.points import POINT_INTERVAL

        options = dict(self.driver_options)
        try:
            # the column sampled only as finely as the points read it: the same point
            # histories, bit for bit (``run_dropweight``'s sample_interval)
            return run_dropweight(self.params, velocity, model=self.model,
                                  cells=self.cells if self.model == "column" else None,
                                  element_size=self.element_size_m,
                                  duration=self.duration_s, burn=self.integrates_pressure_jump,
                                  sample_interval=options.get("interval", POINT_INTERVAL),
                                  **options)
        except SolverError as exc:
            raise exc.with_context(f"impact velocity {velocity:g} m/s") from None

    def __call__(self, velocity: float) -> Evaluation:
        """The tablet's verdict at ``velocity`` [m/s] (docs/model.md section 10)."""
        return evaluation_of_run(velocity, self.run(velocity), self.params)


@dataclass(frozen=True)
class SearchRecord:
    """What a :class:`DropWeightSearch` gives: the outcome and every evaluation it made.

    Attributes
    ----------
    status : str
        "ok", or "low ignites" / "high does not ignite" (the bracket does not hold).
    critical_m_s : float or None
        The critical velocity (bracket midpoint) when "ok" [m/s].
    bracket_m_s : (float, float)
        The final bracket when "ok", else the given one [m/s].
    evaluations : tuple of Evaluation
        In the order the search made them, each with its point records
        (``payload["points"]``).
    message : str
        Why the bracket does not hold ("" when "ok").
    """

    status: str
    critical_m_s: float | None
    bracket_m_s: tuple[float, float]
    evaluations: tuple[Evaluation, ...]
    message: str = ""

    def lowest_igniting(self) -> Evaluation | None:
        """The lowest igniting velocity the search evaluated (the final bracket's upper end
        when "ok"), or None when none ignited."""
        lit = [e for e in self.evaluations if e.ignited]
        return min(lit, key=lambda e: e.velocity_m_s) if lit else None


@dataclass(frozen=True)
class DropWeightSearch:
    """One critical-velocity search on the drop-weight model whose bracket may fail (``pbxmat
    critical-velocity --workers 1 --cells C --low L --high H --tol T --duration D``): a
    bisection in one process, so its answer never depends on workers; a bracket that does not
    hold is a result (status), not an error.  Picklable: the sensitivity study and the target
    calibration hand it to the executor.

    Attributes
    ----------
    cells : int
    duration_s : float
        [s]
    low, high, tol : float
        The bracket and its final width [m/s].
    """

    cells: int
    duration_s: float
    low: float
    high: float
    tol: float

    def describe(self) -> str:
        return (f"pbxmat critical-velocity --workers 1 --cells {self.cells} --duration "
                f"{self.duration_s:g} --low {self.low:g} --high {self.high:g} --tol {self.tol:g}")

    def __call__(self, params: Parameters) -> SearchRecord:
        evaluate = DropWeightEvaluator.from_parameters(params, cells=self.cells,
                                                       duration_s=self.duration_s)
        try:
            r = critical_velocity(evaluate, self.low, self.high, self.tol,
                                  params.apparatus.M_hammer, workers=1, progress=False)
        except BracketError as exc:
            status = "low ignites" if exc.end == "low" else "high does not ignite"
            return SearchRecord(status, None, (self.low, self.high), exc.evaluations, str(exc))
        return SearchRecord("ok", r.critical_velocity_m_s, (r.low_m_s, r.high_m_s),
                            r.evaluations)



def search_summary(result: CriticalVelocityResult,
                   evaluator: DropWeightEvaluator) -> dict[str, Any]:
    """JSON-ready summary of a critical-velocity search on the drop-weight model (docs/model.md
    section 10).

    Parameters
    ----------
    result : CriticalVelocityResult
        From :func:`criteria.critical_velocity.critical_velocity` with ``evaluator``.
    evaluator : DropWeightEvaluator
        The evaluator the search used (its numerical settings are recorded).

    Returns
    -------
    dict
        The keys of :meth:`CriticalVelocityResult.as_summary` (critical_velocity_m_s [m/s],
        bracket_m_s [m/s], EK_J [J], drop_height_m [m], first_ignition_point, mechanism, ...),
        each evaluation with its one-line verdict and point records, and cells, duration_s [s]
        and the model's settings (model, cells or element_size_m), duration_s [s] and
        pressure_jump_integrated (whether the P-jump times were computed).
    """
    summary = result.as_summary()
    summary["evaluations"] = [{**e.as_summary(), "verdict": e.describe(),
                               "points": e.payload.get("points", [])}
                              for e in result.evaluations]
    summary.update(**evaluator.settings, duration_s=evaluator.duration_s,
                   pressure_jump_integrated=evaluator.integrates_pressure_jump)
    return summary


def evaluations_table(result: CriticalVelocityResult) -> pd.DataFrame:
    """One row per evaluation of a search, in the order made (evaluations.csv).

    Parameters
    ----------
    result : CriticalVelocityResult
        A finished search.

    Returns
    -------
    pandas.DataFrame
        order, velocity_m_s [m/s], ignited, verdict, ignition_time_s [s],
        first_ignition_point, mechanism, margin (``criteria.margin``).
    """
    return pd.DataFrame([{"order": i, **e.as_summary(), "verdict": e.describe()}
                         for i, e in enumerate(result.evaluations)])


def search_text(summary: dict[str, Any]) -> str:
    """The readable block of a critical-velocity search summary (:func:`search_summary`)."""
    lo, hi = summary["bracket_m_s"]
    ek, h = summary["EK_J"], summary["drop_height_m"]
    first = summary["first_ignition_point"]
    lines = [
        f"critical impact velocity  {summary['critical_velocity_m_s']:.4g} m/s   "
        f"(bracket {lo:.4g} - {hi:.4g} m/s, tol {summary['tol_m_s']:g} m/s)",
        f"stimulation energy EK     {ek[0]:.4g} - {ek[1]:.4g} J",
        f"equivalent drop height    {h[0]:.4g} - {h[1]:.4g} m",
        "first ignition            " + (f"point {first}, {summary['mechanism']} hot spot "
                                        f"(at {hi:.4g} m/s)" if first else "-"),
        f"evaluations               {len(summary['evaluations'])} "
        f"({settings_text(summary)}, duration {summary['duration_s'] * 1e6:.4g} us)",
    ]
    lines += [f"  v = {e['velocity_m_s']:8.4g} m/s  {e['verdict']}" for e in summary["evaluations"]]
    if not summary["monotone"]:
        lines.append(describe(summary))
    return "\n".join(lines)


def settings_text(summary: dict[str, Any]) -> str:
    """The model's settings in a summary, as text: "cells 40" or "rz, elements 0.5 mm"."""
    if summary.get("model", "column") == "column":
        return f"cells {summary['cells']}"
    return f"rz, elements {summary['element_size_m'] * 1e3:g} mm"
