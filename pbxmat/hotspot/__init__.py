"""Hot-spot sub-models of docs/model.md section 7 and the critical hot-spot temperature (section
10).

Driven one way by the mechanics: forcing arrays on a time grid, linear in time between points,
or the derivative of a monotone cubic through the samples of their integral
(``pbxmat.hotspot.forcing.Integral``).

>>> props = HotspotProperties.from_parameters(load_parameters())
>>> crack = solve_crack_hotspot(props, t, tau_f, q_face, dTb_dt)         # docs/model.md section 7.1
>>> void = solve_void_hotspot(props, t, f_c, f_c_dot, Y_M, dTb_dt)       # docs/model.md section 7.2
>>> wall = solve_wall_hotspot(props, t, tau_wall_abs, v_z_abs, dTb_dt)   # docs/model.md section 7.3
>>> onset = runaway_onset(props, crack)                                  # docs/model.md section 10
"""

from pbxmat.hotspot.critical import (
    FK_CRITICAL,
    RunawayOnset,
    critical_wall_temperature,
    frank_kamenetskii_parameter,
    frank_kamenetskii_temperature,
    half_width_at_half_maximum,
    runaway_onset,
    transient_critical_temperature,
)
from pbxmat.hotspot.properties import HotspotProperties
from pbxmat.hotspot.result import HotspotResult
from pbxmat.hotspot.slab import solve_crack_hotspot, solve_wall_hotspot
from pbxmat.hotspot.sphere import solve_void_hotspot

__all__ = [
    "FK_CRITICAL",
    "HotspotProperties",
    "HotspotResult",
    "RunawayOnset",
    "critical_wall_temperature",
    "frank_kamenetskii_parameter",
    "frank_kamenetskii_temperature",
    "half_width_at_half_maximum",
    "runaway_onset",
    "solve_crack_hotspot",
    "solve_void_hotspot",
    "solve_wall_hotspot",
    "transient_critical_temperature",
]
