"""Single-element stress-path driver: the material point along a prescribed loading path.

``run_points`` integrates the mechanics of one or several points (``pbxmat.point.integrators``) and
returns, per point, a ``PointResult`` with a history table whose columns are named
``quantity [unit]``.  ``run_test`` runs one of the ready-made tests of ``pbxmat.point.loading``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from pbxmat.errors import InputError, SolverError
from pbxmat.material.dominant_crack import TYPE_NAMES
from pbxmat.material.model import MaterialModel
from pbxmat.material.tensors import COMPONENTS
from pbxmat.parameters import Parameters
from pbxmat.point.hotspots import SITES, PointHotspots, hotspot_columns, solve_point_hotspots
from pbxmat.point.integrators import (
    DEFAULT_DT_EXPLICIT,
    DEFAULT_RTOL,
    MechanicsSolution,
    integrate,
)
from pbxmat.point.loading import LoadingPath, ready_made
from pbxmat.sundials_output import captured

DEFAULT_N_OUT = 201

#: the loading component and its sign of each ready-made test
TEST_AXIS = {"uniaxial-stress": "zz", "uniaxial-tension": "zz", "uniaxial-strain": "zz",
             "shear": "xz", "hydrostatic": "zz", "triaxial": "zz"}


@dataclass
class PointResult:
    """Outcome of one material point.

    name : point label; history : one row per output time, columns ``quantity [unit]``
    (reactive: the burn term is on after the point's critical event); summary : peak values,
    final state, hot-spot events and run statistics (JSON-ready); solution : the raw states of
    the run before the critical event; hotspots : the hot-spot results and events (None when
    hot spots were not asked for); inert : the same point without any reaction (computed only
    when a hot spot reached its critical temperature and ``burn`` is on: the reference of the
    P-jump criterion)
    """

    name: str
    history: pd.DataFrame
    summary: dict
    solution: MechanicsSolution = field(repr=False)
    hotspots: PointHotspots | None = field(default=None, repr=False)
    inert: pd.DataFrame | None = field(default=None, repr=False)


def history_table(model: MaterialModel, t: np.ndarray, y: np.ndarray,
                  D: np.ndarray, burning: bool = False) -> pd.DataFrame:
    """History table of one point from its states y (n_out, size) and strain rates D (n_out, 6)."""
    _, info = model.rates(y, D, burning)
    lay = model.layout
    view = lay.view
    cols: dict[str, np.ndarray] = {"time [s]": t}
    strain = view(y, "strain")
    for k, c in enumerate(COMPONENTS):
        cols[f"strain_{c} [-]"] = strain[:, k]
    for k, c in enumerate(COMPONENTS):
        cols[f"stress_{c} [Pa]"] = info["stress"][:, k]
    for k, c in enumerate(COMPONENTS):
        cols[f"strain_rate_{c} [1/s]"] = D[:, k]
    a_cr = model.params.crack.a_cr
    cols.update({
        "pressure [Pa]": info["pressure"],
        "von_mises [Pa]": info["von_mises"],
        "crack_radius [m]": info["crack_radius"],
        "crack_ratio [-]": info["crack_radius"] / a_cr,
        "damage [-]": info["damage"],
        "crack_type [-]": info["crack_type"].astype(int),
        "crack_rate [m/s]": info["crack_rate"],
        "porosity [-]": view(y, "f_c"),
        "f_star [-]": info["f_star"],
        "plastic_strain [-]": view(y, "eps_p"),
        "matrix_strength [Pa]": info["Y_M"],
        "density [kg/m^3]": view(y, "rho"),
        "T_bulk [K]": view(y, "T_b"),
        "reaction_fraction [-]": view(y, "lam"),
        "internal_energy [J/kg]": view(y, "e_int"),
        "sigma_n [Pa]": info["sigma_n"],
        "tau [Pa]": info["tau"],
        "slip [m]": info["slip"],
        "contact_stress [Pa]": info["contact_stress"],
        "friction [-]": info["friction"],
        # the sliding fraction in force: the state clipped to [0, 1] as friction_in_force reads it
        "sliding [-]": np.clip(view(y, "sliding"), 0.0, 1.0),
        "lock_ratio [-]": info["lock_ratio"],
        "lock_threshold [-]": info["lock_threshold"],
        "tau_eff [Pa]": info["tau_eff"],
        "slip_rate [m/s]": info["slip_rate"],
        "T_mech_rate [K/s]": info["T_mech_rate"],
        "T_mech [K]": view(y, "T_mech"),
        "plastic_strain_rate [1/s]": info["eps_p_dot"],
        "porosity_rate [1/s]": info["porosity_rate"],
        "stress_work [J/m^3]": view(y, "W_work"),
        "viscous_dissipation [J/m^3]": view(y, "W_ve"),
        "plastic_work [J/m^3]": view(y, "W_p"),
        "crack_dissipation [J/m^3]": view(y, "W_cr"),
        "crack_work [J/m^3]": view(y, "W_cr_work"),
    })
    # crack-face friction (docs/model.md section 7.1): sliding speeds and fluxes of the state and
    # its rates; the hot spot sees the face shear tau_f = mu |sigma_n| and the sliding speed
    # 2 q / tau_f that delivers the capped flux q = q_el + q_p
    shear = info["friction"] * info["contact_stress"]
    flux = info["face_flux_el"] + info["face_flux_p"]
    cols.update({
        "face_shear [Pa]": shear,
        "sliding_speed_el [m/s]": info["sliding_speed_el"],
        "sliding_speed_p [m/s]": info["sliding_speed_p"],
        "sliding_speed [m/s]": np.divide(2.0 * flux, shear, out=np.zeros_like(flux),
                                         where=shear > 0.0),
        "face_flux_el [W/m^2]": info["face_flux_el"],
        "face_flux_p [W/m^2]": info["face_flux_p"],
        "face_flux [W/m^2]": flux,
        "friction_power [W/m^3]": info["friction_power"],
        "friction_heat [J/m^3]": view(y, "W_fric"),
        "face_heat [J/m^2]": view(y, "face_heat"),
    })
    return pd.DataFrame(cols)


def forcing_table(model: MaterialModel, t: np.ndarray, y: np.ndarray) -> pd.DataFrame:
    """The hot spots' forcing of one point from its states y (n, size) at the times t (n,)
    [s] (docs/model.md section 7): the quantities of the state alone (no strain rate), so the
    table can follow the integrator's own steps."""
    info = model.state_terms(y)
    view = model.layout.view
    return pd.DataFrame({
        "time [s]": t,
        "face_shear [Pa]": info["friction"] * info["contact_stress"],
        "face_heat [J/m^2]": view(y, "face_heat"),
        "T_mech [K]": view(y, "T_mech"),
        "porosity [-]": view(y, "f_c"),
        "porosity_rate [1/s]": info["porosity_rate"],
        "matrix_strength [Pa]": info["Y_M"],
    })


#: history columns of quantities that never decrease: cracks never heal (docs/model.md
#: section 3), so the crack radius and the damage only grow; the equivalent plastic strain, the
#: reaction progress and the dissipations accumulate non-negative rates
MONOTONE_COLUMNS = ("crack_radius [m]", "crack_ratio [-]", "damage [-]", "plastic_strain [-]",
                    "reaction_fraction [-]", "viscous_dissipation [J/m^3]",
                    "plastic_work [J/m^3]", "crack_dissipation [J/m^3]",
                    "friction_heat [J/m^3]", "face_heat [J/m^2]", "hotspot_reaction [-]")


def monotone_history(history: pd.DataFrame) -> pd.DataFrame:
    """The history with each of MONOTONE_COLUMNS replaced by its running maximum.

    Why: CVODE controls the local error of the state as a whole (a weighted RMS norm at rtol
    and atol over all components), not the sign of each component's increment.  Where an
    accumulating state's rate switches off (a crack stops growing under a shear reversal, a
    dissipation stops) the BDF steps can bring it back a little below its earlier value, by
    about the local error: measured up to 6.5e-6 of the crack dissipation's total and 2.4e-7
    of the crack radius at CVODE's own steps (not only in the interpolation between them) at
    rtol 1e-6 on a shear reversal, 3.4e-6 on random paths (issue 17).  The running maximum
    removes these decreases, each below the integration's error, from the reported history;
    the integration itself (the states the next steps start from) is untouched.
    """
    present = [c for c in MONOTONE_COLUMNS if c in history]
    return history.assign(**{c: np.maximum.accumulate(history[c].to_numpy()) for c in present})


def _summary(history: pd.DataFrame, axis: str | None, stats: dict) -> dict:
    h = history
    out: dict = {}
    if axis is not None:
        stress = h[f"stress_{axis} [Pa]"].to_numpy()
        strain = h[f"strain_{axis} [-]"].to_numpy()
        i = int(np.argmax(np.abs(stress)))
        out.update(loading_component=axis, peak_stress_Pa=float(stress[i]),
                   strain_at_peak=float(strain[i]))
    ip = int(np.argmax(h["pressure [Pa]"].to_numpy()))
    iv = int(np.argmax(h["von_mises [Pa]"].to_numpy()))
    out.update(
        peak_pressure_Pa=float(h["pressure [Pa]"].iloc[ip]),
        time_peak_pressure_s=float(h["time [s]"].iloc[ip]),
        peak_von_mises_Pa=float(h["von_mises [Pa]"].iloc[iv]),
        final_damage=float(h["damage [-]"].iloc[-1]),
        final_crack_radius_m=float(h["crack_radius [m]"].iloc[-1]),
        final_crack_type=int(h["crack_type [-]"].iloc[-1]),
        final_crack_type_name=TYPE_NAMES[int(h["crack_type [-]"].iloc[-1])],
        final_porosity=float(h["porosity [-]"].iloc[-1]),
        final_plastic_strain=float(h["plastic_strain [-]"].iloc[-1]),
        max_abs_strain=float(np.abs(h[[f"strain_{c} [-]" for c in COMPONENTS]].to_numpy()).max()),
        max_T_bulk_K=float(h["T_bulk [K]"].max()),
        final_reaction_fraction=float(h["reaction_fraction [-]"].iloc[-1]),
        crack_type_share_loaded=crack_type_shares(h),
        stats={k: v for k, v in stats.items()},
    )
    return out


#: a point is loaded while its pressure exceeds this [Pa] (the stress arrival of the
#: drop-weight summary)
LOADED_PRESSURE = 1.0e6


def crack_type_shares(history: pd.DataFrame) -> dict[str, float]:
    """Share of the loaded output times (pressure above LOADED_PRESSURE) spent in each growth
    type of the dominant crack, keyed by the type's name (docs/model.md section 3); all zero if
    never
    loaded."""
    loaded = history["pressure [Pa]"].to_numpy() > LOADED_PRESSURE
    types = history["crack_type [-]"].to_numpy()[loaded].astype(int)
    return {TYPE_NAMES[k]: float(np.mean(types == k)) if types.size else 0.0
            for k in sorted(TYPE_NAMES)}


def _event_summary(hs: PointHotspots | None) -> dict:
    if hs is None:
        return {}
    out: dict = {}
    for site in SITES:
        res, ev = hs.results[site], hs.events[site]
        out[f"peak_T_{site}_K"] = None if res is None else res.T_peak
        out[f"{site}_melt_onset_s"] = None if res is None else res.melt_onset_s
        out[f"{site}_runaway_s"] = None if res is None else res.runaway_s
        out[f"{site}_critical"] = None if ev is None else {
            "time_s": ev.time_s, "T_K": ev.T_K, "T_fk_K": ev.T_fk_K}
    first = hs.first
    out["hotspot_ignition"] = None if first is None else {
        "time_s": first.time_s, "mechanism": first.site, "T_K": first.T_K, "T_fk_K": first.T_fk_K}
    return out


def run_points(params: Parameters, paths: dict[str, LoadingPath], *,
               t_out: np.ndarray | None = None, n_out: int = DEFAULT_N_OUT,
               method: str = "cvode", rtol: float = DEFAULT_RTOL,
               dt: float = DEFAULT_DT_EXPLICIT, reactive: bool = True,
               hotspots: bool = False, burn: bool = True,
               walls: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] | None = None,
               axis: str | None = None) -> dict[str, PointResult]:
    """Integrate several points together; one ``PointResult`` per path name.

    Parameters
    ----------
    params : the parameter set
    paths : point name -> loading path (all on the same time span)
    t_out : output times [s] (default: ``n_out`` equally spaced over the common span); the hot
        spots are driven on this grid, so it must resolve the loading
    method, rtol, dt : see ``pbxmat.point.integrators``
    reactive : False for a run without any reaction
    hotspots : integrate the hot spots (docs/model.md section 7), find their critical events and
    run the
        burn term of docs/model.md section 8 from the point's first critical event on
    burn : with ``hotspots`` and ``reactive``: after a point's first critical event, integrate
        the burn and the inert reference run of the pressure-jump criterion (docs/model.md section
        10);
        False leaves the point's history unburnt and without a reference (the Tc verdict
        needs only the event, which the hot spots give)
    walls : point name -> (time [s], |tau_wall| [Pa], |v_z| [m/s]) for the sleeve-wall hot spot
    axis : loading component whose peak the summary reports (the ready-made tests set it)
    """
    if not paths:
        raise InputError("no loading path given")
    if n_out < 2:
        raise InputError(f"n_out = {n_out} is out of range: allowed n_out >= 2")
    walls = walls or {}
    unknown = set(walls) - set(paths)
    if unknown:
        raise InputError(f"wall forcing given for unknown point(s) {sorted(unknown)}")
    t0 = max(p.time[0] for p in paths.values())
    t1 = min(p.time[-1] for p in paths.values())
    if t_out is None:
        t_out = np.linspace(t0, t1, n_out)
    t_out = np.asarray(t_out, dtype=float)
    options = dict(method=method, rtol=rtol, dt=dt)
    model = MaterialModel(params, reactive=reactive)
    names = list(paths)
    parts = _integrate_jointly(model, paths, t_out, record_steps=hotspots, **options)
    results = {}
    for name in names:
        sol, i = parts[name]
        own = MechanicsSolution(sol.t, sol.y[i:i + 1], sol.D[i:i + 1], sol.stats)
        hist = history_table(model, sol.t, sol.y[i], sol.D[i])
        hs = inert = None
        stats = dict(sol.stats)
        if hotspots:
            # driven on the mechanics' own steps (CVODE), else on the output grid
            forcing = None if sol.t_steps is None else forcing_table(
                model, *_distinct(sol.t_steps, sol.y_steps[i]))
            with captured() as hotspot_output:
                try:
                    hs = solve_point_hotspots(params, hist, walls.get(name), forcing)
                except SolverError as exc:  # name the point as well as its hot spot
                    raise SolverError(exc.why, time_s=exc.time_s,
                                      point=f"{name} ({exc.point} hot spot)",
                                      variable=exc.variable) from None
            stats["sundials_warnings"] += hotspot_output.warnings
            first = hs.first
            k = sol.t.size if first is None else int(np.searchsorted(sol.t, first.time_s))
            # a critical event at the last output leaves no time to burn
            if k < sol.t.size - 1 and reactive and burn:
                path = paths[name]
                tail = integrate(model, [path], sol.t[k:], y0=sol.y[i:i + 1, k],
                                 burning=np.array([True]), names=[name], **options)
                burnt = history_table(model, tail.t, tail.y[0], tail.D[0], burning=True)
                hist = pd.concat([hist.iloc[:k], burnt], ignore_index=True)
                inert_model = MaterialModel(params, reactive=False)
                ref = integrate(inert_model, [path], sol.t, names=[name], **options)
                inert = history_table(inert_model, ref.t, ref.y[0], ref.D[0])
                stats["burn_run"] = tail.stats
                stats["inert_run"] = ref.stats
                stats["sundials_warnings"] += (tail.stats["sundials_warnings"]
                                               + ref.stats["sundials_warnings"])
            hist = hist.assign(**hotspot_columns(hist, hs, name in walls))
        hist = monotone_history(hist)
        inert = None if inert is None else monotone_history(inert)
        summary = _summary(hist, axis, stats)
        summary.update(_event_summary(hs))
        results[name] = PointResult(name, hist, summary, own, hs, inert)
    return results


