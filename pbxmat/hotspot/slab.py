"""Slab hot spots: shear-crack friction (docs/model.md section 7.1) and sleeve-wall friction
(docs/model.md section 7.3).

A half-slab 0 <= x <= L_x normal to the heated face (the two crack faces are symmetric, so one
face and half of the friction heat), adiabatic at x = L_x, every node also heated by the bulk
mechanical heating rho c_v (dT_b/dt)_mech.  Face heat per unit area:

- crack: the face flux q of the material point (docs/model.md 7.1: the friction of the sliding
  faces, tau_f v_c / 2 with the face friction stress tau_f = mu |sigma_n|, capped by the
  dissipation it draws on), friction kept through the melt film; with eta_melt > 0, once the
  face has melted (face enthalpy past the liquidus) the face heat
  max(tau_f, eta_melt v_c / l_melt) v_c / 2 at the sliding speed v_c = 2 q / tau_f is deposited
  uniformly over 0 <= x <= l_melt / 2 instead;
- wall: q = phi_w |tau_wall| |v_z|, phi_w the PBX share by thermal effusivity (docs/model.md
section 7.3).
"""

from __future__ import annotations

import numpy as np

from pbxmat.hotspot.conduction import (
    CRACK,
    CRACK_MELT,
    SURFACE,
    WALL,
    HeatSystem,
    Source,
    forcing_source,
)
from pbxmat.hotspot.forcing import Integral, PiecewiseForcing
from pbxmat.hotspot.kinetics import MELT_WIDTH_K
from pbxmat.hotspot.mesh import FVMesh, graded_nodes
from pbxmat.hotspot.properties import HotspotProperties
from pbxmat.hotspot.result import HotspotResult
from pbxmat.hotspot.runner import restart_state, run_system, standard_events

N_NODES = 40
"""Default number of slab nodes."""
FIRST_CELL_M = 2.0e-8
"""Default first-cell size at the face [m] (resolves the sub-micron reactive layer at runaway)."""


def slab_mesh(props: HotspotProperties, n_nodes: int = N_NODES,
              first_cell_m: float = FIRST_CELL_M) -> FVMesh:
    """Geometrically graded slab mesh over 0 <= x <= L_x, finest at the face (docs/model.md section
    7.1).

    Parameters
    ----------
    props : HotspotProperties
    n_nodes : int
        Number of nodes.
    first_cell_m : float
        Size of the first cell [m].

    Returns
    -------
    FVMesh
    """
    return FVMesh.slab(graded_nodes(props.L_x, n_nodes, first_cell_m))


def _layer_weights(mesh: FVMesh, depth: float) -> np.ndarray:
    """Share of a uniform deposit over 0 <= x <= depth falling into each control volume."""
    overlap = np.clip(np.minimum(mesh.faces[1:], depth) - mesh.faces[:-1], 0.0, None)
    return overlap / overlap.sum()


def slab_source(props: HotspotProperties, mesh: FVMesh, forcing: PiecewiseForcing, face: int,
                layer_depth: float | None = None) -> Source:
    """The slab's Source: face heat of kind ``face`` (CRACK, CRACK_MELT, WALL) from the forcing
    channels (crack: face stress [Pa], face flux [W/m^2], bulk heating [K/s]; wall: |stress|
    [Pa], sliding speed [m/s], bulk heating [K/s]); with ``layer_depth``
    [m] the melt-viscosity variant that moves the face heat into the layer once melted."""
    layer = np.zeros(mesh.n) if layer_depth is None else _layer_weights(mesh, layer_depth)
    return forcing_source(SURFACE, mesh, props, forcing, face=face, eta_melt=props.eta_melt,
                          l_melt=props.l_melt, share=props.wall_share, layer=layer)


def _solve_slab(kind: str, props: HotspotProperties, forcing: PiecewiseForcing, face: int,
                layer_depth: float | None, *, n_nodes: int, first_cell_m: float, rtol: float,
                atol_T: float, atol_y: float, integrator: str, explicit_dt: float | None,
                stop_at_runaway: bool, melt_width_K: float, max_num_steps: int,
                state0: np.ndarray | None, t_out: np.ndarray | None) -> HotspotResult:
    mesh = slab_mesh(props, n_nodes, first_cell_m)
    source = slab_source(props, mesh, forcing, face, layer_depth)
    system = HeatSystem(props, mesh, source, melt_width=melt_width_K)
    start = restart_state(system, state0)

    def switch_to_layer() -> None:
        source.layer_on[0] = 1

    if layer_depth is not None and start[0] >= props.T_m + props.latent_K:
        switch_to_layer()
    action = switch_to_layer if layer_depth is not None else None
    events = standard_events(props, stop_at_runaway=stop_at_runaway, on_melt_complete=action)
    return run_system(kind, props, system, start, forcing.t if t_out is None else t_out,
                      np.zeros_like, events=events, integrator=integrator, rtol=rtol,
                      atol_T=atol_T, atol_y=atol_y, max_num_steps=max_num_steps,
                      explicit_dt=explicit_dt)


