"""Ignition margin of a drop-weight evaluation: how far its hot spots got toward their critical
event, one continuous number whose sign is the verdict (docs/validation_v3.md, "The margin and
where the search evaluates").

Per monitored point and integrated hot-spot site (crack, void, wall):

- a site that reached its critical event at t_c [s]: ``ln(t_end / t_c)`` > 0, how many e-folds
  of time before the end of the simulated history t_end it went critical (larger the earlier);
- any other site: ``T_a (1 / T_crit - 1 / T_peak)`` < 0, the natural log of the ratio of the
  Arrhenius rate at the hot spot's peak temperature T_peak to the rate at the temperature that
  counts as critical, T_crit (``hotspot.T_runaway`` under the runaway definition,
  ``criteria.Tc_fixed`` with ``criteria.use_fixed_Tc``), T_a the activation temperature.

The tablet's margin is the largest of its igniting points' site margins when it ignites, and
the largest site margin of the non-critical sites when it does not (zero when every site went
critical but the verdict, asking for a pressure jump too, is still no ignition: no information
beyond the verdict).  Both branches grow with the impact velocity as long as the hot spots heat
more and earlier; they are continuous on each side of the threshold and jump across it (a hot
spot that runs away overshoots the one that quenches by hundreds of kelvin), so near the
threshold the margin tells no more than the verdict: it is reported with every evaluation
(evaluations.csv, summary.json), not used to place the search's velocities.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from pbxmat.parameters import Parameters


def critical_temperature(params: Parameters) -> float:
    """The temperature a hot spot must reach to count as critical [K]: criteria.Tc_fixed with
    criteria.use_fixed_Tc, else hotspot.T_runaway (docs/model.md section 10)."""
    if params.criteria.use_fixed_Tc:
        return float(params.criteria.Tc_fixed)
    return float(params.hotspot.T_runaway)


def site_margin(params: Parameters, peak_T_K: float, critical_time_s: float | None,
                end_time_s: float) -> float:
    """One hot-spot site's margin (the module docstring).

    Parameters
    ----------
    params : Parameters
        Uses reaction.T_a [K] and :func:`critical_temperature`.
    peak_T_K : float
        Highest temperature of the site's hottest node over its history [K].
    critical_time_s : float or None
        Time of its critical event [s] (None: none).
    end_time_s : float
        End of the simulated history [s] (> critical_time_s).
    """
    if critical_time_s is not None:
        return math.log(end_time_s / max(critical_time_s, end_time_s * 1e-12))
    T_crit = critical_temperature(params)
    return float(params.reaction.T_a) * (1.0 / T_crit - 1.0 / max(peak_T_K, 1e-300))


def point_margins(params: Parameters, result: Any) -> dict[str, float]:
    """The site margins of one monitored point's driver result, by site (the sites that were
    integrated; a site without a localised source stays at the bulk temperature and has
    none); empty for a result without hot-spot solves."""
    hs = getattr(result, "hotspots", None)
    if hs is None:
        return {}
    end = float(result.history["time [s]"].iloc[-1])
    out = {}
    for site, res in hs.results.items():
        if res is None:
            continue
        event = hs.events.get(site)
        out[site] = site_margin(params, float(res.T_max.max()),
                                None if event is None else event.time_s, end)
    return out


def tablet_margin(margins: Mapping[str, Mapping[str, float]],
                  igniting_points: set[str], ignited: bool) -> float | None:
    """The tablet's margin from the site margins by point (the module docstring); None when no
    site was integrated at all."""
    if ignited:
        found = [m for p in igniting_points for m in margins.get(p, {}).values() if m > 0.0]
        return max(found) if found else None
    found = [m for sites in margins.values() for m in sites.values()]
    if not found:
        return None
    below = [m for m in found if m < 0.0]
    return max(below) if below else 0.0
