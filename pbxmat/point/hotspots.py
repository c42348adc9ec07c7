"""Hot spots of one material point, driven one way by its mechanical history (docs/model.md
sections 7, 10).

The mechanics of a point (``pbxmat.point.integrators``) is integrated first; its history then drives

- the shear-crack slab (7.1): the face heat per area of the material point (the friction of the
  sliding faces: elastic slip and plastic shear, each capped by the dissipation it draws on;
  ``pbxmat.material.model.crack_face_friction``), the face friction stress mu |sigma_n| (the
  melt-viscosity variant) and the bulk heating;
- the void shell (7.2): f_c, df_c/dt, Y_M and the bulk heating;
- the sleeve-wall slab (7.3), for boundary points: |tau_wall|, the side's sliding speed and the
  bulk heating.

The face heat and the bulk heating enter as the integrals the mechanics integrated (``face_heat``,
``T_mech``; ``pbxmat.hotspot.forcing.Integral``), so every output interval delivers exactly their
increments, whatever the interval (docs/model.md section 7.1).

Each site's critical time is the runaway onset of docs/model.md section 10 (the first output
time from which a source-free restart still runs away), or, with ``criteria.use_fixed_Tc``, the
first time the hot spot reaches ``criteria.Tc_fixed``.  A site without any localised source
stays at the bulk temperature exactly (uniform source, adiabatic boundaries), so it is not
integrated.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from pbxmat.hotspot import (
    HotspotProperties,
    HotspotResult,
    runaway_onset,
    solve_crack_hotspot,
    solve_void_hotspot,
    solve_wall_hotspot,
)
from pbxmat.hotspot.forcing import Integral
from pbxmat.parameters import Parameters

SITES = ("crack", "void", "wall")


@dataclass(frozen=True)
class CriticalEvent:
    """A hot spot reached its critical temperature.

    site : "crack", "void" or "wall"; time_s [s]; T_K : hot-spot temperature then [K];
    T_fk_K : Frank-Kamenetskii critical temperature for the hot spot's half-width [K] (None
    with the fixed-Tc option or when the half-width is undefined); runaway_s : first time the
    hot spot reached T_runaway [s] (None if it did not within the history)
    """

    site: str
    time_s: float
    T_K: float
    T_fk_K: float | None
    runaway_s: float | None


@dataclass
class PointHotspots:
    """The hot spots of one point: per site, the result (None: stayed at T_b) and its event."""

    results: dict[str, HotspotResult | None]
    events: dict[str, CriticalEvent | None]

    @property
    def first(self) -> CriticalEvent | None:
        """Earliest critical event among the sites (ties: crack, void, wall)."""
        found = [e for s in SITES if (e := self.events.get(s)) is not None]
        return min(found, key=lambda e: (e.time_s, SITES.index(e.site))) if found else None


def _critical_event(props: HotspotProperties, params: Parameters, site: str,
                    res: HotspotResult) -> CriticalEvent | None:
    crit = params.criteria
    if crit.use_fixed_Tc:
        hit = np.nonzero(res.T_hotspot >= crit.Tc_fixed)[0]
        if hit.size == 0:
            return None
        i = int(hit[0])
        return CriticalEvent(site, float(res.t[i]), float(res.T_hotspot[i]), None, res.runaway_s)
    onset = runaway_onset(props, res)
    if onset is None:
        return None
    return CriticalEvent(site, onset.t_s, onset.T_K, onset.T_fk_K, res.runaway_s)


def _on_grid(t_src: np.ndarray, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    return np.interp(t, t_src, values)


def solve_point_hotspots(params: Parameters, history: pd.DataFrame,
                         wall: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
                         forcing: pd.DataFrame | None = None) -> PointHotspots:
    """Integrate the hot spots of one point along its mechanical history.

    Parameters
    ----------
    params : the parameter set
    history : the point's history table (``pbxmat.point.driver.history_table``); the hot
        spots' outputs are at its times
    wall : optional (time [s], |tau_wall| [Pa], |v_z| [m/s]) of the sleeve-wall contact
    forcing : optional table of the forcing on a finer grid (``pbxmat.point.driver.
        forcing_table``: the mechanics' own steps); default: the history's columns
    """
    props = HotspotProperties.from_parameters(params)
    t_out = history["time [s]"].to_numpy()
    source = history if forcing is None else forcing
    t = source["time [s]"].to_numpy()
    # the heats the mechanics integrated, delivered exactly over every interval of the grid
    heating = Integral(source["T_mech [K]"].to_numpy())
    face_heat = np.maximum.accumulate(source["face_heat [J/m^2]"].to_numpy())
    results: dict[str, HotspotResult | None] = {s: None for s in SITES}
    if face_heat[-1] > face_heat[0]:
        results["crack"] = solve_crack_hotspot(props, t, source["face_shear [Pa]"].to_numpy(),
                                               Integral(face_heat), heating, t_out=t_out)
    rate = source["porosity_rate [1/s]"].to_numpy()
    if np.any(rate < 0.0):
        # f_c may undershoot 0 by the integration's absolute tolerance (the point driver's range
        # check allows it, pbxmat.point.integrators.range_violation); the pore it sizes has f >= 0
        results["void"] = solve_void_hotspot(
            props, t, np.maximum(source["porosity [-]"].to_numpy(), 0.0), rate,
            source["matrix_strength [Pa]"].to_numpy(), heating, t_out=t_out)
    if wall is not None:
        shear = _on_grid(wall[0], np.abs(wall[1]), t)
        speed = _on_grid(wall[0], np.abs(wall[2]), t)
        if np.any(shear * speed > 0.0):
            results["wall"] = solve_wall_hotspot(props, t, shear, speed, heating, t_out=t_out)
    events = {s: (_critical_event(props, params, s, r) if r is not None else None)
              for s, r in results.items()}
    return PointHotspots(results, events)


def hotspot_columns(history: pd.DataFrame, hs: PointHotspots, with_wall: bool) -> dict:
    """History columns of the hot spots on the history's time grid.

    A site that was not integrated sits at T_b.  After a hot spot's runaway (where its solve
    stops) its columns hold the runaway values.
    """
    t = history["time [s]"].to_numpy()
    T_b = history["T_bulk [K]"].to_numpy()

    def on_grid(res: HotspotResult | None, values: str, default: np.ndarray) -> np.ndarray:
        if res is None:
            return default
        v = getattr(res, values)
        out = np.interp(t, res.t, v)
        out[t > res.t[-1]] = v[-1]
        return out

    zero = np.zeros_like(t)
    cols = {
        "T_crack [K]": on_grid(hs.results["crack"], "T_hotspot", T_b),
        "melt_fraction [-]": on_grid(hs.results["crack"], "melt_fraction", zero),
        "T_void [K]": on_grid(hs.results["void"], "T_hotspot", T_b),
    }
    if with_wall:
        cols["T_wall [K]"] = on_grid(hs.results["wall"], "T_hotspot", T_b)
    reaction = [on_grid(r, "hotspot_reaction", zero) for r in hs.results.values()]
    cols["hotspot_reaction [-]"] = np.max(reaction, axis=0)
    return cols