def _integrate_jointly(model: MaterialModel, paths: dict[str, LoadingPath], t_out: np.ndarray,
                       **options: Any) -> dict[str, tuple[MechanicsSolution, int]]:
    """The points' mechanics: point name -> (its solution, its row in that solution).

    The points are integrated together, one block-diagonal system under one step and Newton
    control.  That shared control can fail where every point alone integrates (a stiff moment
    of one point, taken in steps sized for all of them: docs/dropweight.md, "Points integrated
    together"); the points are then integrated one by one, and a point that fails
    alone is the one the error names.  Where the joint integration succeeds its result is
    returned unchanged.
    """
    names = list(paths)
    try:
        joint = integrate(model, list(paths.values()), t_out, names=names, **options)
    except SolverError:
        if len(names) == 1:
            raise
    else:
        return {name: (joint, i) for i, name in enumerate(names)}
    return {name: (integrate(model, [paths[name]], t_out, names=[name], **options), 0)
            for name in names}


def _distinct(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rows of strictly increasing times (a restart repeats its start time)."""
    keep = np.append(True, np.diff(t) > 0.0)
    return t[keep], y[keep]


def run_point(params: Parameters, path: LoadingPath, *, name: str = "point",
              **kwargs) -> PointResult:
    """One point along one path (keywords as for ``run_points``)."""
    return run_points(params, {name: path}, **kwargs)[name]


def run_test(params: Parameters, test: str, rate: float, strain: float,
             confinement: float = 0.0, **kwargs) -> PointResult:
    """A ready-made test (``pbxmat.point.loading.TESTS``) at a constant strain rate [1/s] up to the
    strain magnitude ``strain`` [-] (the triaxial test under the lateral pressure
    ``confinement`` [Pa]); keywords as for ``run_points``."""
    path = ready_made(test, rate, strain, confinement, params.K_bulk)
    return run_point(params, path, name=test, axis=TEST_AXIS[test], **kwargs)
