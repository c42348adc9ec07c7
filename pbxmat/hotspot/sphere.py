"""Void-collapse hot spot: conduction in the matrix shell around a void (docs/model.md section 7.2).

Incompressible shell r_void <= r <= b with f_c = r_void^3 / b^3 and
b^3 - r_void^3 = X_b = b0^3 (1 - f0).  In the Lagrangian volume coordinate X = r^3 - r_void^3
(fixed per matrix particle) the control volumes are constant and only the radii move:
r^3 = X + r_void^3 with r_void^3 = f_c X_b / (1 - f_c).  From the porosity rate,
r_void^2 r_void_dot = X_b f_c_dot / (3 (1 - f_c)^2), and per control volume [r_a, r_b]:

    plastic work   chi * 8 pi Y_M r_void^2 |r_void_dot| ln(r_b / r_a)
    viscous work   chi * 16 pi eta_void (r_void^2 r_void_dot)^2 (r_a^-3 - r_b^-3)   (eta_void > 0)

(the shell integrals of W(r) = 2 Y_M r_void^2 |r_void_dot| / r^3 and of
12 eta_void r_void^4 r_void_dot^2 / r^6), plus the bulk baseline rho c_v (dT_b/dt)_mech less the
compaction work, subtracted uniformly per unit matrix volume so that it removes exactly the plastic
work placed around the void.  dT/dr = 0 at r_void and at b.  Below f_min the model freezes: the
geometry stays at f_min and the collapse work stops; conduction and reaction go on.
"""

from __future__ import annotations

import math

import numpy as np

from pbxmat.errors import InputError
from pbxmat.hotspot.conduction import VOID, HeatSystem, Source, forcing_source
from pbxmat.hotspot.forcing import Integral, PiecewiseForcing
from pbxmat.hotspot.kinetics import MELT_WIDTH_K
from pbxmat.hotspot.mesh import FVMesh, graded_nodes
from pbxmat.hotspot.properties import HotspotProperties
from pbxmat.hotspot.result import HotspotResult
from pbxmat.hotspot.runner import restart_state, run_system, standard_events

N_NODES = 40
"""Default number of shell nodes."""
FIRST_CELL_M = 1.0e-8
"""Default first radial cell at the void surface in the initial configuration [m]."""


def void_mesh(props: HotspotProperties, f0: float, n_nodes: int = N_NODES,
              first_cell_m: float = FIRST_CELL_M) -> FVMesh:
    """Shell mesh from r_void0 = f0^(1/3) b0 to b0, graded toward the void (docs/model.md section
    7.2).

    Parameters
    ----------
    props : HotspotProperties
    f0 : float
        Porosity of the initial configuration [-].
    n_nodes : int
        Number of nodes.
    first_cell_m : float
        First radial cell at the void surface [m].

    Returns
    -------
    FVMesh
        Sphere mesh in the volume coordinate X = r^3 - r_void0^3.
    """
    r_void0 = math.cbrt(f0) * props.b0
    return FVMesh.sphere(r_void0 + graded_nodes(props.b0 - r_void0, n_nodes, first_cell_m))


def void_source(props: HotspotProperties, mesh: FVMesh, forcing: PiecewiseForcing,
                f_min: float) -> Source:
    """The void shell's Source (the module docstring) from the forcing channels f_c [-],
    df_c/dt [1/s], Y_M [Pa] and the bulk heating [K/s]; frozen below f_min [-]."""
    return forcing_source(VOID, mesh, props, forcing, x_b=float(mesh.faces[-1]), f_min=f_min,
                          chi=props.chi, eta_void=props.eta_void,
                          vol_share=mesh.volumes / mesh.volumes.sum())


def solve_void_hotspot(props: HotspotProperties, t: np.ndarray, porosity: np.ndarray,
                       porosity_rate_1_s: np.ndarray, matrix_yield_Pa: np.ndarray,
                       bulk_heating_K_s: np.ndarray | Integral, *, f0: float | None = None,
                       f_min: float | None = None, n_nodes: int = N_NODES,
                       first_cell_m: float = FIRST_CELL_M, rtol: float = 1e-5,
                       atol_T: float = 1e-3, atol_y: float = 1e-9, integrator: str = "band",
                       explicit_dt: float | None = None, stop_at_runaway: bool = True,
                       melt_width_K: float = MELT_WIDTH_K, max_num_steps: int = 200_000,
                       state0: np.ndarray | None = None,
                       t_out: np.ndarray | None = None) -> HotspotResult:
    """Void-collapse hot spot in the Lagrangian volume coordinate (docs/model.md section 7.2).

    Parameters
    ----------
    props : HotspotProperties
    t : ndarray
        Time grid [s], strictly increasing.
    porosity : ndarray
        True porosity f_c [-], 0 < f_c < 1.
    porosity_rate_1_s : ndarray
        df_c/dt [1/s] (negative in collapse; the work uses its magnitude).
    matrix_yield_Pa : ndarray
        Matrix yield strength Y_M [Pa], >= 0.
    bulk_heating_K_s : ndarray or Integral
        Bulk mechanical heating (dT_b/dt)_mech [K/s], any sign, or the samples of its integral
        [K] (``pbxmat.hotspot.forcing.Integral``).
    f0 : float, optional
        Porosity of the initial configuration (default ``props.f0``); fixes X_b = b0^3 (1 - f0).
    f_min : float, optional
        Freeze porosity (default 1e-3 f0, docs/model.md section 6).
    n_nodes, first_cell_m : int, float
        Shell mesh: node count and first radial cell [m].
    rtol, atol_T, atol_y, integrator, explicit_dt, stop_at_runaway, melt_width_K, max_num_steps, \
state0, t_out
        As for :func:`pbxmat.hotspot.slab.solve_crack_hotspot`.

    Returns
    -------
    HotspotResult
        ``kind = "void"``; ``T_void`` is T(r_void, t); heats per void cell [J].
    """
    f0 = props.f0 if f0 is None else f0
    f_min = 1e-3 * f0 if f_min is None else f_min
    if not 0.0 < f0 < 1.0:
        raise InputError(f"void hot spot f0 = {f0!r}: allowed 0 < f0 < 1")
    if not 0.0 < f_min <= f0:
        raise InputError(f"void hot spot f_min = {f_min!r}: allowed 0 < f_min <= f0")
    forcing = PiecewiseForcing(t, {"porosity": porosity, "porosity_rate_1_s": porosity_rate_1_s,
                                   "matrix_yield_Pa": matrix_yield_Pa,
                                   "bulk_heating_K_s": bulk_heating_K_s},
                               signed=("porosity_rate_1_s", "bulk_heating_K_s"))
    if np.any(forcing.values[:, 0] >= 1.0):
        raise InputError("void hot spot porosity: allowed 0 <= porosity < 1")
    mesh = void_mesh(props, f0, n_nodes, first_cell_m)
    system = HeatSystem(props, mesh, void_source(props, mesh, forcing, f_min),
                        melt_width=melt_width_K)
    events = standard_events(props, stop_at_runaway=stop_at_runaway)

    return run_system("void", props, system, restart_state(system, state0),
                      forcing.t if t_out is None else t_out, system.inner_radius_cubed,
                      events=events, integrator=integrator, rtol=rtol, atol_T=atol_T, atol_y=atol_y,
                      max_num_steps=max_num_steps, explicit_dt=explicit_dt)
