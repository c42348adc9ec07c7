"""One drop-weight run end to end: a model (the column or the r-z model), point histories,
point integrations, tables.

``run_dropweight`` runs the chosen model (docs/model.md sections 9, 9.1), extracts the histories
of points A-G and integrates each point with its hot spots; ``write_outputs`` writes energy.csv,
point_inputs.csv, points.csv (driver), summary.json, the shared figures and the model's own
outputs (the column's column.csv and z-t maps; the r-z model's fields.nc and field maps).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import pandas as pd

from pbxmat.dropweight.column import COLUMN_SAMPLE_INTERVAL, ColumnResult, simulate_column
from pbxmat.dropweight.ledger import closure_error, ledger_table
from pbxmat.dropweight.points import (
    PointHistory,
    extract_point_histories,
    integrate_points,
    point_input_table,
)
from pbxmat.dropweight.result import DropWeightResult
from pbxmat.dropweight.warm_up import compile_kernels
from pbxmat.errors import InputError
from pbxmat.material.elastic import ElasticTablet
from pbxmat.output import atomic_directory, dumps
from pbxmat.parameters import Parameters
from pbxmat.progress import ProgressBar

ARRIVAL_PRESSURE = 1.0e6  # [Pa] first stress arrival: pressure first above this
#: the drop-weight models: the 1D column (docs/model.md section 9), the r-z model (9.1)
MODELS = ("column", "rz")
#: the column's default tablet cells
CELLS = 40


@dataclass
class DropWeightRun:
    """A complete drop-weight run.

    Attributes
    ----------
    result : DropWeightResult (the column's or the r-z model's)
    histories : dict of PointHistory (A-G)
    points : dict of driver results (A-G), or None when the driver was not run
    summary : dict (strict-JSON-able; see ``summarise``)
    """

    result: DropWeightResult
    histories: dict[str, PointHistory]
    points: dict[str, Any] | None
    summary: dict[str, Any]


def model_options(model: str, cells: int | None = None,
                  element_size: float | None = None) -> dict[str, Any]:
    """The checked numerical options of ``model``: {"cells": n} for the column (default 40),
    {"element_size": h [m]} for the r-z model (default 0.5e-3); an option of the other model
    is one InputError line."""
    from pbxmat.dropweight.rz.mesh import ELEMENT_SIZE, check_element_size

    if model not in MODELS:
        raise InputError(f"model = {model!r}: allowed {', '.join(MODELS)}")
    if model == "column":
        if element_size is not None:
            raise InputError("element_size: an option of the rz model only (the column takes "
                             "cells)")
        n = CELLS if cells is None else cells
        if not (isinstance(n, (int, np.integer)) and 4 <= n <= 2000):
            raise InputError(f"cells = {n!r}: allowed 4 <= cells <= 2000 (integer)")
        return {"cells": int(n)}
    if cells is not None:
        raise InputError("cells: an option of the column model only (the rz model takes "
                         "element_size)")
    return {"element_size": check_element_size(ELEMENT_SIZE if element_size is None
                                               else element_size)}


def simulate(params: Parameters, velocity: float, model: str = "column", *,
             duration: float = 300e-6, tablet: ElasticTablet | None = None,
             sample_interval: float | None = None,
             progress: Callable[[float], None] | None = None,
             **options: Any) -> DropWeightResult:
    """Run one drop-weight model (``MODELS``) at ``velocity`` [m/s] with its ``options``
    (``model_options``); ``sample_interval`` [s] defaults to the model's own."""
    from pbxmat.dropweight.rz.model import RZ_SAMPLE_INTERVAL, simulate_rz

    opts = model_options(model, **options)
    if model == "column":
        return simulate_column(params, velocity, tablet, duration=duration,
                               sample_interval=sample_interval or COLUMN_SAMPLE_INTERVAL,
                               progress=progress, **opts)
    return simulate_rz(params, velocity, tablet, duration=duration,
                       sample_interval=sample_interval or RZ_SAMPLE_INTERVAL, progress=progress,
                       **opts)


def _first_above(time: np.ndarray, values: np.ndarray, level: float) -> float | None:
    above = np.flatnonzero(values > level)
    return float(time[above[0]]) if above.size else None


