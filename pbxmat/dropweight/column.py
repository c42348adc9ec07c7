"""Explicit 1D Lagrangian drop-weight column (docs/model.md section 9).

Bodies, top to bottom: rigid hammer (one node, initial velocity v), upper steel pillar, tablet
(``cells`` material cells), lower steel pillar, rigid base.  Displacements w and velocities are
positive downward (the impact direction); depth z is measured down from the tablet's top face.

- Pillars: linear elastic bars (laterally free, modulus E_st, lumped masses); contacts carry
  compression only (``pbxmat.dropweight.chain``).
- Tablet cell j: the material model under mixed control (``pbxmat.dropweight.tablet``): eps_zz
  follows the nodes, sigma_rr = sigma_tt = -k_sleeve (R_tab eps_rr - g) while the cell presses
  on the sleeve (g the clearance) and 0 when the gap is open, the shears stress free.  Small
  strain on the reference configuration: D_zz = dv/h0, forces sigma_zz A_tab.
- Wall friction: the sleeve exerts -tau_wall per unit side area on the tablet (docs/model.md
section 9),
  lumped to the tablet nodes and applied implicitly after each step.
- Time stepping: velocity Verlet with dt = cfl * min(cell transit time), the tablet's wave speed
  from the material's current ``wave_modulus`` (K_t + 4 G_eff / 3) and the steel bar speed.  The
  material is subcycled where ``stiffness_rate * dt > 0.5``, and updated once every
  ``material_every`` steps (multirate: in between, the stress follows the exact affine stress
  rate of the last updated state; docs/dropweight.md).

The time loop is one compiled kernel (:func:`advance_column`) that runs the column from its
current state to a given time; ``simulate_column`` calls it in stretches (so that a progress
callback can report the simulated time) and assembles a :class:`ColumnResult`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from pbxmat.array_copy import copy_vector
from pbxmat.dropweight.apparatus import Apparatus
from pbxmat.dropweight.chain import (
    Chain,
    accelerations,
    close_gaps,
    forces,
    merge,
    new_chain,
    pillar_energy,
    wall_friction_step,
)
from pbxmat.dropweight.friction import face_friction_power, wall_shear_bound
from pbxmat.dropweight.ledger import LEDGER_TERMS, ledger_from_samples
from pbxmat.dropweight.limits import MAX_DURATION, MAX_VELOCITY
from pbxmat.dropweight.result import contact_end
from pbxmat.dropweight.tablet import (
    TabletSetup,
    TabletState,
    example_calls,
    new_tablet,
    tablet_start,
    tablet_step,
)
from pbxmat.errors import InputError, SolverError
from pbxmat.kernel_cache import CompileStep, compile_step, internal
from pbxmat.kernel_status import FRICTION_FAILED, SAMPLES_FULL
from pbxmat.material.elastic import ElasticTablet
from pbxmat.material.model import MaterialModel
from pbxmat.material.state import (
    I_C,
    I_DAMAGE,
    I_P,
    I_TB,
    I_WAVE,
    I_YM,
    STATE_SIZE,
)
from pbxmat.material.update import (
    IMPLICIT,
    INFO_VERSION,
    SUBSTEPS,
    UPDATES,
    Points,
    make_material,
    raise_update_failure,
)
from pbxmat.parameters import Parameters

if TYPE_CHECKING:
    from pbxmat.dropweight.points import PointHistory, PointSpec

Array = NDArray[np.float64]
CELL_FIELDS = ("eps_zz", "eps_rr", "sigma_zz", "sigma_rr", "pressure", "von_mises", "p_w", "Y_M",
               "damage", "crack_radius", "T_bulk", "z")
NODE_FIELDS = ("v", "w", "tau_wall")
#: default sampling interval of the column's histories [s]
COLUMN_SAMPLE_INTERVAL = 0.05e-6
#: default steps per material update of the multirate tablet update (docs/dropweight.md)
MATERIAL_EVERY = 4
#: columns of the raw energy samples: kinetic energies, pillar and sleeve energy, then the
#: integrated terms (``LEDGER_INTEGRALS`` of pbxmat.dropweight.ledger)
ENERGY_COLUMNS = ("KE_hammer", "KE_column", "E_el_pillars", "E_sleeve", "W_ve", "W_p", "W_cr",
                  "W_friction_wall", "W_contact", "W_friction_face", "W_tablet_stress")
_W_VE, _W_P, _W_CR, _W_FW, _W_CONTACT, _W_FF, _W_TS = range(7)
#: slots of ColumnState.clock
_TIME, _NEXT_SAMPLE, _C_TAB, _WAVE_VERSION, _STEPS, _SAMPLES, _ERR, _ERR_TIME = range(8)


@dataclass
class ColumnResult:
    """Sampled histories of one column run (SI units; depth z and w, v positive downward).

    Attributes
    ----------
    time : (nt,) sample times [s]
    cells : dict of (nt, n) arrays per cell: eps_zz, eps_rr [-], sigma_zz, sigma_rr, pressure,
        von_mises, p_w (sleeve pressure), Y_M [Pa], damage [-], crack_radius [m], T_bulk [K],
        z (current cell-centre depth) [m]
    nodes : dict of (nt, n + 1) arrays per tablet node: v [m/s], w [m], tau_wall [Pa] (the wall
        shear applied there, signed with v)
    hammer : dict of (nt,) arrays: force [N] (contact force, compression positive),
        velocity [m/s], displacement [m]
    energy : dict of (nt,) arrays: the ledger rows of ``pbxmat.dropweight.ledger``
    z0_cells, z0_nodes : reference depths [m]
    EK : initial hammer energy [J]
    velocity : impact velocity [m/s]
    contact_time : end of the main contact pulse [s]: the first time after the peak hammer force
        that the hammer leaves the pillar (None if it is still in contact at the end); a rigid
        hammer may leave the pillar briefly before, when the pillar's reflected wave returns
    steps : number of time steps
    substeps : number of extra material subcycles taken
    implicit_steps : number of cell updates whose plastic flow was backward Euler (where the
        overstress law was too stiff for forward Euler; docs/model.md, "Stiff plastic flow in
        the explicit update")
    material_updates : number of material-state updates (as many as steps with
        ``material_every = 1``; about steps / material_every otherwise)
    pillar_cells : cells per pillar (0 for rigid pillars)
    apparatus : the Apparatus
    """

    time: Array
    cells: dict[str, Array]
    nodes: dict[str, Array]
    hammer: dict[str, Array]
    energy: dict[str, Array]
    z0_cells: Array
    z0_nodes: Array
    EK: float
    velocity: float
    contact_time: float | None
    steps: int
    substeps: int
    implicit_steps: int
    material_updates: int
    pillar_cells: int
    apparatus: Apparatus
    model: str = "column"

    @property
    def ledger_terms(self) -> tuple[str, ...]:
        return LEDGER_TERMS

    @property
    def stats(self) -> dict[str, Any]:
        """The column's settings and counts (summary.json keys)."""
        return {"model": self.model, "cells": int(self.z0_cells.size),
                "pillar_cells": self.pillar_cells, "steps": self.steps}

    def point_history(self, name: str, spec: PointSpec, params: Parameters) -> PointHistory:
        """The history of one monitored point (``pbxmat.dropweight.points``)."""
        from pbxmat.dropweight.points import column_point_history

        return column_point_history(self, name, spec, params)

    def write_model_outputs(self, directory: Path, interval: float,
                            marks: dict[str, float]) -> None:
        """column.csv (per cell and time every ``interval`` [s]) and the z-t maps of pressure
        and damage; the column marks no extra times."""
        from pbxmat.dropweight.figures import zt_maps
        from pbxmat.dropweight.run import column_table

        column_table(self, interval).to_csv(directory / "column.csv", index=False)
        zt_maps(self, directory)


class ColumnSetup(NamedTuple):
    """Constants of the time loop: duration, cfl, sample interval [s], cell height h [m],
    tablet density [kg/m^3], the steel cells' step limit [s], the cell volume [m^3] and side
    area [m^2], the tributary side area per node (n + 1,) [m^2], the friction constants
    (v_ref [m/s], mu_wall, mu_face, m_f, alpha_p [-]), k_sleeve [Pa/m], R_tab [m] and the
    clearance g [m]."""

    duration: float
    cfl: float
    sample_interval: float
    h: float
    rho_tab: float
    dt_limit_steel: float
    V_cell: float
    side: float
    trib: np.ndarray
    v_ref: float
    mu_wall: float
    mu_face: float
    m_f: float
    alpha_p: float
    k_s: float
    R_tab: float
    clearance: float


class ColumnState(NamedTuple):
    """The resumable state of the time loop and its samples.

    w, v, acc (n_nodes,) [m, m/s, m/s^2]; lam (P,) contact forces [N]; tau_nodes (n + 1,) [Pa];
    integrals (7,) the ledger's integrated terms [J]; clock (8,) time [s], next sample time [s],
    tablet wave speed [m/s], the tablet info version it belongs to, steps, samples, error code
    and its time; work buffers; and the samples: time (ns,), sigma and eps (ns, n, 6), p_w, Y_M,
    damage, crack_radius, T_bulk (ns, n), v, w, tau_wall (ns, n + 1), force, velocity,
    displacement (ns,), energy (ns, 11) (``ENERGY_COLUMNS``).
    """

    w: np.ndarray
    v: np.ndarray
    acc: np.ndarray
    lam: np.ndarray
    f: np.ndarray
    tau_nodes: np.ndarray
    integrals: np.ndarray
    clock: np.ndarray
    work: np.ndarray
    diss: np.ndarray
    bound: np.ndarray
    s_time: np.ndarray
    s_sigma: np.ndarray
    s_eps: np.ndarray
    s_p_w: np.ndarray
    s_Y_M: np.ndarray
    s_damage: np.ndarray
    s_crack: np.ndarray
    s_T_bulk: np.ndarray
    s_v: np.ndarray
    s_w: np.ndarray
    s_tau: np.ndarray
    s_force: np.ndarray
    s_velocity: np.ndarray
    s_displacement: np.ndarray
    s_energy: np.ndarray


def _new_state(chain: Chain, cells: int, samples: int) -> ColumnState:
    nodes = chain.m.size
    P = chain.pairs.shape[0]
    return ColumnState(
        w=np.zeros(nodes), v=np.zeros(nodes), acc=np.zeros(nodes), lam=np.zeros(P),
        f=np.zeros(nodes), tau_nodes=np.zeros(cells + 1), integrals=np.zeros(7),
        clock=np.zeros(8), work=np.zeros(cells), diss=np.zeros((cells, 3)),
        bound=np.zeros(cells), s_time=np.zeros(samples), s_sigma=np.zeros((samples, cells, 6)),
        s_eps=np.zeros((samples, cells, 6)), s_p_w=np.zeros((samples, cells)),
        s_Y_M=np.zeros((samples, cells)), s_damage=np.zeros((samples, cells)),
        s_crack=np.zeros((samples, cells)), s_T_bulk=np.zeros((samples, cells)),
        s_v=np.zeros((samples, cells + 1)), s_w=np.zeros((samples, cells + 1)),
        s_tau=np.zeros((samples, cells + 1)), s_force=np.zeros(samples),
        s_velocity=np.zeros(samples), s_displacement=np.zeros(samples),
        s_energy=np.zeros((samples, len(ENERGY_COLUMNS))))


@internal
def _sleeve_pressure(cs: ColumnSetup, eps_rr: float) -> float:
    """p_w = k_sleeve max(R_tab eps_rr - g, 0) [Pa] (docs/model.md section 9, v3)."""
    return cs.k_s * max(cs.R_tab * eps_rr - cs.clearance, 0.0)


@njit(cache=True)
def _record(cs: ColumnSetup, c: Chain, pts: Points, st: ColumnState, time: float) -> None:
    k = int(st.clock[_SAMPLES])
    if k > 0 and st.s_time[k - 1] == time:
        return  # already recorded (a stretch of the loop ended here)
    if k >= st.s_time.size:
        st.clock[_ERR] = SAMPLES_FULL
        st.clock[_ERR_TIME] = time
        return
    n = c.cells
    t0 = c.t0
    st.s_time[k] = time
    E_sleeve = 0.0
    for j in range(n):
        copy_vector(st.s_sigma[k, j], pts.sigma[j])
        copy_vector(st.s_eps[k, j], pts.eps[j])
        p_w = _sleeve_pressure(cs, pts.eps[j, 0])
        st.s_p_w[k, j] = p_w
        E_sleeve += p_w * p_w
        st.s_Y_M[k, j] = pts.info[j, I_YM]
        st.s_damage[k, j] = pts.info[j, I_DAMAGE]
        st.s_crack[k, j] = pts.info[j, I_C]
        st.s_T_bulk[k, j] = pts.info[j, I_TB]
    for j in range(n + 1):
        st.s_v[k, j] = st.v[t0 + j]
        st.s_w[k, j] = st.w[t0 + j]
        st.s_tau[k, j] = st.tau_nodes[j]
    st.s_force[k] = st.lam[0]
    st.s_velocity[k] = st.v[0]
    st.s_displacement[k] = st.w[0]
    KE_col = 0.0
    for i in range(1, c.m.size):
        KE_col += 0.5 * c.m[i] * st.v[i] * st.v[i]
    st.s_energy[k, 0] = 0.5 * c.m[0] * st.v[0] * st.v[0]
    st.s_energy[k, 1] = KE_col
    st.s_energy[k, 2] = pillar_energy(c, st.w)
    st.s_energy[k, 3] = E_sleeve / (2.0 * cs.k_s) * cs.side
    for q in range(7):
        st.s_energy[k, 4 + q] = st.integrals[q]
    st.clock[_SAMPLES] = k + 1


@internal
def _wave_speed(pts: Points, rho: float) -> float:
    top = 0.0
    for j in range(pts.info.shape[0]):
        top = max(top, pts.info[j, I_WAVE])
    return math.sqrt(top / rho)


@njit(cache=True)
def start_column(cs: ColumnSetup, c: Chain, ts: TabletSetup, tab: TabletState,
                 st: ColumnState, velocity: float) -> None:
    """The state at impact: the hammer at ``velocity`` [m/s] merged with the pillar (the tablet
    already started, ``tablet_start``)."""
    pts = tab.points
    st.v[0] = velocity
    st.integrals[_W_CONTACT] += merge(c, 0, st.v)
    forces(c, st.w, pts.sigma[:, 2], st.f)
    accelerations(c, st.f, st.w, 0.0, st.acc, st.lam)
    st.clock[_C_TAB] = _wave_speed(pts, cs.rho_tab)
    st.clock[_WAVE_VERSION] = pts.count[INFO_VERSION]


@njit(cache=True)
def advance_column(cs: ColumnSetup, c: Chain, ts: TabletSetup, tab: TabletState,
                   st: ColumnState, t_stop: float) -> None:
    """Run the time loop (module docstring) until the simulated time reaches ``t_stop`` or the
    duration [s], recording a sample at the first step past each multiple of the sample
    interval; a failure stops it with the error code and its time in ``st.clock``."""
    n = c.cells
    t0 = c.t0
    eps_zz = np.empty(n)
    pts = tab.points
    while True:
        time = st.clock[_TIME]
        if time >= st.clock[_NEXT_SAMPLE] - 1e-15:
            _record(cs, c, pts, st, time)
            st.clock[_NEXT_SAMPLE] += cs.sample_interval
        if time >= cs.duration or time >= t_stop or st.clock[_ERR] != 0.0:
            return
        if pts.count[INFO_VERSION] != st.clock[_WAVE_VERSION]:
            st.clock[_WAVE_VERSION] = pts.count[INFO_VERSION]
            st.clock[_C_TAB] = _wave_speed(pts, cs.rho_tab)
        dt = cs.cfl * min(cs.h / st.clock[_C_TAB], cs.dt_limit_steel)
        for i in range(st.v.size):
            st.v[i] += 0.5 * dt * st.acc[i]
            st.w[i] += dt * st.v[i]
        sz_top = pts.sigma[0, 2]
        sz_bottom = pts.sigma[n - 1, 2]
        for j in range(n):
            eps_zz[j] = (st.w[t0 + j + 1] - st.w[t0 + j]) / cs.h
        tablet_step(ts, tab, eps_zz, dt, time, st.work, st.diss)
        if pts.err[0] != 0.0:
            st.clock[_ERR] = pts.err[0]
            st.clock[_ERR_TIME] = pts.err[2]
            return
        st.integrals[_W_TS] += cs.V_cell * st.work.sum()
        for q in range(3):
            st.integrals[q] += cs.V_cell * st.diss[:, q].sum()
        face = face_friction_power(0.5 * (sz_top + pts.sigma[0, 2]), pts.D[0, 0], cs.R_tab,
                                   pts.info[0, I_YM], pts.info[0, I_P], cs.alpha_p,
                                   cs.mu_face, cs.m_f)
        face += face_friction_power(0.5 * (sz_bottom + pts.sigma[n - 1, 2]), pts.D[n - 1, 0],
                                    cs.R_tab, pts.info[n - 1, I_YM], pts.info[n - 1, I_P],
                                    cs.alpha_p, cs.mu_face, cs.m_f)
        st.integrals[_W_FF] += dt * face
        forces(c, st.w, pts.sigma[:, 2], st.f)
        accelerations(c, st.f, st.w, time + dt, st.acc, st.lam)
        for i in range(st.v.size):
            st.v[i] += 0.5 * dt * st.acc[i]
        if cs.mu_wall > 0.0:
            for j in range(n):
                st.bound[j] = wall_shear_bound(_sleeve_pressure(cs, pts.eps[j, 0]),
                                               pts.info[j, I_YM], pts.info[j, I_P], cs.alpha_p,
                                               cs.mu_wall, cs.m_f)
            lost, ok = wall_friction_step(c, st.v, st.bound, cs.trib, cs.v_ref, dt,
                                          st.tau_nodes)
            if not ok:
                st.clock[_ERR] = FRICTION_FAILED
                st.clock[_ERR_TIME] = time
                return
            st.integrals[_W_FW] += lost
        lost, merged = close_gaps(c, st.w, st.v)
        if merged:
            st.integrals[_W_CONTACT] += lost
            accelerations(c, st.f, st.w, time + dt, st.acc, st.lam)
        st.clock[_TIME] = time + dt
        st.clock[_STEPS] += 1


def check_range(name: str, value: float, lo: float, hi: float, unit: str) -> None:
    """One InputError line unless lo < value <= hi (finite)."""
    if not (math.isfinite(value) and lo < value <= hi):
        raise InputError(f"{name} = {value!r}: allowed {lo:g} < {name} <= {hi:g} [{unit}]")


def _cell_histories(st: ColumnState, k: int, z0_cells: Array) -> dict[str, Array]:
    """The (nt, n) histories of CELL_FIELDS from the raw samples: stress and strain (n, 6),
    p_w and the info fields per sample, and the tablet node displacements w (n + 1) for the
    cell-centre depth z."""
    sig = st.s_sigma[:k]
    eps = st.s_eps[:k]
    w = st.s_w[:k]
    dev = sig - sig[:, :, :3].mean(axis=2, keepdims=True) * np.array([1, 1, 1, 0, 0, 0.0])
    vm = np.sqrt(1.5 * np.maximum((dev[..., :3] ** 2).sum(-1) + 2 * (dev[..., 3:] ** 2).sum(-1),
                                  0.0))
    fields = {"eps_zz": eps[:, :, 2], "eps_rr": eps[:, :, 0], "sigma_zz": sig[:, :, 2],
              "sigma_rr": sig[:, :, 0], "pressure": 0.0 - sig[:, :, :3].mean(axis=2),
              "von_mises": vm, "z": z0_cells + 0.5 * (w[:, 1:] + w[:, :-1]),
              "p_w": st.s_p_w[:k], "Y_M": st.s_Y_M[:k], "damage": st.s_damage[:k],
              "crack_radius": st.s_crack[:k], "T_bulk": st.s_T_bulk[:k]}
    return {key: np.ascontiguousarray(fields[key]) for key in CELL_FIELDS}


def _tablet(params: Parameters, app: Apparatus, model: ElasticTablet | None, cells: int,
            material_every: int, one_pass: bool) -> tuple[TabletSetup, TabletState]:
    """The tablet's constants and arrays of a column run, before ``tablet_start``."""
    setup = TabletSetup(material=make_material(params, model), kR=app.k_sleeve * app.R_tab,
                        gap_strain=params.apparatus.clearance / app.R_tab,
                        material_every=material_every, one_pass=one_pass)
    y0 = MaterialModel(params).initial_state(cells) if model is None else \
        np.zeros((cells, STATE_SIZE))
    return setup, new_tablet(y0)


def _time_loop(params: Parameters, app: Apparatus, cells: int, duration: float, cfl: float,
               sample_interval: float, rigid_pillars: bool, pillar_cells: int | None,
               c_tab0: float) -> tuple[ColumnSetup, Chain, ColumnState]:
    """The time loop's constants, chain and state of a column run whose tablet starts with the
    wave speed c_tab0 [m/s] (the arguments of ``simulate_column``, checked there)."""
    rho = float(params.elastic.rho0)
    fr = params.friction
    h = app.H_tab / cells
    c_st = app.steel_bar_speed
    if rigid_pillars:
        n_p = 0
    elif pillar_cells is not None:
        n_p = int(pillar_cells)
    else:
        n_p = max(1, math.ceil(app.H_pillar / (h * c_st / c_tab0)))
    chain = new_chain(app.M_hammer, app.rho_st, app.E_st, app.H_pillar, app.area, rho,
                      app.H_tab, cells, n_p)
    side = 2.0 * math.pi * app.R_tab * h
    trib = np.full(cells + 1, side)
    trib[[0, -1]] *= 0.5
    cs = ColumnSetup(duration=float(duration), cfl=float(cfl),
                     sample_interval=float(sample_interval), h=h, rho_tab=rho,
                     dt_limit_steel=(app.H_pillar / n_p / c_st) if n_p else math.inf,
                     V_cell=app.area * h, side=side, trib=trib, v_ref=fr.v_ref,
                     mu_wall=fr.mu_wall, mu_face=fr.mu_face, m_f=fr.m_f,
                     alpha_p=params.plasticity.alpha_p, k_s=app.k_sleeve, R_tab=app.R_tab,
                     clearance=params.apparatus.clearance)
    # samples: one per interval, and a margin for steps longer than the interval (the step
    # is at most cfl h / c_tab; the wave speed can fall to about half its initial value)
    samples = int(duration / sample_interval) + 3 + int(4.0 * cfl * h / c_tab0 / sample_interval)
    return cs, chain, _new_state(chain, cells, samples)


#: tablet cells of the example arguments of the compile-only entries (the kernels' argument
#: types do not depend on the number)
_EXAMPLE_CELLS = 4


def _example_arguments(params: Parameters) -> tuple[TabletSetup, TabletState, ColumnSetup,
                                                    Chain, ColumnState]:
    """Arguments of the column's kernels of the types ``simulate_column`` passes them (the PBX
    tablet; the wave speed, which only sizes the arrays, the steel's)."""
    app = Apparatus.from_params(params)
    setup, tab = _tablet(params, app, None, _EXAMPLE_CELLS, MATERIAL_EVERY, True)
    cs, chain, st = _time_loop(params, app, _EXAMPLE_CELLS, 10e-6, 0.8, COLUMN_SAMPLE_INTERVAL,
                               False, None, app.steel_bar_speed)
    return setup, tab, cs, chain, st


def compile_plan(params: Parameters) -> tuple[tuple[CompileStep, ...],
                                               tuple[CompileStep, ...]]:
    """The column's cold compile in two processes (``pbxmat.dropweight.warm_up``): the kernels
    of a column run for the argument types ``simulate_column`` passes them, built without
    running them, in two lists of steps, one per process.

    The first compiles the material kernels the others call (the state terms, the rates, the
    implicit plastic step, the macro step's prediction and close), the full update's Euler
    step and commit, and then the time loop ``advance_column``, whose own typing, lowering
    and LLVM passes (a third of this process's time) no other process can share; the second
    meanwhile compiles what only the time loop calls (its samples, the chain's and the
    friction's kernels), the stress rate and the tangent, the macro opening, the branch solve
    with the mixed-control solve under it, the tablet's and the column's start, each after
    the material kernels it calls are in the cache (``warm_up`` adds the hot spots before and
    the points' kernels after).  In the compile events measured the second's steps were done
    before the first reached the steps that wait for them, so the first's own work is the
    compile's wall time, and no kernel compiles in both processes (docs/model.md, "Compiled
    kernels").
    """
    setup, tab, cs, chain, st = _example_arguments(params)
    pts = tab.points
    calls = example_calls(setup, tab, st.work, st.diss)
    sigma_zz = pts.sigma[:, 2]
    material = (
        compile_step("state terms", calls["terms_of"]),
        compile_step("rates", calls["rates_of"]),
        compile_step("implicit plastic step", calls["implicit_plastic_step"]),
        compile_step("macro step", calls["predict_points"], after=("stress rate",)),
        compile_step("full update", calls["euler_point"], calls["commit_update"]),
        compile_step("time loop", (advance_column, (cs, chain, setup, tab, st, 1.0)),
                     after=("chain", "macro opening", "branch solve")),
    )
    rest = (
        compile_step("chain",
                     (_record, (cs, chain, pts, st, 0.0)),
                     (face_friction_power, (sigma_zz[0], pts.D[0, 0], cs.R_tab,
                                            pts.info[0, I_YM], pts.info[0, I_P], cs.alpha_p,
                                            cs.mu_face, cs.m_f)),
                     (forces, (chain, st.w, sigma_zz, st.f)),
                     (accelerations, (chain, st.f, st.w, 1.0, st.acc, st.lam)),
                     (wall_friction_step, (chain, st.v, st.bound, cs.trib, cs.v_ref, 1.0,
                                           st.tau_nodes)),
                     (close_gaps, (chain, st.w, st.v))),
        compile_step("stress rate", calls["stress_rate_of"], calls["tangent"],
                     after=("state terms",)),
        compile_step("macro opening", calls["open_macro"], calls["invert"]),
        compile_step("branch solve", calls["branch_rate"], calls["begin_update"],
                     after=("rates",)),
        compile_step("tablet start", calls["tablet_start"]),
        compile_step("column start", (start_column, (cs, chain, setup, tab, st, 1.0))),
    )
    return material, rest


def simulate_column(params: Parameters, velocity: float, model: ElasticTablet | None = None, *,
                    cells: int = 40, duration: float = 300e-6, rigid_pillars: bool = False,
                    cfl: float = 0.8, sample_interval: float = COLUMN_SAMPLE_INTERVAL,
                    pillar_cells: int | None = None, one_pass: bool = True,
                    material_every: int = MATERIAL_EVERY,
                    progress: Callable[[float], None] | None = None) -> ColumnResult:
    """Run the drop-weight column from impact to ``duration`` (docs/model.md section 9, ledger of
    section 10).

    Parameters
    ----------
    params : Parameters
        Apparatus, steel, friction and tablet density (``params.elastic.rho0``); the tablet
        material (the PBX model of ``pbxmat.material``) unless ``model`` says otherwise.
    velocity : float
        Hammer impact velocity [m/s], 0 < v <= MAX_VELOCITY.
    model : ElasticTablet, optional
        ``ElasticTablet(params)`` gives the analytic-check tablet (exact control solve).
    cells : int
        Tablet cells, 4..2000 (docs/model.md section 9 asks for >= 40 in production runs).
    duration : float
        Simulated time [s], 0 < duration <= 5e-3.
    rigid_pillars : bool
        Replace both pillars by rigid massless ones: the hammer strikes the tablet directly and the
        tablet sits on the base (the analytic check of docs/model.md section 9).
    cfl : float
        Time step as a fraction of the smallest cell transit time, 0 < cfl <= 1.
    sample_interval : float
        Interval of the stored histories [s] (the first step past each multiple is stored).
    pillar_cells : int, optional
        Cells per pillar; default: as many as make the steel cell transit time match the tablet's.
    one_pass : bool
        One material evaluation per step (a Newton step of the control law from the previous
        tangent, the residual corrected by the next step's drift term); False iterates the
        control law to convergence every step (about twice the cost).
    material_every : int
        Multirate tablet update (with ``one_pass``), 1..64: the material state is updated once
        every ``material_every`` steps (fewer where stiffness_rate * k dt would pass
        STIFFNESS_LIMIT); in between, each step's stress follows the stress rate, exactly
        affine in D, with the tangent of the macro step's start state.  1 updates the material
        every step (docs/dropweight.md, "Multirate tablet update").
    progress : callable, optional
        Called with the simulated time [s] about every 1 % of the duration.

    Returns
    -------
    ColumnResult

    Raises
    ------
    InputError
        A setting out of range.
    SolverError
        The material state turned non-finite, or a control or friction update failed.
    """
    check_range("velocity", velocity, 0.0, MAX_VELOCITY, "m/s")
    check_range("duration", duration, 0.0, MAX_DURATION, "s")
    check_range("cfl", cfl, 0.0, 1.0, "-")
    check_range("sample_interval", sample_interval, 0.0, duration, "s")
    if not (isinstance(cells, (int, np.integer)) and 4 <= cells <= 2000):
        raise InputError(f"cells = {cells!r}: allowed 4 <= cells <= 2000 (integer)")
    if not (isinstance(material_every, (int, np.integer)) and 1 <= material_every <= 64):
        raise InputError(f"material_every = {material_every!r}: allowed 1 <= material_every <= 64 "
                         "(integer)")
    if not rigid_pillars and pillar_cells is not None and not (
            isinstance(pillar_cells, (int, np.integer)) and 1 <= pillar_cells <= 2000):
        raise InputError(f"pillar_cells = {pillar_cells!r}: allowed 1 <= pillar_cells <= 2000")
    app = Apparatus.from_params(params)
    cells = int(cells)
    setup, tab = _tablet(params, app, model, cells, int(material_every), bool(one_pass))
    tablet_start(setup, tab)
    c_tab0 = math.sqrt(float(np.max(tab.points.info[:, I_WAVE])) / float(params.elastic.rho0))
    cs, chain, st = _time_loop(params, app, cells, duration, cfl, sample_interval,
                               rigid_pillars, pillar_cells, c_tab0)
    start_column(cs, chain, setup, tab, st, float(velocity))
    stretch = duration / 100.0
    while st.clock[_TIME] < duration and st.clock[_ERR] == 0.0:
        advance_column(cs, chain, setup, tab, st, min(st.clock[_TIME] + stretch, duration))
        if progress is not None and st.clock[_ERR] == 0.0:
            progress(min(float(st.clock[_TIME]), duration))
    _raise_failure(st, tab)
    k = int(st.clock[_SAMPLES])
    z0_cells = (np.arange(cells) + 0.5) * cs.h
    z0_nodes = np.arange(cells + 1) * cs.h
    times = st.s_time[:k].copy()
    force = st.s_force[:k].copy()
    EK = app.impact_energy(velocity)
    raw = {name: st.s_energy[:k, q].copy() for q, name in enumerate(ENERGY_COLUMNS)}
    return ColumnResult(
        time=times, cells=_cell_histories(st, k, z0_cells),
        nodes={"v": st.s_v[:k].copy(), "w": st.s_w[:k].copy(), "tau_wall": st.s_tau[:k].copy()},
        hammer={"force": force, "velocity": st.s_velocity[:k].copy(),
                "displacement": st.s_displacement[:k].copy()},
        energy=ledger_from_samples(times, raw, EK), z0_cells=z0_cells, z0_nodes=z0_nodes,
        EK=EK, velocity=float(velocity),
        contact_time=contact_end(times, force, chain.releases[:chain.n_releases[0]]),
        steps=int(st.clock[_STEPS]), substeps=int(tab.points.count[SUBSTEPS]),
        implicit_steps=int(tab.points.count[IMPLICIT]),
        material_updates=int(tab.points.count[UPDATES]), pillar_cells=chain.pillar_cells,
        apparatus=app)


def _raise_failure(st: ColumnState, tab: TabletState) -> None:
    """The SolverError of a time loop that stopped on a failure (code in st.clock)."""
    code = st.clock[_ERR]
    if code == 0.0:
        return
    time = float(st.clock[_ERR_TIME])
    if code == SAMPLES_FULL:
        raise SolverError("the column's time step grew beyond the sample buffer (the tablet's "
                          "wave speed collapsed)", time_s=time, point="column")
    if code == FRICTION_FAILED:
        raise SolverError("implicit wall-friction update did not converge", time_s=time,
                          point="column", variable="node velocity")
    raise_update_failure(tab.points.err, "column cell")
