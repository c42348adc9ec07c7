"""Critical hot-spot temperatures and the runaway onset (docs/model.md sections 7.4 and 10).

- Frank-Kamenetskii: delta_FK = (T_a/T^2) rho Q_r Z L^2 exp(-T_a/T) / k reaches its critical value
  0.878 (slab, L the half-width) or 3.32 (sphere, L the radius); solved for T.
- Transient critical temperature: the lowest uniform temperature of a slab of half-width L (or a
  sphere of radius L) inside material at T0 that still runs away, by bisection on T with the
  hot-spot solver.
- Critical wall temperature: the classical Frank-Kamenetskii problem (a slab or sphere held at a
  wall temperature, initially uniform at it) solved transiently; it verifies delta_FK,c.
- Runaway onset (docs/model.md section 10): the first output time t* of a hot-spot history from
which a
  restart with every mechanical source switched off still reaches T_runaway.

A source-free restart is classified by two events: runaway (hottest node reaches the threshold)
and quench.  Quench uses a rigorous bound: without sources the hottest node heats at most
adiabatically, dT_max/dt <= (Q_r/c_v) Z exp(-T_a/T_max), so it cannot reach T_run before
t + (c_v T^2 / (Q_r Z T_a)) exp(T_a/T) (1 - exp(-T_a (T_run - T)/T^2)), T = T_max(t) (the
tangent-line bound of the adiabatic explosion integral).  When that time passes the horizon,
the restart cannot run away within it and stops.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from pbxmat.errors import InputError
from pbxmat.hotspot.conduction import (
    HOTTEST,
    QUENCH,
    Event,
    HeatSystem,
    adiabatic_log_time_bound,
    integrate_cvode,
    no_source,
)
from pbxmat.hotspot.kinetics import MELT_WIDTH_K, temperature
from pbxmat.hotspot.mesh import FVMesh, graded_nodes
from pbxmat.hotspot.properties import HotspotProperties
from pbxmat.hotspot.result import HotspotResult

FK_CRITICAL = {"slab": 0.878, "sphere": 3.32}
"""Critical Frank-Kamenetskii parameters (slab: L = half-width; sphere: L = radius)."""
LOCALISED_K = 1.0
"""Excess T_max - T_far [K] below which a profile has no hot spot to measure a half-width of."""


def _check_geometry(geometry: str, size_m: float) -> None:
    if geometry not in FK_CRITICAL:
        raise InputError(f"geometry = {geometry!r}: allowed 'slab' or 'sphere'")
    if not (isinstance(size_m, (int, float)) and math.isfinite(size_m) and size_m > 0.0):
        raise InputError(f"size = {size_m!r}: allowed 0 < size [m]")


def frank_kamenetskii_parameter(props: HotspotProperties, T: float, size_m: float) -> float:
    """delta_FK = (T_a/T^2) rho Q_r Z L^2 exp(-T_a/T) / k [-] (docs/model.md section 7.4).

    Parameters
    ----------
    props : HotspotProperties
    T : float
        Temperature [K].
    size_m : float
        Half-width (slab) or radius (sphere) L [m].
    """
    return (props.T_a / T**2) * props.rho * props.Q_r * props.Z * size_m**2 \
        * math.exp(-props.T_a / T) / props.k


def frank_kamenetskii_temperature(props: HotspotProperties, geometry: str,
                                  size_m: float) -> float:
    """Steady critical temperature: delta_FK(T) = delta_FK,c (docs/model.md sections 7.4, 10) [K].

    Parameters
    ----------
    props : HotspotProperties
    geometry : {"slab", "sphere"}
    size_m : float
        Half-width (slab) or radius (sphere) [m].

    Returns
    -------
    float
        The temperature [K] below T_a/2 (where delta_FK rises with T) at which delta_FK equals
        0.878 (slab) or 3.32 (sphere).

    Raises
    ------
    InputError
        Bad geometry or size, or no reaction (Z Q_r = 0), or a region too small to go critical.
    """
    _check_geometry(geometry, size_m)
    if props.Z * props.Q_r == 0.0:
        raise InputError("reaction.Z * reaction.Q_r = 0: no critical temperature without reaction")
    target = math.log(FK_CRITICAL[geometry])
    base = math.log(props.rho * props.Q_r * props.Z * size_m**2 / props.k)

    def excess(T: float) -> float:
        return math.log(props.T_a / T**2) + base - props.T_a / T - target

    lo, hi = 1.0, 0.5 * props.T_a
    if not (math.isfinite(base) and excess(hi) >= 0.0):
        raise InputError(f"size = {size_m:g} m: too small to reach delta_FK,c at any temperature")
    if hi <= lo or excess(lo) >= 0.0:
        raise InputError(f"size = {size_m:g} m: delta_FK exceeds delta_FK,c already at 1 K "
                         "(check reaction.Z, reaction.T_a and thermal.k)")
    return brentq(excess, lo, hi, xtol=1e-10, rtol=1e-14)


def _adiabatic_time_bound(props: HotspotProperties, T: float, T_run: float) -> float:
    """Lower bound on the adiabatic time from T to T_run [s] (see module docstring)."""
    if T >= T_run:
        return 0.0
    return math.exp(adiabatic_log_time_bound(T, T_run, props.c_v, props.Q_r, props.Z,
                                             props.T_a))


@dataclass(frozen=True)
class RelaxOutcome:
    """Outcome of a source-free restart: ``runaway`` or not, and when it was decided [s]."""

    runaway: bool
    time_s: float
    nfev: int


def relax(props: HotspotProperties, mesh: FVMesh, state0: np.ndarray, *, r_in3: float = 0.0,
          threshold_K: float | None = None, horizon_s: float, fixed_last: bool = False,
          depletion: bool = True, rtol: float = 1e-6, atol_T: float = 1e-3) -> RelaxOutcome:
    """Restart a hot-spot state with every source off; does it reach the threshold?

    Parameters
    ----------
    props : HotspotProperties
    mesh : FVMesh
        Mesh of ``state0`` (geometry frozen at ``r_in3`` for a sphere).
    state0 : ndarray
        Interleaved (u, y) node state and the heat accumulator.
    r_in3 : float
        Inner radius cubed [m^3] (sphere).
    threshold_K : float, optional
        Runaway temperature (default ``props.T_runaway``).
    horizon_s : float
        Longest time the restart may take to run away [s].
    fixed_last : bool
        Hold the last node at its temperature (Dirichlet wall).
    depletion : bool
        Include the (1 - y) factor in the rate.
    rtol, atol_T : float
        CVODE tolerances.

    Returns
    -------
    RelaxOutcome
    """
    T_run = props.T_runaway if threshold_K is None else threshold_K
    # decided before any system is built: most restarts of a runaway-onset search end here
    T_start = float(temperature(props, state0[0:-1:2], MELT_WIDTH_K).max())
    if T_start >= T_run:
        return RelaxOutcome(True, 0.0, 0)
    if props.Z * props.Q_r == 0.0 or _adiabatic_time_bound(props, T_start, T_run) > horizon_s:
        return RelaxOutcome(False, 0.0, 0)

    system = HeatSystem(props, mesh, no_source(mesh, r_in3), fixed_last=fixed_last,
                        depletion=depletion, melt_width=MELT_WIDTH_K)
    events = [Event("runaway", HOTTEST, T_run, terminal=True),
              Event("quench", QUENCH, T_run, terminal=True, horizon=horizon_s)]
    traj = integrate_cvode(system, state0, np.array([0.0, horizon_s]), rtol=rtol,
                           atol=system.tolerances(atol_T, 1e-9), events=events,
                           point="hotspot restart")
    return RelaxOutcome(traj.stopped_by == "runaway", float(traj.t[-1]), traj.nfev)


def _hot_region_mesh(geometry: str, size_m: float, n_inside: int, n_outside: int,
                     far_factor: float) -> FVMesh:
    """Uniform nodes in the hot region (a control-volume face exactly at L), graded outside."""
    h = size_m / (n_inside - 0.5)
    inner = h * np.arange(n_inside)
    start = inner[-1]
    outer = start + graded_nodes(far_factor * size_m - start, n_outside + 1, h)[1:]
    nodes = np.concatenate((inner, outer))
    return FVMesh.slab(nodes) if geometry == "slab" else FVMesh.sphere(nodes)


def _bisect(runs_away, lo: float, hi: float, tol: float, what: str) -> float:
    """Bisection of a threshold: runs_away(lo) False, runs_away(hi) True."""
    grow = 0
    while runs_away(lo):
        lo, grow = lo - (hi - lo), grow + 1
        if grow > 20:
            raise InputError(f"{what}: no subcritical temperature found")
    grow = 0
    while not runs_away(hi):
        lo, hi, grow = hi, hi + 2.0 * (hi - lo), grow + 1
        if grow > 20:
            raise InputError(f"{what}: no supercritical temperature found")
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if runs_away(mid):
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def transient_critical_temperature(props: HotspotProperties, geometry: str, size_m: float,
                                   T0: float | None = None, *, tol_K: float = 0.1,
                                   rise_K: float = 100.0, n_inside: int = 24,
                                   n_outside: int = 24, far_factor: float | None = None,
                                   horizon_diffusion_times: float = 30.0) -> float:
    """Lowest uniform temperature of a hot region in material at T0 that runs away (docs/model.md
    section 10).

    Slab of half-width L (symmetry plane at x = 0) or sphere of radius L, at uniform T inside
    and T0 outside, no sources, depletion included.  Runaway: the hottest node reaches
    max(T_runaway, T + rise_K); quench: the adiabatic bound of the module docstring.

    Parameters
    ----------
    props : HotspotProperties
    geometry : {"slab", "sphere"}
    size_m : float
        Half-width (slab) or radius (sphere) L [m].
    T0 : float, optional
        Surrounding temperature [K] (default ``props.T0``).
    tol_K : float
        Bisection tolerance [K].
    rise_K : float
        Rise above the initial temperature that counts as runaway [K].
    n_inside, n_outside : int
        Nodes inside the hot region (uniform) and outside it (graded).
    far_factor : float, optional
        Adiabatic outer boundary at far_factor * L (default 11 slab, 5 sphere: the final
        uniform excess is 1/11 or 1/125 of the initial one).
    horizon_diffusion_times : float
        Horizon of each trial in units of L^2 rho c_v / k.

    Returns
    -------
    float
        Transient critical temperature [K].
    """
    _check_geometry(geometry, size_m)
    T0 = props.T0 if T0 is None else T0
    far = (11.0 if geometry == "slab" else 5.0) if far_factor is None else far_factor
    mesh = _hot_region_mesh(geometry, size_m, n_inside, n_outside, far)
    horizon = horizon_diffusion_times * size_m**2 / props.diffusivity
    inside = np.arange(mesh.n) < n_inside
    T_fk = frank_kamenetskii_temperature(props, geometry, size_m)

    def runs_away(T_hot: float) -> bool:
        system = HeatSystem(props, mesh, no_source(mesh))
        state = system.initial_state(np.where(inside, T_hot, T0))
        return relax(props, mesh, state, threshold_K=max(props.T_runaway, T_hot + rise_K),
                     horizon_s=horizon).runaway

    return _bisect(runs_away, T_fk, 1.1 * T_fk, tol_K, f"transient critical temperature, "
                   f"L = {size_m:g} m")


def critical_wall_temperature(props: HotspotProperties, geometry: str, size_m: float, *,
                              depletion: bool = False, tol_K: float = 0.01,
                              rise_K: float = 100.0, n_nodes: int = 41,
                              horizon_diffusion_times: float = 30.0) -> float:
    """Critical wall temperature of the Frank-Kamenetskii problem, solved transiently (7.4).

    A slab of half-width L (or sphere of radius L) starts uniform at the wall temperature T_w
    and its wall is held at T_w; it runs away when the centre rises by rise_K within the
    horizon.  delta_FK at the returned T_w recovers delta_FK,c (0.878 slab, 3.32 sphere) in
    the high-activation-energy limit of FK theory.

    Parameters
    ----------
    props : HotspotProperties
    geometry : {"slab", "sphere"}
    size_m : float
        Half-width (slab) or radius (sphere) [m].
    depletion : bool
        Include reactant depletion (FK theory: zero-order reaction, the default False).
    tol_K : float
        Bisection tolerance [K].
    rise_K : float
        Rise of the hottest node above T_w that counts as runaway [K].
    n_nodes : int
        Uniform nodes from the centre to the wall.
    horizon_diffusion_times : float
        Horizon in units of L^2 rho c_v / k.

    Returns
    -------
    float
        Critical wall temperature [K].
    """
    _check_geometry(geometry, size_m)
    nodes = np.linspace(0.0, size_m, n_nodes)
    mesh = FVMesh.slab(nodes) if geometry == "slab" else FVMesh.sphere(nodes)
    horizon = horizon_diffusion_times * size_m**2 / props.diffusivity
    T_fk = frank_kamenetskii_temperature(props, geometry, size_m)

    def runs_away(T_w: float) -> bool:
        system = HeatSystem(props, mesh, no_source(mesh), fixed_last=True)
        return relax(props, mesh, system.initial_state(T_w), threshold_K=T_w + rise_K,
                     horizon_s=horizon, fixed_last=True, depletion=depletion).runaway

    return _bisect(runs_away, T_fk - 1.0, T_fk + 1.0, tol_K,
                   f"critical wall temperature, L = {size_m:g} m")


def half_width_at_half_maximum(x: np.ndarray, T: np.ndarray, T_b: float) -> float:
    """Half-width at half maximum of the excess T - T_b of a hot-spot profile (docs/model.md
    section 10) [m].

    Parameters
    ----------
    x : ndarray
        Node positions from the symmetry plane or void centre outward [m], increasing.
    T : ndarray
        Temperatures at ``x`` [K].
    T_b : float
        Baseline (bulk) temperature [K].

    Returns
    -------
    float
        Distance from x[0] at which the excess first falls to half its maximum beyond the
        maximum (linear interpolation) [m].

    Raises
    ------
    InputError
        No positive excess, or the excess never falls to half its maximum.
    """
    x = np.asarray(x, dtype=float)
    excess = np.asarray(T, dtype=float) - T_b
    m = int(np.argmax(excess))
    half = 0.5 * excess[m]
    if not half > 0.0:
        raise InputError("half_width_at_half_maximum: T - T_b has no positive maximum")
    below = np.nonzero(excess[m:] <= half)[0]
    if below.size == 0:
        raise InputError("half_width_at_half_maximum: T - T_b stays above half its maximum")
    k = m + int(below[0])
    w = (excess[k - 1] - half) / (excess[k - 1] - excess[k])
    return float(x[k - 1] + w * (x[k] - x[k - 1]) - x[0])


@dataclass(frozen=True)
class RunawayOnset:
    """Runaway onset of a hot-spot history (docs/model.md section 10).

    Attributes
    ----------
    t_s : float
        First output time t* from which a source-free restart still runs away [s].
    T_K : float
        Hot-spot (face) temperature at t* [K]: the critical temperature reached.
    index : int
        Output index of t*.
    half_width_m : float or None
        Half-width at half maximum of T - T_far at t* [m] (None if the excess is below 1 K or
        does not fall to half within the mesh).
    T_fk_K : float or None
        Frank-Kamenetskii critical temperature for that half-width [K] (the cross-check).
    restarts : int
        Source-free restarts that were integrated.
    """

    t_s: float
    T_K: float
    index: int
    half_width_m: float | None
    T_fk_K: float | None
    restarts: int


def runaway_onset(props: HotspotProperties, result: HotspotResult, *, horizon_s: float = 1e-3,
                  tol_K: float = 1e-3) -> RunawayOnset | None:
    """The runaway definition of docs/model.md section 10 applied to a finished hot-spot history.

    The first output state whose source-free restart reaches T_runaway within ``horizon_s``.
    Monotonicity is not presumed.  By the comparison principle a state whose node enthalpies are
    nowhere higher (within ``tol_K``) than those of a state known not to run away cannot run away
    either ("dominated"; enthalpy rather than temperature, so a melted node counts as hotter than
    a solid one at T_m).
    Search: (1) find a running state: the last one; else, on a fixed geometry (a slab, or a
    sphere whose inner radius never changed), the envelope of the undominated states (node by
    node the highest enthalpy and the lowest reaction progress), which dominates them all: if it
    does not run away, no state does; else repeatedly the hottest state not yet dominated;
    (2) bisection between the start and that state; (3) every earlier state that is neither
    dominated nor restarted is restarted, in order, and the first that runs away wins.
    For a history that heats monotonically (2) costs about log2(len(t)) restarts and (3) none;
    a history without an onset costs one or two restarts when its envelope is decided.

    Parameters
    ----------
    props : HotspotProperties
    result : HotspotResult
        A finished crack, wall or void solve.
    horizon_s : float
        Time a restart may take to reach T_runaway [s].
    tol_K : float
        Tolerance of the dominance check [K].

    Returns
    -------
    RunawayOnset or None
        None if no output state runs away.
    """
    u = result.states[:, 0:-1:2]
    known: dict[int, bool] = {}
    dominated = np.zeros(result.t.size, dtype=bool)

    def runs(i: int) -> bool:
        if i not in known:
            known[i] = relax(props, result.mesh, result.states[i],
                             r_in3=float(result.r_in3[i]), horizon_s=horizon_s).runaway
            if not known[i]:
                dominated[:] |= np.all(u <= u[i] + tol_K, axis=1)
        return known[i]

    last = result.t.size - 1
    first = last if runs(last) else None
    envelopes = 0
    if first is None and np.all(result.r_in3 == result.r_in3[0]):
        open_ = np.nonzero(~dominated)[0]
        if open_.size == 0:
            return None
        envelope = result.states[open_[0]].copy()
        envelope[0:-1:2] = u[open_].max(axis=0)
        envelope[1:-1:2] = result.states[open_, 1:-1:2].min(axis=0)
        envelopes = 1
        if not relax(props, result.mesh, envelope, r_in3=float(result.r_in3[0]),
                     horizon_s=horizon_s).runaway:
            return None
    while first is None:
        open_ = np.nonzero(~dominated)[0]
        if open_.size == 0:
            return None
        hottest = int(open_[np.argmax(result.T_max[open_])])
        if runs(hottest):
            first = hottest
    lo = -1
    while first - lo > 1:
        mid = (lo + first) // 2
        if runs(mid):
            first = mid
        else:
            lo = mid
    for j in range(first):
        if not dominated[j] and j not in known and runs(j):
            first = j
            break
    return _onset(props, result, first, len(known) + envelopes)


def _onset(props: HotspotProperties, result: HotspotResult, i: int,
           restarts: int) -> RunawayOnset:
    geometry = result.mesh.geometry
    x = result.positions(i)
    T = result.node_T[i]
    width = T_fk = None
    if T.max() - result.T_far[i] > LOCALISED_K:
        try:
            width = half_width_at_half_maximum(x, T, float(result.T_far[i]))
            T_fk = frank_kamenetskii_temperature(props, geometry, width)
        except InputError:
            width = T_fk = None
    return RunawayOnset(t_s=float(result.t[i]), T_K=float(result.T_hotspot[i]), index=i,
                        half_width_m=width, T_fk_K=T_fk, restarts=restarts)
