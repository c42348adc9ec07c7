"""Result of a hot-spot solve: histories, events, heat balance and node states (docs/model.md
section 7)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pbxmat.hotspot.conduction import HeatSystem, Trajectory
from pbxmat.hotspot.kinetics import melt_fraction
from pbxmat.hotspot.mesh import FVMesh
from pbxmat.hotspot.properties import HotspotProperties


@dataclass(frozen=True)
class HotspotResult:
    """Histories of one hot spot at the output times (docs/model.md section 7).

    Attributes
    ----------
    kind : str
        ``"crack"``, ``"void"``, ``"wall"`` or ``"relax"`` (a source-free restart).
    t : ndarray
        Output times [s]; ends at the runaway time when the solve stopped there.
    T_hotspot : ndarray
        Temperature of the hot-spot face node (crack face, void surface, wall) [K].
    melt_fraction : ndarray
        Melt fraction of the face node [-].
    T_max : ndarray
        Hottest node temperature [K].
    T_far : ndarray
        Temperature of the far node (slab depth L_x or void-cell boundary) [K].
    hotspot_reaction : ndarray
        Reaction progress y of the hottest node [-].
    melt_onset_s, melt_complete_s, runaway_s : float or None
        First time the face enthalpy reaches the solidus / liquidus enthalpy, first time the
        hottest node reaches T_runaway [s]; None if it did not happen.
    heat_in, heat_stored, heat_released : ndarray
        Heat delivered by the sources, heat stored (rho c_v (u - u(0)) integrated) and reaction
        heat released, since the start [J/m^2 for slabs (per face), J per void cell].
    T_peak, t_peak : float
        The hottest the face node got [K] and when [s], over the integrator's own steps and the
        outputs (a peak between two outputs included).
    nfev, njev : int
        Right-hand-side calls counted by CVODE (4 per RK4 step) and Jacobian evaluations.
    steps : int or None
        Internal steps of the integrator.
    rhs_calls : int
        All right-hand-side calls, including those of the finite-difference Jacobians.
    states : ndarray
        Full node states at the output times, shape (len(t), 2 N + 1): interleaved (u [K], y)
        per node, then E_in (for a restart).
    node_T : ndarray
        Node temperatures at the output times, shape (len(t), N) [K].
    r_in3 : ndarray
        Inner radius cubed at the output times [m^3] (void cell; zeros for slabs).
    mesh : FVMesh
        The mesh of the states.
    """

    kind: str
    t: np.ndarray
    T_hotspot: np.ndarray
    melt_fraction: np.ndarray
    T_max: np.ndarray
    T_far: np.ndarray
    hotspot_reaction: np.ndarray
    melt_onset_s: float | None
    melt_complete_s: float | None
    runaway_s: float | None
    T_peak: float
    t_peak: float
    heat_in: np.ndarray
    heat_stored: np.ndarray
    heat_released: np.ndarray
    nfev: int
    njev: int
    steps: int | None
    rhs_calls: int
    states: np.ndarray
    node_T: np.ndarray
    r_in3: np.ndarray
    mesh: FVMesh

    @property
    def T_crack(self) -> np.ndarray:
        """Crack-face temperature T(0, t) [K] (docs/model.md section 7.1)."""
        return self._named("crack")

    @property
    def T_void(self) -> np.ndarray:
        """Void-surface temperature T(r_void, t) [K] (docs/model.md section 7.2)."""
        return self._named("void")

    @property
    def T_wall(self) -> np.ndarray:
        """Sleeve-wall face temperature [K] (docs/model.md section 7.3)."""
        return self._named("wall")

    def _named(self, kind: str) -> np.ndarray:
        if self.kind != kind:
            raise AttributeError(f"a {self.kind} hot-spot result has no T_{kind}")
        return self.T_hotspot

    def positions(self, index: int) -> np.ndarray:
        """Node positions at output ``index``: x [m] (slab) or radius r [m] (sphere)."""
        if self.mesh.geometry == "slab":
            return self.mesh.nodes
        return self.mesh.node_radii(float(self.r_in3[index]))

    @property
    def ran_away(self) -> bool:
        """True when the hottest node reached T_runaway."""
        return self.runaway_s is not None


def build_result(kind: str, props: HotspotProperties, system: HeatSystem, traj: Trajectory,
                 r_in3: np.ndarray) -> HotspotResult:
    """Assemble a :class:`HotspotResult` from an integrator trajectory.

    Parameters
    ----------
    kind : str
        Sub-model name.
    props : HotspotProperties
    system : HeatSystem
        The semi-discrete system that was integrated.
    traj : Trajectory
        Its output.
    r_in3 : ndarray
        Inner radius cubed at the trajectory times [m^3] (zeros for slabs).

    Returns
    -------
    HotspotResult
    """
    u, y = system.split(traj.states)
    T = system.temperature(u)
    hottest = np.argmax(T, axis=1)
    rows = np.arange(T.shape[0])
    cap, rq = system.heat_capacity, system.reaction_heat
    return HotspotResult(
        kind=kind, t=traj.t, T_hotspot=T[:, 0],
        melt_fraction=melt_fraction(props, u[:, 0], system.melt_width),
        T_max=T[rows, hottest], T_far=T[:, -1], hotspot_reaction=y[rows, hottest],
        melt_onset_s=traj.event_times.get("melt_onset"),
        melt_complete_s=traj.event_times.get("melt_complete"),
        runaway_s=traj.event_times.get("runaway"),
        T_peak=float(traj.peak_face_T), t_peak=float(traj.peak_face_t),
        heat_in=traj.states[:, -1] - traj.states[0, -1],
        heat_stored=(u - u[0]) @ cap, heat_released=(y - y[0]) @ rq,
        nfev=traj.nfev, njev=traj.njev, steps=traj.steps, rhs_calls=traj.rhs_calls,
        states=traj.states, node_T=T,
        r_in3=np.asarray(r_in3, dtype=float), mesh=system.mesh,
    )