def summarise(result: DropWeightResult, histories: dict[str, PointHistory],
              points: dict[str, Any] | None) -> dict[str, Any]:
    """Summary of a run (summary.json).

    Keys: velocity_m_s, EK_J, peak_hammer_force_N, time_peak_hammer_force_s, contact_time_s,
    ledger_closure (max |EK - sum| / EK), energy_final_J (ledger terms at the end), the
    model's stats (model, and cells, pillar_cells for the column, element_size_m, elements for
    the r-z model; steps), point_integration ("driver" or why not), and per point:
    peak_pressure_Pa, time_peak_pressure_s, first_stress_arrival_s (pressure first above
    1 MPa), peak_shear_Pa, column_peak_pressure_Pa (the model's own peak pressure there); with
    the driver also peak_T_crack_K, hotspot_friction_heat_J_m3 (crack-face heat per unit
    volume, reported beside the ledger) and crack_work_J_m3 (the crack work integral that
    bounds it), ignited / ignition_time_s / ignition_mechanism (a hot spot reached Tc: the
    point's first critical event) and the driver's own summary.
    """
    force = result.hammer["force"]
    i_peak = int(np.argmax(force))
    energy = result.energy
    summary: dict[str, Any] = {
        "velocity_m_s": result.velocity,
        "EK_J": result.EK,
        "peak_hammer_force_N": float(force[i_peak]),
        "time_peak_hammer_force_s": float(result.time[i_peak]),
        "contact_time_s": result.contact_time,
        "ledger_closure": closure_error(energy, result.EK),
        "energy_final_J": {k: float(energy[k][-1])
                           for k in dict.fromkeys((*result.ledger_terms, "W_friction_face"))},
        **result.stats,
        "point_integration": "driver" if points is not None else "not run: switched off",
        "points": {},
    }
    for name, h in histories.items():
        time, pressure = h.time, h.pressure
        entry: dict[str, Any] = {"column_peak_pressure_Pa": float(pressure.max()),
                                 "peak_shear_Pa": float(h.tau.max())}
        if points is not None:
            hist = points[name].history
            time = hist["time [s]"].to_numpy()
            pressure = hist["pressure [Pa]"].to_numpy()
            drv = dict(points[name].summary)
            entry["peak_T_crack_K"] = (float(hist["T_crack [K]"].max())
                                       if "T_crack [K]" in hist else None)
            # the crack-face friction heat per volume, beside the ledger and beside the crack
            # work that bounds it (docs/model.md section 7.1)
            entry["hotspot_friction_heat_J_m3"] = float(hist["friction_heat [J/m^3]"].iloc[-1])
            entry["crack_work_J_m3"] = float(hist["crack_work [J/m^3]"].iloc[-1])
            # a hot spot reached Tc (docs/model.md section 10); with criteria.require_pressure_jump
            # the
            # tablet verdict of criteria/ also asks for the P jump
            event = drv.get("hotspot_ignition")
            entry["ignited"] = event is not None
            entry["ignition_time_s"] = None if event is None else event["time_s"]
            entry["ignition_mechanism"] = None if event is None else event["mechanism"]
            entry["driver"] = drv
        k = int(np.argmax(pressure))
        entry["peak_pressure_Pa"] = float(pressure[k])
        entry["time_peak_pressure_s"] = float(time[k])
        entry["first_stress_arrival_s"] = _first_above(time, pressure, ARRIVAL_PRESSURE)
        summary["points"][name] = entry
    return summary


def run_dropweight(params: Parameters, velocity: float, *, model: str = "column",
                   cells: int | None = None, element_size: float | None = None,
                   duration: float = 300e-6, tablet: ElasticTablet | None = None,
                   with_points: bool = True, sample_interval: float | None = None,
                   progress: TextIO | None = None, **driver_options: Any) -> DropWeightRun:
    """Run the drop-weight test at one impact velocity (docs/model.md sections 9, 9.1, 10).

    Parameters
    ----------
    params : Parameters
    velocity : float
        Impact velocity [m/s].
    model : str
        "column" (the 1D column, default) or "rz" (the 2D axisymmetric model).
    cells : int, optional
        The column's tablet cells (default 40).
    element_size : float, optional
        The r-z model's element size [m] (default 0.5e-3).
    duration : float
        Simulated time [s].
    tablet : ElasticTablet, optional
        The analytic-check tablet instead of the PBX model.
    with_points : bool
        Integrate the points with the driver.
    sample_interval : float, optional
        Sampling interval of the model's histories [s] (default the model's own: 0.05 us for
        the column, 0.5 us for rz).  The points take the first sample at or after each
        multiple of their own interval (1 us), so a model sampled at that interval gives them
        the same histories, bit for bit (what the critical-velocity search and the sweep do;
        docs/dropweight.md "Performance").
    progress : text stream, optional
        Where to show the run's progress (the simulated time, then the points); silent when
        None.
    **driver_options
        Passed to ``pbxmat.point.driver.run_point`` through ``integrate_points``.
    """
    options = model_options(model, cells, element_size)
    bar = ProgressBar("dropweight", duration * 1e6, progress, unit="us")
    try:
        result = simulate(params, velocity, model, duration=duration, tablet=tablet,
                          sample_interval=sample_interval,
                          progress=lambda t: bar.advance_to(t * 1e6, model), **options)
        histories = extract_point_histories(result, params)
        points = None
        if with_points:
            bar.show(f"{model} done; points A-G (driver and hot spots)")
            points = integrate_points(params, histories, **driver_options)
    finally:
        bar.close()
    summary = summarise(result, histories, points)
    return DropWeightRun(result, histories, points, summary)