def solve_crack_hotspot(props: HotspotProperties, t: np.ndarray, face_shear_Pa: np.ndarray,
                        face_flux_W_m2: np.ndarray | Integral,
                        bulk_heating_K_s: np.ndarray | Integral, *,
                        n_nodes: int = N_NODES, first_cell_m: float = FIRST_CELL_M,
                        rtol: float = 1e-5, atol_T: float = 1e-3, atol_y: float = 1e-9,
                        integrator: str = "band", explicit_dt: float | None = None,
                        stop_at_runaway: bool = True, melt_width_K: float = MELT_WIDTH_K,
                        max_num_steps: int = 200_000, state0: np.ndarray | None = None,
                        t_out: np.ndarray | None = None) -> HotspotResult:
    """Shear-crack friction hot spot on one crack face (docs/model.md section 7.1).

    Parameters
    ----------
    props : HotspotProperties
    t : ndarray
        Time grid of the forcing and of the output [s], strictly increasing.
    face_shear_Pa : ndarray
        Friction stress on the crack faces mu |sigma_n| [Pa], >= 0 (the friction in force times
        the contact pressure on the dominant plane); used by the melt-viscosity variant alone.
    face_flux_W_m2 : ndarray or Integral
        Friction heat flux into one face [W/m^2], >= 0, or the samples of its integral, the
        face heat [J/m^2] (``pbxmat.hotspot.forcing.Integral``).
    bulk_heating_K_s : ndarray or Integral
        Bulk mechanical heating (dT_b/dt)_mech [K/s] (section 8), any sign, or the samples of
        its integral [K].
    n_nodes, first_cell_m : int, float
        Slab mesh: node count and first-cell size [m].
    rtol, atol_T, atol_y : float
        CVODE tolerances (relative; absolute for the enthalpy [K] and the reaction progress).
    integrator : {"band", "dense", "explicit"}
        CVODE BDF with banded or dense Jacobian, or the fixed-step RK4 reference.
    explicit_dt : float, optional
        RK4 step [s] (default 0.9 of the stability limit).
    stop_at_runaway : bool
        Stop at the first time the hottest node reaches T_runaway.
    melt_width_K : float
        Smoothing width of the melting kink [K].
    max_num_steps : int
        CVODE step limit.
    state0 : ndarray, optional
        Restart from this full state (a row of ``HotspotResult.states`` of the same mesh) at
        ``t[0]``; default: every node at T0, y = 0.
    t_out : ndarray, optional
        Output times [s] inside the forcing grid, from ``t[0]`` (default: ``t``).

    Returns
    -------
    HotspotResult
        ``kind = "crack"``; ``T_crack`` is T(0, t); heats per unit face area [J/m^2].
    """
    forcing = PiecewiseForcing(t, {"face_shear_Pa": face_shear_Pa,
                                   "face_flux_W_m2": face_flux_W_m2,
                                   "bulk_heating_K_s": bulk_heating_K_s},
                               signed=("bulk_heating_K_s",))
    melt = props.eta_melt > 0.0
    return _solve_slab("crack", props, forcing, CRACK_MELT if melt else CRACK,
                       0.5 * props.l_melt if melt else None, n_nodes=n_nodes,
                       first_cell_m=first_cell_m, rtol=rtol, atol_T=atol_T, atol_y=atol_y,
                       integrator=integrator, explicit_dt=explicit_dt,
                       stop_at_runaway=stop_at_runaway, melt_width_K=melt_width_K,
                       max_num_steps=max_num_steps, state0=state0, t_out=t_out)


def solve_wall_hotspot(props: HotspotProperties, t: np.ndarray, wall_shear_abs_Pa: np.ndarray,
                       sliding_speed_m_s: np.ndarray, bulk_heating_K_s: np.ndarray | Integral,
                       *,
                       n_nodes: int = N_NODES, first_cell_m: float = FIRST_CELL_M,
                       rtol: float = 1e-5, atol_T: float = 1e-3, atol_y: float = 1e-9,
                       integrator: str = "band", explicit_dt: float | None = None,
                       stop_at_runaway: bool = True, melt_width_K: float = MELT_WIDTH_K,
                       max_num_steps: int = 200_000, state0: np.ndarray | None = None,
                       t_out: np.ndarray | None = None) -> HotspotResult:
    """Sleeve-wall friction hot spot of a boundary point (docs/model.md section 7.3).

    Same slab solver as the crack; face heat phi_w |tau_wall| |v_z| into the PBX with
    phi_w = e_pbx / (e_pbx + e_steel) (``props.wall_share``).

    Parameters
    ----------
    props : HotspotProperties
    t : ndarray
        Time grid [s].
    wall_shear_abs_Pa : ndarray
        |tau_wall| (as capped in docs/model.md section 9) [Pa], >= 0.
    sliding_speed_m_s : ndarray
        |v_z| of the tablet side along the sleeve [m/s], >= 0.
    bulk_heating_K_s : ndarray or Integral
        Bulk mechanical heating (dT_b/dt)_mech [K/s], any sign, or the samples of its integral.
    n_nodes, first_cell_m, rtol, atol_T, atol_y, integrator, explicit_dt, stop_at_runaway, \
melt_width_K, max_num_steps, state0, t_out
        As for :func:`solve_crack_hotspot`.

    Returns
    -------
    HotspotResult
        ``kind = "wall"``; ``T_wall`` is the PBX face temperature; heats in [J/m^2].
    """
    forcing = PiecewiseForcing(t, {"wall_shear_abs_Pa": wall_shear_abs_Pa,
                                   "sliding_speed_m_s": sliding_speed_m_s,
                                   "bulk_heating_K_s": bulk_heating_K_s},
                               signed=("bulk_heating_K_s",))
    return _solve_slab("wall", props, forcing, WALL, None, n_nodes=n_nodes,
                       first_cell_m=first_cell_m, rtol=rtol, atol_T=atol_T, atol_y=atol_y,
                       integrator=integrator, explicit_dt=explicit_dt,
                       stop_at_runaway=stop_at_runaway, melt_width_K=melt_width_K,
                       max_num_steps=max_num_steps, state0=state0, t_out=t_out)
