"""Monitored points A-G of the drop-weight test and their loading histories (docs/model.md section
9).

L1 (axis, r = 0): A top, B mid-height, C bottom.  L2 (outer boundary, r = R_tab): E top,
F mid-height, G bottom.  L3 (top face): A, D (r = R_tab / 2), E.  Each point gets its cell's
axial strain, the sleeve pressure and the friction shear at its radius:
A, B, C none; D tau_face(R_tab/2); E, G max(tau_face(R_tab), |tau_wall|); F |tau_wall|; and,
for E, F, G, the side's axial sliding speed |v_z| for the sleeve-wall hot spot (docs/model.md
section 7.3).
The single-element driver (``pbxmat.point.driver.run_point``) integrates the full model with hot
spots at each point under that mixed control.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from pbxmat.dropweight.apparatus import Apparatus
from pbxmat.dropweight.friction import tau_face
from pbxmat.hotspot.forcing import Integral
from pbxmat.hotspot.properties import HotspotProperties
from pbxmat.hotspot.slab import solve_crack_hotspot
from pbxmat.material.tensors import COMPONENTS
from pbxmat.parameters import Parameters
from pbxmat.point.driver import PointResult, run_points
from pbxmat.point.loading import LoadingPath

if TYPE_CHECKING:
    from pbxmat.dropweight.column import ColumnResult
    from pbxmat.dropweight.result import DropWeightResult

Array = NDArray[np.float64]


#: sampling of the point loading paths and of the driver output [s]: at A and 4.5 m/s the peak
#: pressure is 726.105 MPa at 0.25 us and at 1 us, 726.055 MPa at 2 us; 1 us costs half of 0.25 us
POINT_INTERVAL = 1.0e-6

#: CVODE relative tolerance of the point integrations: at 4.5 m/s (20 cells, 300 us) 1e-4 against
#: 1e-6 moves the peaks of pressure by < 2e-5, of von Mises by < 3e-5 and of the hot-spot
#: temperatures by < 8e-4 (0.3 K) and the final damage by < 2e-4 where it is large (E, F, G),
#: < 4e-5 absolute where it is small (D), for 0.28 of the right-hand sides (slow test
#: ``test_point_tolerance_is_converged``).  These bounds hold at 4.5 m/s; near a threshold
#: velocity CVODE amplifies round-off and they do not (at 6.52 m/s on the starting set 1e-4
#: moves T_crack by 5.3e-3 and the final damage by 2.4e-2, docs/same_answers.md)
POINT_RTOL = 1.0e-4


@dataclass(frozen=True)
class PointSpec:
    """Where a monitored point sits and which shear it gets.

    Attributes
    ----------
    depth : float
        Depth below the tablet's top face as a fraction of H_tab [-].
    radius : float
        Radius as a fraction of R_tab [-].
    shear : str
        "none", "face" (tau_face at the radius), "wall" (|tau_wall|) or "face_or_wall"
        (the larger of tau_face(R_tab) and |tau_wall|).
    """

    depth: float
    radius: float
    shear: str

    @property
    def on_wall(self) -> bool:
        """True on the outer boundary (E, F, G): the point has a sleeve-wall hot spot."""
        return self.shear in ("wall", "face_or_wall")


POINTS: dict[str, PointSpec] = {
    "A": PointSpec(0.0, 0.0, "none"),
    "B": PointSpec(0.5, 0.0, "none"),
    "C": PointSpec(1.0, 0.0, "none"),
    "D": PointSpec(0.0, 0.5, "face"),
    "E": PointSpec(0.0, 1.0, "face_or_wall"),
    "F": PointSpec(0.5, 1.0, "wall"),
    "G": PointSpec(1.0, 1.0, "face_or_wall"),
}
LINES = {"L1": ("A", "B", "C"), "L2": ("E", "F", "G"), "L3": ("A", "D", "E")}


@dataclass
class PointHistory:
    """Loading history of one monitored point (SI; time [s]).

    Attributes
    ----------
    name : str
    time : (nt,) [s]
    eps_zz : (nt,) axial strain of the point's cell [-] (compression negative)
    p_w : (nt,) sleeve contact pressure [Pa]
    tau : (nt,) imposed shear stress magnitude [Pa] (zero on the axis)
    tau_wall : (nt,) |tau_wall| at the point's depth [Pa] (zero off the wall)
    v_z : (nt,) |axial sliding speed| of the side at the point's depth [m/s] (zero off the wall)
    pressure, sigma_zz, von_mises : (nt,) the model's values there [Pa]
    strain, stress : (nt, 6) the full strain [-] and stress [Pa] there (Voigt, tensor shear),
        given by a model that resolves them (the r-z model); the driver then imposes the whole
        strain.  None for the column, whose points are driven under its mixed control.
    """

    name: str
    spec: PointSpec
    time: Array
    eps_zz: Array
    p_w: Array
    tau: Array
    tau_wall: Array
    v_z: Array
    pressure: Array
    sigma_zz: Array
    von_mises: Array
    strain: Array | None = None
    stress: Array | None = None


def interpolation_weights(z: float, grid: Array) -> tuple[int, int, float]:
    """Linear interpolation at z on a grid, clamped to the end values: (i, j, weight of j)."""
    if z <= grid[0]:
        return 0, 0, 0.0
    if z >= grid[-1]:
        n = grid.size - 1
        return n, n, 0.0
    j = int(np.searchsorted(grid, z))
    i = j - 1
    return i, j, float((z - grid[i]) / (grid[j] - grid[i]))


def node_values(values: Array, where: tuple[int, int, float]) -> Array:
    """Values (nt, n) interpolated with the weights of :func:`interpolation_weights`."""
    i, j, wj = where
    return (1.0 - wj) * values[:, i] + wj * values[:, j]


def extract_point_histories(result: DropWeightResult,
                            params: Parameters) -> dict[str, PointHistory]:
    """The histories of points A-G of a drop-weight run (docs/model.md section 9): each model's
    ``point_history``."""
    return {name: result.point_history(name, spec, params) for name, spec in POINTS.items()}


def column_point_history(column: ColumnResult, name: str, spec: PointSpec,
                         params: Parameters) -> PointHistory:
    """The history of one point from a column run (docs/model.md section 9).

    Cell fields are interpolated linearly between cell centres at the point's depth (clamped to
    the end cells, so A and C take the top and bottom cell); node fields (sliding speed, wall
    shear) between nodes, which lie exactly at the top, the mid-height (even cell count) and the
    bottom.  tau_face at a face uses that face's end cell.
    """
    app = column.apparatus
    fr = params.friction
    cells, nodes = column.cells, column.nodes
    faces = {0.0: 0, 1.0: column.z0_cells.size - 1}
    z = spec.depth * app.H_tab
    wc = interpolation_weights(z, column.z0_cells)
    wn = interpolation_weights(z, column.z0_nodes)
    zero = np.zeros(column.time.size)
    tau_w = np.abs(node_values(nodes["tau_wall"], wn)) if spec.on_wall else zero
    v_z = np.abs(node_values(nodes["v"], wn)) if spec.on_wall else zero
    if spec.shear == "none":
        tau = zero
    elif spec.shear == "wall":
        tau = tau_w
    else:
        cell = faces[spec.depth]
        face = tau_face(cells["sigma_zz"][:, cell], spec.radius * app.R_tab, app.R_tab,
                        cells["Y_M"][:, cell], cells["pressure"][:, cell],
                        params.plasticity.alpha_p, fr.mu_face, fr.m_f)
        tau = face if spec.shear == "face" else np.maximum(face, tau_w)
    return PointHistory(
        name=name, spec=spec, time=column.time, eps_zz=node_values(cells["eps_zz"], wc),
        p_w=node_values(cells["p_w"], wc), tau=tau, tau_wall=tau_w, v_z=v_z,
        pressure=node_values(cells["pressure"], wc), sigma_zz=node_values(cells["sigma_zz"], wc),
        von_mises=node_values(cells["von_mises"], wc))


def point_input_table(histories: dict[str, PointHistory]) -> pd.DataFrame:
    """Tidy table of the point loading histories (point_inputs.csv)."""
    frames = []
    for name, h in histories.items():
        frames.append(pd.DataFrame({
            "time [s]": h.time, "point": name, "eps_zz [-]": h.eps_zz, "p_w [Pa]": h.p_w,
            "tau [Pa]": h.tau, "tau_wall [Pa]": h.tau_wall, "v_z [m/s]": h.v_z,
            "column_pressure [Pa]": h.pressure, "column_sigma_zz [Pa]": h.sigma_zz,
            "column_von_mises [Pa]": h.von_mises}))
        if h.strain is not None:
            for k, c in enumerate(COMPONENTS):
                frames[-1][f"strain_{c} [-]"] = h.strain[:, k]
            for k, c in enumerate(COMPONENTS):
                frames[-1][f"stress_{c} [Pa]"] = h.stress[:, k]
    return pd.concat(frames, ignore_index=True)


def loading_path(history: PointHistory, interval: float = POINT_INTERVAL) -> LoadingPath:
    """The driver's LoadingPath of one point (docs/model.md sections 9, 9.1).

    A point with its full strain history (the r-z model) has every component's strain imposed.
    A column point has eps_zz imposed, sigma_rr = sigma_tt = -p_w, and for the off-axis points
    the shear tau as a ``traction``: sigma_rz = (1 - d_cr) tau, what the point's crack-degraded
    boundary layer transmits (docs/dropweight.md; the shear's sign is immaterial to the
    isotropic point).  The history is sampled every ``interval`` [s] and interpolated smoothly
    (PCHIP) by the driver.
    """
    keep = _every(history.time, interval)
    if history.strain is not None:
        return LoadingPath(time=history.time[keep],
                           controls={c: ("strain", history.strain[keep, k])
                                     for k, c in enumerate(COMPONENTS)}, smooth=True)
    controls = {"zz": ("strain", history.eps_zz[keep]), "xx": ("stress", -history.p_w[keep]),
                "yy": ("stress", -history.p_w[keep])}
    if history.spec.shear != "none":
        controls["xz"] = ("traction", history.tau[keep])
    return LoadingPath(time=history.time[keep], controls=controls, smooth=True)


def _every(time: Array, interval: float) -> Array:
    """Indices of the first samples at or after each multiple of interval (and the last)."""
    marks = np.arange(0.0, time[-1], interval)
    idx = np.searchsorted(time, marks - 1e-15)
    return np.unique(np.append(idx[idx < time.size], time.size - 1))


def integrate_points(params: Parameters, histories: dict[str, PointHistory],
                     names: tuple[str, ...] | None = None, interval: float = POINT_INTERVAL,
                     rtol: float = POINT_RTOL, **driver_options: Any) -> dict[str, PointResult]:
    """Run the single-element driver with its hot spots at the points (docs/model.md sections 9, 7).

    Parameters
    ----------
    params : Parameters
    histories : dict of PointHistory
        From ``extract_point_histories``.
    names : tuple of str, optional
        The points to integrate (default all).
    interval : float
        Sampling interval of the loading paths and of the driver's output [s].
    rtol : float
        CVODE relative tolerance of the point integrations (``POINT_RTOL``).
    **driver_options
        Passed to ``pbxmat.point.driver.run_points`` (e.g. ``method``, ``reactive``).

    Returns
    -------
    dict
        Point name -> ``pbxmat.point.driver.PointResult``.  The points are integrated together as
        one block-diagonal system (one vectorised right-hand side for all of them); E, F, G get the
        sleeve-wall hot-spot input (|tau_wall|, |v_z|).
    """
    names = names or tuple(histories)
    keep = _every(histories[names[0]].time, interval)
    paths, walls = {}, {}
    for name in names:
        h = histories[name]
        paths[name] = loading_path(h, interval)
        if h.spec.on_wall:
            walls[name] = (h.time[keep], h.tau_wall[keep], h.v_z[keep])
    t_out = paths[names[0]].time
    return run_points(params, paths, t_out=t_out, rtol=rtol, hotspots=True, walls=walls,
                      **driver_options)


#: the compression ramp of :func:`compile_points`, of the size of the first 10 us of an 8 m/s
#: impact on the shipped set: duration [s], samples, and the final axial strain [-], sleeve
#: pressure, axial stress, wall shear [Pa] and side sliding speed [m/s]
_RAMP_S, _RAMP_SAMPLES = 10e-6, 39
_RAMP_EPS_ZZ, _RAMP_P_W, _RAMP_SIGMA_ZZ, _RAMP_TAU_WALL, _RAMP_V_Z = -0.015, 7e7, -1e8, 2e7, 15.0


def _ramp_histories(params: Parameters) -> dict[str, PointHistory]:
    """Histories of points A-G along the compression ramp above: the face shear from the face
    friction law (``tau_face``, uncapped) at the ramp's axial stress, as the column's
    extraction gives it, and the pressure and von Mises columns, which the driver does not
    read, equal to the sleeve pressure."""
    R_tab = Apparatus.from_params(params).R_tab
    fr = params.friction
    time = np.linspace(0.0, _RAMP_S, _RAMP_SAMPLES)
    ramp = time / _RAMP_S
    zero = np.zeros_like(time)
    histories = {}
    for name, spec in POINTS.items():
        tau_w = _RAMP_TAU_WALL * ramp if spec.on_wall else zero
        v_z = _RAMP_V_Z * ramp if spec.on_wall else zero
        if spec.shear in ("none", "wall"):
            tau = zero if spec.shear == "none" else tau_w
        else:
            face = tau_face(_RAMP_SIGMA_ZZ * ramp, spec.radius * R_tab, R_tab,
                            np.full_like(time, np.inf), _RAMP_P_W * ramp,
                            params.plasticity.alpha_p, fr.mu_face, fr.m_f)
            tau = face if spec.shear == "face" else np.maximum(face, tau_w)
        histories[name] = PointHistory(
            name=name, spec=spec, time=time, eps_zz=_RAMP_EPS_ZZ * ramp, p_w=_RAMP_P_W * ramp,
            tau=tau, tau_wall=tau_w, v_z=v_z, pressure=_RAMP_P_W * ramp,
            sigma_zz=_RAMP_SIGMA_ZZ * ramp, von_mises=_RAMP_P_W * ramp)
    return histories


def compile_points(params: Parameters) -> None:
    """Compile (or load from the kernel cache) the kernels of the points' histories and
    integration (the face friction law, the driver's right-hand side and Jacobian, its
    outputs, the hot spots) for the types a drop-weight evaluation calls them with, by
    integrating points A-G along a compression ramp (results discarded); needs no drop-weight
    run (``pbxmat.dropweight.warm_up``)."""
    integrate_points(params, _ramp_histories(params), burn=False)


def compile_hot_spots(params: Parameters) -> None:
    """Compile (or load from the kernel cache) the hot spots' kernels (their right-hand side
    and events, of the same types for the crack, void and wall sites) by a crack hot spot of
    the shipped mesh heated by 1 kJ/m^2 over 1 us (result discarded).  It calls no material
    kernel, so a compiling process can start with it (``pbxmat.dropweight.warm_up``)."""
    t = np.linspace(0.0, 1e-6, 5)
    solve_crack_hotspot(HotspotProperties.from_parameters(params), t, np.zeros_like(t),
                        Integral(1e3 * t / t[-1]), Integral(np.zeros_like(t)))