def load_kernels(params: Parameters, model: str = "column", stream: TextIO | None = None) -> None:
    """Load the compiled kernels of ``model`` into this process (compile them, on a cold cache)
    by a tiny drop-weight run at 8 m/s with the points and their hot spots: the column at 4
    cells for 10 us, the r-z model at 1 mm for 2 us.  Processes forked afterwards
    (``criteria.executor.open_executor(prepare=...)``) inherit them instead of loading or
    compiling them each (docs/model.md, "Compiled kernels").  On a cold cache the model's
    kernels compile in two processes first (``pbxmat.dropweight.warm_up``; ``stream`` gets its
    two lines)."""
    compile_kernels(params, stream, model)
    if model == "column":
        run_dropweight(params, 8.0, cells=4, duration=10e-6, burn=False)
    else:
        run_dropweight(params, 8.0, model=model, element_size=1e-3, duration=2e-6, burn=False)


def column_table(column: ColumnResult, interval: float = 0.5e-6) -> pd.DataFrame:
    """Tidy per-cell, per-time table (column.csv), decimated to ``interval`` [s]."""
    keep = decimate(column.time, interval)
    n = column.z0_cells.size
    c = column.cells
    return pd.DataFrame({
        "time [s]": np.repeat(column.time[keep], n),
        "cell": np.tile(np.arange(n), keep.size),
        "z [m]": c["z"][keep].ravel(),
        "pressure [Pa]": c["pressure"][keep].ravel(),
        "sigma_zz [Pa]": c["sigma_zz"][keep].ravel(),
        "p_w [Pa]": c["p_w"][keep].ravel(),
        "von_mises [Pa]": c["von_mises"][keep].ravel(),
        "damage [-]": c["damage"][keep].ravel(),
        "T_bulk [K]": c["T_bulk"][keep].ravel(),
        "hammer_force [N]": np.repeat(column.hammer["force"][keep], n),
        "hammer_velocity [m/s]": np.repeat(column.hammer["velocity"][keep], n),
    })


def decimate(time: np.ndarray, interval: float) -> np.ndarray:
    """Indices of the first samples at or after each multiple of interval."""
    marks = np.arange(0.0, time[-1] + 0.5 * interval, interval)
    idx = np.unique(np.minimum(np.searchsorted(time, marks - 1e-15), time.size - 1))
    return idx


def point_table(points: dict[str, Any]) -> pd.DataFrame:
    """Tidy table of the driver histories of all points (points.csv)."""
    frames = []
    for name, res in points.items():
        hist = res.history.copy()
        hist.insert(1, "point", name)
        frames.append(hist)
    return pd.concat(frames, ignore_index=True)


def write_outputs(run: DropWeightRun, directory: str | Path,
                  output_interval: float = 0.5e-6, *, overwrite: bool = False,
                  command: str = "pbxmat dropweight") -> list[str]:
    """Write a run's tables, summary and figures into ``directory`` atomically
    (:func:`pbxmat.output.atomic_directory`: ``overwrite`` replaces an earlier pbxmat run only).

    Returns the names of the files written.
    """
    from pbxmat.dropweight.figures import crack_friction_figure, point_figures, run_figures

    first = [e["ignition_time_s"] for e in run.summary["points"].values()
             if e.get("ignition_time_s") is not None]
    marks = {"first ignition": min(first)} if first else {}
    with atomic_directory(directory, overwrite=overwrite, command=command) as tmp:
        run.result.write_model_outputs(tmp, output_interval, marks)
        ledger_table(run.result.energy, run.result.EK).to_csv(tmp / "energy.csv", index=False)
        point_input_table(run.histories).to_csv(tmp / "point_inputs.csv", index=False)
        if run.points is not None:
            point_table(run.points).to_csv(tmp / "points.csv", index=False)
        (tmp / "summary.json").write_text(dumps(run.summary) + "\n")
        run_figures(run.result, run.histories, tmp)
        if run.points is not None:
            point_figures(run.points, tmp)
            crack_friction_figure(run.points, tmp / "crack_friction.png")
        names = sorted(p.name for p in tmp.iterdir())
    return names


def summary_text(summary: dict[str, Any]) -> str:
    """A short human-readable table of a run's summary."""
    ct = summary["contact_time_s"]
    lines = [
        f"impact velocity      {summary['velocity_m_s']:.3g} m/s   EK = {summary['EK_J']:.4g} J",
        f"peak hammer force    {summary['peak_hammer_force_N'] / 1e3:.4g} kN at "
        f"{summary['time_peak_hammer_force_s'] * 1e6:.4g} us",
        "contact time         " + (f"{ct * 1e6:.4g} us" if ct is not None else "still in contact"),
        f"ledger closure       {summary['ledger_closure']:.2e} of EK",
        f"model                {summary['model']}",
        f"point integration    {summary['point_integration']}",
        "point  peak p [MPa]  at [us]  arrival [us]  peak shear [MPa]  ignited",
    ]
    for name, e in summary["points"].items():
        arrival = e["first_stress_arrival_s"]
        lines.append(f"{name:>5}  {e['peak_pressure_Pa'] / 1e6:11.4g}  "
                     f"{e['time_peak_pressure_s'] * 1e6:7.4g}  "
                     f"{'-' if arrival is None else f'{arrival * 1e6:.4g}':>12}  "
                     f"{e['peak_shear_Pa'] / 1e6:16.4g}  {e.get('ignited', '-')}")
    return "\n".join(lines)
