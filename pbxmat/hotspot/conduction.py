"""Method of lines for the hot-spot heat equations and its integrators (docs/model.md section 7.4).

The semi-discrete system on a :class:`~pbxmat.hotspot.mesh.FVMesh` with N nodes has the state

    [u_0, y_0, u_1, y_1, ..., u_{N-1}, y_{N-1}, E_in]

(u the enthalpy temperature-equivalent [K], y the reaction progress [-], interleaved per node so
the Jacobian is banded with lower and upper bandwidth 2; E_in the heat delivered by the sources,
which depends on no state and so adds an empty Jacobian row).  Per control volume V_i:

    rho c_v V_i du_i/dt = sum of conductive fluxes + rho Q_r V_i dy_i/dt + P_i(t)
    dy_i/dt             = Z (1 - y_i) exp(-T_a / T(u_i))
    dE_in/dt            = sum_i P_i(t)

with P_i the source power into volume i (surface flux, volumetric work, bulk baseline).  Being a
linear invariant of the system, the energy balance sum rho c_v V (u - u(0)) = E_in + sum rho Q_r
V (y - y(0)) holds for the discrete solution to the tolerance of the nonlinear solver.

Two integrators: CVODE BDF (banded or dense direct linear solver, per-variable tolerances,
root-finding events) and a fixed-step explicit RK4 reference for benchmarks.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import sksundae as sun
from numba import njit

from pbxmat.array_copy import copy_vector
from pbxmat.errors import InputError, SolverError
from pbxmat.hotspot.forcing import PiecewiseForcing
from pbxmat.hotspot.kinetics import MELT_WIDTH_K, enthalpy, temperature, temperature_of
from pbxmat.hotspot.mesh import FVMesh
from pbxmat.hotspot.properties import HotspotProperties
from pbxmat.kernel_cache import cvode_state, internal, specialised
from pbxmat.material.thermal import arrhenius_rate
from pbxmat.stalled_step import StalledStep
from pbxmat.step_interpolation import between_steps
from pbxmat.sundials_output import counted

BANDWIDTH = 2
"""Lower and upper Jacobian bandwidth of the interleaved state."""

#: geometries of HeatKernel, kinds of Source and of the face heat, kinds of Event
SLAB, SPHERE = 0, 1
NO_SOURCE, SURFACE, VOID = 0, 1, 2
CRACK, CRACK_MELT, WALL = 0, 1, 2
FACE_ENTHALPY, HOTTEST, QUENCH = 0, 1, 2


class HeatKernel(NamedTuple):
    """The constants of the semi-discrete equations on one mesh (compiled kernels).

    geometry SLAB or SPHERE; heat_capacity rho c_v V_i and reaction_heat rho Q_r V_i per control
    volume; conductance the slab's node-to-node conductances (empty for a sphere, whose depend
    on the inner radius); nodes and faces the sphere's volume coordinates [m^3]; k [W/(m K)];
    T_m [K], latent_K [K] and melt_width [K] of the enthalpy relation; Z [1/s], T_a [K];
    depletion (the (1 - y) factor) and fixed_last (a Dirichlet last node).
    """

    geometry: int
    heat_capacity: np.ndarray
    reaction_heat: np.ndarray
    conductance: np.ndarray
    nodes: np.ndarray
    faces: np.ndarray
    k: float
    T_m: float
    latent_K: float
    melt_width: float
    Z: float
    T_a: float
    depletion: bool
    fixed_last: bool


class Source(NamedTuple):
    """The power delivered into the control volumes (docs/model.md sections 7.1-7.3), compiled.

    kind NO_SOURCE (r_in3 fixed), SURFACE (a slab's face heat and bulk heating) or VOID (the
    collapsing void shell); the forcing channels on the grid t (values (nt, nch), slopes and
    curvatures (nt - 1, nch): values[i] + slopes[i] tau + curvatures[i] tau^2 in interval i; the
    last channel is the bulk heating rate [K/s]); face CRACK (channels: the face friction stress
    tau_f and the face flux q), CRACK_MELT (the melt-viscosity variant at the sliding speed
    v = 2 q / tau_f, deposited over a layer once ``layer_on[0]``), WALL (q = share |tau| |v|);
    bulk rho c_v V_i; layer weights; void: x_b [m^3], f_min [-], chi [-], eta_void [Pa s] and
    the volume share of each control volume.
    """

    kind: int
    r_in3: float
    t: np.ndarray
    values: np.ndarray
    slopes: np.ndarray
    curvatures: np.ndarray
    face: int
    eta_melt: float
    l_melt: float
    share: float
    bulk: np.ndarray
    layer: np.ndarray
    layer_on: np.ndarray
    x_b: float
    f_min: float
    chi: float
    eta_void: float
    vol_share: np.ndarray


@dataclass(frozen=True)
class Event:
    """A root-finding event of the hot-spot state (compiled with the system's events).

    Attributes
    ----------
    name : str
        Event name (``melt_onset``, ``runaway`` ...).
    kind : int
        FACE_ENTHALPY (g = u_0 - level: the face node's enthalpy), HOTTEST (g = T_max - level)
        or QUENCH (g = ln(the adiabatic time bound from T_max to ``level``) - ln(horizon - t):
        the restart can no longer run away within its horizon, ``pbxmat.hotspot.critical``).
    level : float
        The event's level [K].
    direction : int
        +1 rising, -1 falling, 0 both.
    terminal : bool
        Stop the integration at the first root.
    action : callable or None
        Called once at the first root (e.g. switches a source mode); the integrator restarts.
    horizon : float
        QUENCH only: the restart's horizon [s].
    """

    name: str
    kind: int
    level: float
    direction: int = 1
    terminal: bool = False
    action: Callable[[], None] | None = None
    horizon: float = 0.0


@dataclass
class Trajectory:
    """Raw integrator output: state at the output times (and at a terminal event); ``steps``
    counts the integrator's own steps; ``peak_face_T`` [K] and ``peak_face_t`` [s] the hottest
    face node over those steps and the outputs (a peak between two outputs included);
    ``sundials_warnings`` the warnings CVODE printed (kept off stdout, pbxmat.sundials_output)."""

    t: np.ndarray
    states: np.ndarray
    peak_face_T: float = -math.inf
    peak_face_t: float = math.nan
    event_times: dict[str, float] = field(default_factory=dict)
    stopped_by: str | None = None
    nfev: int = 0
    njev: int = 0
    steps: int | None = 0
    rhs_calls: int = 0
    sundials_warnings: int = 0


# -- compiled kernels --------------------------------------------------------------------------
@internal
def forcing_at(src: Source, time: float, out: np.ndarray) -> None:
    """The forcing channels at ``time`` [s]: the interval's quadratic, held outside the grid."""
    t = src.t
    n = t.size
    if time <= t[0]:
        copy_vector(out, src.values[0])
        return
    if time >= t[n - 1]:
        copy_vector(out, src.values[n - 1])
        return
    i = np.searchsorted(t, time, side="right") - 1
    tau = time - t[i]
    for c in range(out.size):
        out[c] = src.values[i, c] + tau * (src.slopes[i, c] + tau * src.curvatures[i, c])


@njit(cache=True)
def face_radii(hk: HeatKernel, r_in3: float, out: np.ndarray) -> None:
    """Current radii [m] of the sphere's control-volume faces for the inner radius cubed."""
    for i in range(hk.faces.size):
        out[i] = np.cbrt(hk.faces[i] + r_in3)


@njit(cache=True)
def source_power(src: Source, hk: HeatKernel, time: float, power: np.ndarray) -> float:
    """Power into each control volume at ``time`` [W/m^2 slab, W sphere]; returns the inner
    radius cubed [m^3] (zero for a slab)."""
    n = power.size
    if src.kind == NO_SOURCE:
        power[:] = 0.0
        return src.r_in3
    f = np.empty(src.values.shape[1])
    forcing_at(src, time, f)
    tb_dot = f[f.size - 1]
    for i in range(n):
        power[i] = src.bulk[i] * tb_dot
    if src.kind == SURFACE:
        if src.face == WALL:
            q = src.share * f[0] * f[1]
        elif src.face == CRACK_MELT:
            v = 2.0 * f[1] / f[0] if f[0] > 0.0 else 0.0
            q = max(f[0], src.eta_melt * v / src.l_melt) * v * 0.5
        else:
            q = f[1]
        if src.layer_on[0]:
            for i in range(n):
                power[i] += q * src.layer[i]
        else:
            power[0] += q
        return 0.0
    # the void shell (docs/model.md section 7.2): f_c, df_c/dt, Y_M, bulk heating
    fc = max(f[0], src.f_min)
    r_in3 = fc * src.x_b / (1.0 - fc)
    fdot = f[1]
    if f[0] <= src.f_min or fdot == 0.0:
        return r_in3
    a = src.x_b * abs(fdot) / (3.0 * (1.0 - f[0]) ** 2)
    rf = np.empty(hk.faces.size)
    face_radii(hk, r_in3, rf)
    Y = f[2]
    plastic = 8.0 * math.pi * src.chi * Y * a
    total = plastic * math.log(rf[n] / rf[0])
    for i in range(n):
        work = plastic * math.log(rf[i + 1] / rf[i])
        if src.eta_void > 0.0:
            work += 16.0 * math.pi * src.chi * src.eta_void * a * a * (
                rf[i] ** -3 - rf[i + 1] ** -3)
        power[i] += work - total * src.vol_share[i]
    return r_in3


@njit(cache=True)
def heat_rhs(time: float, state: np.ndarray, out: np.ndarray, hk: HeatKernel,
             src: Source) -> None:
    """d(state)/dt of the semi-discrete system (the module docstring) into ``out``."""
    n = hk.heat_capacity.size
    T = np.empty(n)
    for i in range(n):
        T[i] = temperature_of(state[2 * i], hk.T_m, hk.latent_K, hk.melt_width)
    power = np.empty(n)
    r_in3 = source_power(src, hk, time, power)
    g = np.empty(n - 1)
    if hk.geometry == SLAB:
        copy_vector(g, hk.conductance)
    else:
        rf = np.empty(n + 1)
        face_radii(hk, r_in3, rf)
        r_b = np.cbrt(hk.nodes[0] + r_in3)
        for i in range(n - 1):
            r_a = r_b  # node i's radius, the last pair's outer one
            r_b = np.cbrt(hk.nodes[i + 1] + r_in3)
            g[i] = 4.0 * math.pi * hk.k * rf[i + 1] ** 2 / (r_b - r_a)
    total = 0.0
    for i in range(n):
        rate = arrhenius_rate(T[i], state[2 * i + 1] if hk.depletion else 0.0, hk.Z, hk.T_a)
        if hk.fixed_last and i == n - 1:
            rate = 0.0
        net = power[i] + hk.reaction_heat[i] * rate
        if i < n - 1:
            net -= g[i] * (T[i] - T[i + 1])
        if i > 0:
            net += g[i - 1] * (T[i - 1] - T[i])
        out[2 * i] = net / hk.heat_capacity[i]
        out[2 * i + 1] = rate
        if not (hk.fixed_last and i == n - 1):
            total += power[i]
    if hk.fixed_last:
        out[2 * (n - 1)] = 0.0
    out[2 * n] = total


@njit(cache=True)
def adiabatic_log_time_bound(T: float, T_run: float, c_v: float, Q_r: float, Z: float,
                             T_a: float) -> float:
    """ln of a lower bound on the adiabatic time from T [K] to T_run [K] of the hottest node
    without sources [ln s]: dT/dt <= (Q_r/c_v) Z exp(-T_a/T) and the tangent-line bound of the
    adiabatic explosion integral (pbxmat.hotspot.critical); -690 (about 0 s) once T >= T_run."""
    x = T_a * (T_run - T) / T**2
    if x <= 0.0:
        return -690.0
    return min(math.log(c_v * T**2 / (Q_r * Z * T_a)) + T_a / T + math.log(-math.expm1(-x)),
               700.0)


@njit(cache=True)
def heat_events(time: float, state: np.ndarray, out: np.ndarray, hk: HeatKernel,
                kinds: np.ndarray, levels: np.ndarray, horizons: np.ndarray, c_v: float,
                Q_r: float) -> None:
    """The event functions (``Event``) of the state into ``out``."""
    n = hk.heat_capacity.size
    u_max = state[0]
    for i in range(1, n):
        u_max = max(u_max, state[2 * i])
    T_max = temperature_of(u_max, hk.T_m, hk.latent_K, hk.melt_width)
    for e in range(kinds.size):
        if kinds[e] == FACE_ENTHALPY:
            out[e] = state[0] - levels[e]
        elif kinds[e] == HOTTEST:
            out[e] = T_max - levels[e]
        else:
            bound = adiabatic_log_time_bound(T_max, levels[e], c_v, Q_r, hk.Z, hk.T_a)
            out[e] = bound - math.log(max(horizons[e] - time, 1e-300))


class HeatSystem:
    """Semi-discrete heat, melting and reaction equations on a finite-volume mesh (docs/model.md
    section 7.4).

    Parameters
    ----------
    props : HotspotProperties
    mesh : FVMesh
    source : Source
        The power delivered into the control volumes (``slab_source``, ``void_source`` of the
        slab and sphere modules, or :func:`no_source`).
    fixed_last : bool
        Hold the last node at its initial temperature (a Dirichlet wall) and leave it unreacted.
    melt_width : float
        Smoothing width of the enthalpy-temperature relation [K].
    depletion : bool
        Arrhenius rate with the (1 - y) depletion factor; False gives the zero-order reaction of
        Frank-Kamenetskii theory (used to verify delta_FK,c).
    """

    def __init__(self, props: HotspotProperties, mesh: FVMesh, source: Source, *,
                 fixed_last: bool = False, melt_width: float = MELT_WIDTH_K,
                 depletion: bool = True) -> None:
        self.props = props
        self.mesh = mesh
        self.source = source
        self.fixed_last = fixed_last
        self.melt_width = melt_width
        self.depletion = depletion
        self.n = mesh.n
        self.calls = 0
        self.size = 2 * mesh.n + 1
        self.heat_capacity = props.rho * props.c_v * mesh.volumes
        self.reaction_heat = props.rho * props.Q_r * mesh.volumes
        slab = mesh.geometry == "slab"
        self.kernel = HeatKernel(
            geometry=SLAB if slab else SPHERE, heat_capacity=self.heat_capacity,
            reaction_heat=self.reaction_heat,
            conductance=mesh.conductance(props.k) if slab else np.zeros(0),
            nodes=np.asarray(mesh.nodes, dtype=float), faces=np.asarray(mesh.faces, dtype=float),
            k=props.k, T_m=props.T_m, latent_K=props.latent_K, melt_width=melt_width, Z=props.Z,
            T_a=props.T_a, depletion=depletion, fixed_last=fixed_last)

    def power(self, t: float) -> tuple[np.ndarray, float]:
        """Power per control volume at t [W/m^2 slab, W sphere] and the inner radius cubed
        [m^3]."""
        power = np.empty(self.n)
        r_in3 = source_power(self.source, self.kernel, t, power)
        return power, r_in3

    def inner_radius_cubed(self, times: np.ndarray) -> np.ndarray:
        """The inner radius cubed [m^3] at each of ``times`` (n,) [s], as :meth:`power` returns
        it (the same operations as ``source_power`` and ``forcing_at``, on arrays)."""
        src = self.source
        times = np.asarray(times, dtype=float)
        if src.kind == NO_SOURCE:
            return np.full(times.shape, src.r_in3)
        if src.kind == SURFACE:
            return np.zeros(times.shape)
        t = src.t
        i = np.clip(np.searchsorted(t, times, side="right") - 1, 0, t.size - 2)
        tau = times - t[i]
        f_c = src.values[i, 0] + tau * (src.slopes[i, 0] + tau * src.curvatures[i, 0])
        f_c = np.where(times <= t[0], src.values[0, 0],
                       np.where(times >= t[-1], src.values[-1, 0], f_c))
        fc = np.maximum(f_c, src.f_min)
        return fc * src.x_b / (1.0 - fc)

    def conductance(self, r_in3: float) -> np.ndarray:
        """Node-to-node conductances at the current geometry."""
        if self.mesh.geometry == "slab":
            return self.kernel.conductance
        return self.mesh.conductance(self.props.k, r_in3)

    def initial_state(self, T0: np.ndarray | float, y0: np.ndarray | float = 0.0) -> np.ndarray:
        """State vector from node temperatures T0 [K] (liquid above T_m) and reaction progress
        y0 [-]; E_in = 0."""
        state = np.zeros(self.size)
        state[0:-1:2] = enthalpy(self.props, T0, self.melt_width)
        state[1:-1:2] = y0
        return state

    def split(self, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Node enthalpies u [K] and reaction progress y [-] of a state (or of rows of states)."""
        return state[..., 0:-1:2], state[..., 1:-1:2]

    def temperature(self, u: np.ndarray) -> np.ndarray:
        """Node temperatures [K] from node enthalpies [K]."""
        return temperature(self.props, u, self.melt_width)

    def rhs(self, t: float, state: np.ndarray, out: np.ndarray) -> None:
        """Fill ``out`` with d(state)/dt (the CVODE right-hand side); counts the calls."""
        self.calls += 1
        heat_rhs(t, state, out, self.kernel, self.source)

    def derivative(self, t: float, state: np.ndarray) -> np.ndarray:
        """d(state)/dt as a new array."""
        out = np.empty_like(state)
        self.rhs(t, state, out)
        return out

    def tolerances(self, atol_T: float, atol_y: float) -> np.ndarray:
        """Per-variable absolute tolerances: atol_T [K] for u, atol_y for y, and for E_in the
        heat that raises the whole mesh by atol_T."""
        atol = np.empty(self.size)
        atol[0:-1:2] = atol_T
        atol[1:-1:2] = atol_y
        atol[-1] = atol_T * self.heat_capacity.sum()
        return atol

    def stable_step(self, r_in3: float) -> float:
        """Largest stable RK4 step [s] of the conduction operator (Gershgorin bound)."""
        g = self.conductance(r_in3)
        row = np.zeros(self.n)
        row[:-1] += g
        row[1:] += g
        lam = np.max(2.0 * row / self.heat_capacity)
        return 2.78 / lam


def no_source(mesh: FVMesh, r_in3: float = 0.0) -> Source:
    """No power at all, the geometry frozen at the inner radius cubed r_in3 [m^3] (restarts)."""
    empty = np.zeros((2, 1))
    return Source(kind=NO_SOURCE, r_in3=float(r_in3), t=np.array([0.0, 1.0]), values=empty,
                  slopes=empty[:1], curvatures=empty[:1], face=CRACK, eta_melt=0.0,
                  l_melt=1.0, share=0.0, bulk=np.zeros(mesh.n), layer=np.zeros(mesh.n),
                  layer_on=np.zeros(1, np.int64), x_b=0.0, f_min=0.0, chi=0.0, eta_void=0.0,
                  vol_share=np.zeros(mesh.n))


def forcing_source(kind: int, mesh: FVMesh, props: HotspotProperties,
                   forcing: PiecewiseForcing, **fields: object) -> Source:
    """A Source of ``kind`` driven by ``forcing`` (its last channel the bulk heating rate
    [K/s]); ``fields`` set the kind's constants (face, layer, f_min, ...)."""
    base = no_source(mesh)._replace(
        # the grid copied: a read-only one (a history column) would make numba compile the
        # source kernels a second time
        kind=kind, t=np.array(forcing.t, dtype=float),
        values=np.ascontiguousarray(forcing.values),
        slopes=np.ascontiguousarray(forcing.slopes),
        curvatures=np.ascontiguousarray(forcing.curvatures),
        bulk=props.rho * props.c_v * mesh.volumes)
    return base._replace(**fields)


def _event_arrays(events: Sequence[Event]) -> tuple[np.ndarray, ...]:
    return (np.array([ev.kind for ev in events], dtype=np.int64),
            np.array([ev.level for ev in events], dtype=float),
            np.array([ev.horizon for ev in events], dtype=float))


def _cvode_rhs(system: HeatSystem,
               stalled: StalledStep) -> Callable[[float, np.ndarray, np.ndarray], None]:
    """``system.rhs`` for CVODE: the same kernel, specialised to CVODE's argument types, each
    call's time checked by ``stalled`` (a collapsed step raises SolverError)."""
    kernel, source = system.kernel, system.source
    rhs = specialised(heat_rhs, 0.0, cvode_state(system.size), np.zeros(system.size), kernel,
                      source)

    def fn(t: float, state: np.ndarray, out: np.ndarray) -> None:
        system.calls += 1
        stalled.check(t)
        rhs(t, state, out, kernel, source)

    return fn


def _event_function(system: HeatSystem, events: Sequence[Event]):
    """The events' root functions, each terminal: a solve stops at the first root of any."""
    kinds, levels, horizons = _event_arrays(events)
    kernel, c_v, Q_r = system.kernel, system.props.c_v, system.props.Q_r
    values = specialised(heat_events, 0.0, cvode_state(system.size), np.zeros(len(events)),
                         kernel, kinds, levels, horizons, c_v, Q_r)

    def fn(t: float, state: np.ndarray, out: np.ndarray) -> None:
        values(t, state, out, kernel, kinds, levels, horizons, c_v, Q_r)

    fn.terminal = [True] * len(events)
    fn.direction = [ev.direction for ev in events]
    return fn


@counted  # SUNDIALS' messages off stdout, counted in Trajectory.sundials_warnings
def integrate_cvode(system: HeatSystem, state0: np.ndarray, t_out: np.ndarray, *,
                    rtol: float, atol: np.ndarray, linsolver: str = "band",
                    events: Sequence[Event] = (), max_num_steps: int = 200_000,
                    point: str = "hotspot") -> Trajectory:
    """Integrate the hot-spot system with CVODE BDF, output at ``t_out`` (docs/model.md section
    7.4).

    Parameters
    ----------
    system : HeatSystem
    state0 : ndarray
        State at ``t_out[0]``.
    t_out : ndarray
        Output times [s], strictly increasing.
    rtol : float
        Relative tolerance.
    atol : ndarray
        Per-variable absolute tolerances (see :meth:`HeatSystem.tolerances`).
    linsolver : {"band", "dense"}
        Direct linear solver: banded (bandwidth 2) or dense.
    events : sequence of Event
        Root-finding events; the first root of each is recorded, terminal ones stop.
    max_num_steps : int
        Step limit per call.
    point : str
        Name used in a SolverError.

    Returns
    -------
    Trajectory

    Raises
    ------
    SolverError
        CVODE failed (message, time and sub-model named).
    """
    if linsolver not in ("band", "dense"):
        raise InputError(f"linsolver = {linsolver!r}: allowed 'band' or 'dense'")
    options = dict(method="BDF", rtol=rtol, atol=atol, max_num_steps=max_num_steps,
                   linsolver=linsolver)
    if linsolver == "band":
        options.update(lband=BANDWIDTH, uband=BANDWIDTH)
    if events:
        options.update(eventsfn=_event_function(system, events), num_events=len(events))
    rhs = _cvode_rhs(system, StalledStep(point, variable="T"))
    calls0 = system.calls
    t_end = float(t_out[-1])
    traj = Trajectory(t=np.empty(0), states=np.empty(0), steps=0)
    t_now, y_now = float(t_out[0]), np.array(state0, dtype=float)
    out_t, out_y = [t_now], [y_now]
    _track_peak(system, traj, t_now, y_now)
    # CVODE's one-step loop towards t_end (never past it; scikit-sundae's solve over two
    # times, one compiled call), so that the face's peak is seen at CVODE's own steps (not
    # only at the outputs) and the step sizes do not depend on the outputs, which are read off
    # the steps (pbxmat.step_interpolation).  A solve stops at the first root of an event; the
    # next starts afresh from the root (a new solver, whose events count anew): an action may
    # have changed the right-hand side, and a root that is a tangency (the face enthalpy
    # touching a melt level and turning back) would otherwise stop CVODE on its next step with
    # "root found at and very near t" (CV_ILL_INPUT); a fresh start deactivates a root
    # function that stays zero at its initial time
    while True:
        res = sun.cvode.CVODE(rhs, **options).solve(np.array([t_now, t_end]), y_now)
        if not res.success:  # the failed call's own time is not set on every failure
            raise SolverError(f"CVODE: {res.message}", time_s=max(float(res.t[-2]), t_now),
                              point=point, variable="T")
        traj.steps += res.t.size - 1
        traj.nfev += int(res.nfev)
        traj.njev += int(res.njev)
        t_now, y_now = float(res.t[-1]), np.array(res.y[-1], dtype=float)
        inside = t_out[(t_out > res.t[0]) & (t_out <= t_now)]
        y_inside = between_steps(res.t, res.y, inside)
        out_t.extend(float(t) for t in inside)
        out_y.extend(y_inside)
        _track_peak(system, traj, np.concatenate([res.t[1:], inside]),
                    np.concatenate([res.y[1:], y_inside]))
        if res.status != 2:  # t_end reached
            break
        fired = [ev for ev, flag in zip(events, res.i_events[-1], strict=True)
                 if flag != 0 and ev.name not in traj.event_times]
        for ev in fired:
            traj.event_times[ev.name] = t_now
            if ev.terminal and traj.stopped_by is None:
                traj.stopped_by = ev.name
            if ev.action is not None:
                ev.action()
        if traj.stopped_by is not None:
            if out_t[-1] < t_now:
                out_t.append(t_now)
                out_y.append(y_now)
            break
    traj.t = np.array(out_t)
    traj.states = np.array(out_y)
    traj.rhs_calls = system.calls - calls0
    return traj


def _track_peak(system: HeatSystem, traj: Trajectory, t: np.ndarray | float,
                states: np.ndarray) -> None:
    """Keep the hottest face-node temperature [K] seen so far, and its time [s], over the states
    (n, size) at the times t (n,) [s], or one state at one time (the earliest of equal peaks)."""
    t, states = np.atleast_1d(t), np.atleast_2d(states)
    order = np.argsort(t, kind="stable")
    hk = system.kernel
    T = temperature_of(states[order, 0], hk.T_m, hk.latent_K, hk.melt_width)
    i = int(np.argmax(T))
    if T[i] > traj.peak_face_T:
        traj.peak_face_T, traj.peak_face_t = float(T[i]), float(t[order[i]])


def integrate_explicit(system: HeatSystem, state0: np.ndarray, t_out: np.ndarray, *,
                       dt: float | None = None, events: Sequence[Event] = ()) -> Trajectory:
    """Fixed-step classical RK4 reference integrator of the same semi-discrete system.

    Parameters
    ----------
    system : HeatSystem
    state0 : ndarray
        State at ``t_out[0]``.
    t_out : ndarray
        Output times [s]; each output interval is cut into equal steps no longer than ``dt``.
    dt : float, optional
        Step [s]; default 0.9 times the conduction stability limit at the start.
    events : sequence of Event
        As for :func:`integrate_cvode`; roots are located by linear interpolation between steps.

    Returns
    -------
    Trajectory
    """
    if dt is None:
        dt = 0.9 * system.stable_step(system.power(float(t_out[0]))[1])
    y = np.array(state0, dtype=float)
    traj = Trajectory(t=np.empty(0), states=np.empty(0))
    calls0 = system.calls

    event_fn = _event_function(system, events)

    def g_values(t: float, state: np.ndarray) -> np.ndarray:
        out = np.empty(len(events))
        event_fn(t, state, out)
        return out

    out_t, out_y = [float(t_out[0])], [y.copy()]
    t = float(t_out[0])
    _track_peak(system, traj, t, y)
    g_old = g_values(t, y)
    for t_next in t_out[1:]:
        n_sub = max(1, math.ceil((t_next - t) / dt))
        h = (t_next - t) / n_sub
        for _ in range(n_sub):
            k1 = system.derivative(t, y)
            k2 = system.derivative(t + 0.5 * h, y + 0.5 * h * k1)
            k3 = system.derivative(t + 0.5 * h, y + 0.5 * h * k2)
            k4 = system.derivative(t + h, y + h * k3)
            y_new = y + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            traj.nfev += 4
            traj.steps += 1
            g_new = g_values(t + h, y_new)
            for i, ev in enumerate(events):
                crossed = (g_old[i] < 0.0 <= g_new[i]) if ev.direction >= 0 else False
                crossed = crossed or (ev.direction <= 0 and g_old[i] > 0.0 >= g_new[i])
                if not crossed or ev.name in traj.event_times:
                    continue
                w = g_old[i] / (g_old[i] - g_new[i])
                traj.event_times[ev.name] = t + w * h
                if ev.action is not None:
                    ev.action()
                if ev.terminal and traj.stopped_by is None:
                    traj.stopped_by = ev.name
                    out_t.append(t + w * h)
                    out_y.append(y + w * (y_new - y))
                    _track_peak(system, traj, out_t[-1], out_y[-1])
            if traj.stopped_by is not None:
                traj.t, traj.states = np.array(out_t), np.array(out_y)
                traj.rhs_calls = system.calls - calls0
                return traj
            y, t, g_old = y_new, t + h, g_new
            _track_peak(system, traj, t, y)
        if not np.all(np.isfinite(y)):
            raise SolverError("explicit RK4 reference went non-finite (step too long)",
                              time_s=t, point="hotspot", variable="T")
        t = float(t_next)
        out_t.append(t)
        out_y.append(y.copy())
    traj.t, traj.states = np.array(out_t), np.array(out_y)
    traj.rhs_calls = system.calls - calls0
    return traj
