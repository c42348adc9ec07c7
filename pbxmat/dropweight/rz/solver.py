"""The explicit time loop of the r-z model (docs/model.md section 9.1): one compiled kernel
that runs the apparatus from its current state to a given time.

Velocity Verlet on the lumped masses, as the column: half kick, drift, the contacts' position
projection (``contact.project_positions``), the tablet elements' material update at their
one-point strain rates (``pbxmat.material.update.advance_points``), the element forces, the contact
forces and accelerations, the second half kick, then friction (wall and faces) and the
projection of the wall's relative radial velocity.  dt = cfl * min over the elements of
(their step-limit factor / longitudinal wave speed), the tablet's from the current
``wave_modulus`` K_t + 4 G_eff / 3.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from pbxmat.dropweight.rz.contact import (
    Contacts,
    Friction,
    constrain_accelerations,
    face_friction,
    project_positions,
    project_wall_velocities,
    wall_friction,
)
from pbxmat.dropweight.rz.element import (
    add_element_force,
    element_rate,
    hourglass_rate,
    steel_forces,
)
from pbxmat.kernel_cache import internal
from pbxmat.kernel_status import FRICTION_FAILED, NODES_NON_FINITE, SAMPLES_FULL
from pbxmat.material.state import (
    I_A,
    I_C,
    I_DAMAGE,
    I_LOCK,
    I_P,
    I_TB,
    I_TYPE,
    I_WAVE,
    I_YM,
)
from pbxmat.material.update import INFO_VERSION, Material, Points, advance_points

#: slots of RZState.clock
TIME, NEXT_SAMPLE, DT_TABLET, WAVE_VERSION, STEPS, SAMPLES, ERR, ERR_TIME, ERR_WHERE = range(9)
#: integrals: W_ve, W_p, W_cr, W_friction_wall, W_contact, W_friction_face, W_tablet_stress
W_VE, W_P, W_CR, W_FW, W_CONTACT, W_FF, W_TS = range(7)
#: element info fields sampled beside stress and strain (``INFO_FIELDS`` of result.py)
SAMPLED_INFO = (I_DAMAGE, I_C, I_TB, I_TYPE, I_YM, I_LOCK)
#: energy sample columns (``pbxmat.dropweight.column.ENERGY_COLUMNS`` order)
N_ENERGY = 11


class Setup(NamedTuple):
    """Constants of the loop: X (n, 2) reference coordinates [m]; m (n,) masses [kg]; axis
    (n,) bool (r = 0: no radial motion); M hammer mass [kg]; the tablet elements t_* and the
    steel elements s_* (conn, dr, dz, rc, vol, hg, body); steel Lame constants [Pa]; kappa;
    the tablet's step-limit factors t_lim (n_t,) [m] and reference density [kg/m^3]; the steel
    step limit [s]; cfl; duration, sample interval [s]; friction constants; the material
    update's steps per update ``every`` (``pbxmat.material.update``)."""

    X: np.ndarray
    m: np.ndarray
    axis: np.ndarray
    M: float
    t_conn: np.ndarray
    t_dr: np.ndarray
    t_dz: np.ndarray
    t_rc: np.ndarray
    t_vol: np.ndarray
    t_hg: np.ndarray
    s_conn: np.ndarray
    s_dr: np.ndarray
    s_dz: np.ndarray
    s_rc: np.ndarray
    s_vol: np.ndarray
    s_hg: np.ndarray
    s_body: np.ndarray
    lam_st: float
    mu_st: float
    kappa: float
    t_lim: np.ndarray
    rho_tab: float
    dt_steel: float
    cfl: float
    duration: float
    sample_interval: float
    friction: Friction
    every: int


class State(NamedTuple):
    """The resumable state and the samples.

    u, v, a, f (n, 2) [m, m/s, m/s^2, N]; ham (4,) the hammer's displacement, velocity,
    acceleration and contact force; Q (n_t, 2) the tablet's hourglass forces [N]; D (n_t, 6)
    work buffer; work (n_t,), diss (n_t, 3) the last step's densities [J/m^3]; energy (4,)
    strain energy per body [J]; integrals (7,) [J]; clock (9,).  Samples (ns, ...): time;
    sigma, eps (ns, n_t, 6); info (ns, n_t, len(SAMPLED_INFO)); wall (ns, W, 4) p_w [Pa],
    tau_wall [Pa], sliding speed [m/s], current radius [m]; face (ns, P, 3) normal pressure,
    tau_face [Pa], radial sliding speed [m/s]; hammer (ns, 3) force, velocity, displacement;
    s_energy (ns, 11).
    """

    u: np.ndarray
    v: np.ndarray
    a: np.ndarray
    f: np.ndarray
    ham: np.ndarray
    Q: np.ndarray
    D: np.ndarray
    work: np.ndarray
    diss: np.ndarray
    energy: np.ndarray
    integrals: np.ndarray
    clock: np.ndarray
    s_time: np.ndarray
    s_sigma: np.ndarray
    s_eps: np.ndarray
    s_info: np.ndarray
    s_wall: np.ndarray
    s_face: np.ndarray
    s_hammer: np.ndarray
    s_energy: np.ndarray


def new_state(n_nodes: int, n_tab: int, n_wall: int, n_face: int, samples: int) -> State:
    """Zeroed arrays of the loop for ``samples`` samples."""
    return State(
        u=np.zeros((n_nodes, 2)), v=np.zeros((n_nodes, 2)), a=np.zeros((n_nodes, 2)),
        f=np.zeros((n_nodes, 2)), ham=np.zeros(4), Q=np.zeros((n_tab, 2)),
        D=np.zeros((n_tab, 6)), work=np.zeros(n_tab), diss=np.zeros((n_tab, 3)),
        energy=np.zeros(4), integrals=np.zeros(7), clock=np.zeros(9),
        s_time=np.zeros(samples), s_sigma=np.zeros((samples, n_tab, 6)),
        s_eps=np.zeros((samples, n_tab, 6)),
        s_info=np.zeros((samples, n_tab, len(SAMPLED_INFO))),
        s_wall=np.zeros((samples, n_wall, 4)), s_face=np.zeros((samples, n_face, 3)),
        s_hammer=np.zeros((samples, 3)), s_energy=np.zeros((samples, N_ENERGY)))


@internal
def _tablet_limit(cs: Setup, t: Points) -> float:
    """min over the tablet elements of step-limit factor / wave speed [s]."""
    best = np.inf
    for e in range(cs.t_lim.size):
        best = min(best, cs.t_lim[e] / math.sqrt(t.info[e, I_WAVE] / cs.rho_tab))
    return best


@internal
def _forces(cs: Setup, t: Points, st: State) -> None:
    """Element forces f from the displacements (steel) and the tablet's stresses and hourglass
    forces; the steel strain energy per body into st.energy."""
    st.f[:] = 0.0
    st.energy[:] = 0.0
    steel_forces(cs.s_conn, cs.s_dr, cs.s_dz, cs.s_rc, cs.s_vol, cs.s_hg, cs.s_body, cs.lam_st,
                 cs.mu_st, cs.kappa, st.u, st.f, st.energy)
    for e in range(cs.t_conn.shape[0]):
        add_element_force(cs.t_conn, e, cs.t_dr[e], cs.t_dz[e], cs.t_rc[e], cs.t_vol[e],
                          t.sigma[e], st.Q[e, 0], st.Q[e, 1], st.f)


@internal
def _accelerations(cs: Setup, c: Contacts, st: State, time: float) -> None:
    for n in range(cs.m.size):
        st.a[n, 0] = 0.0 if cs.axis[n] else st.f[n, 0] / cs.m[n]
        st.a[n, 1] = st.f[n, 1] / cs.m[n]
    constrain_accelerations(c, cs.m, cs.M, st.f, st.a, st.ham, time)


@njit(cache=True)
def _record(cs: Setup, c: Contacts, t: Points, st: State, time: float) -> None:
    k = int(st.clock[SAMPLES])
    if k > 0 and st.s_time[k - 1] == time:
        return
    if k >= st.s_time.size:
        st.clock[ERR] = SAMPLES_FULL
        st.clock[ERR_TIME] = time
        return
    st.s_time[k] = time
    st.s_sigma[k] = t.sigma
    st.s_eps[k] = t.eps
    for e in range(t.sigma.shape[0]):
        for q in range(len(SAMPLED_INFO)):
            st.s_info[k, e, q] = t.info[e, SAMPLED_INFO[q]]
    for w in range(c.wall_nodes.size):
        s = c.wall_nodes[w]
        st.s_wall[k, w, 0] = c.lam_wall[w] / c.wall_area[w]
        st.s_wall[k, w, 1] = c.tau_wall[w]
        st.s_wall[k, w, 2] = c.slip_wall[w]
        st.s_wall[k, w, 3] = cs.X[s, 0] + st.u[s, 0]
    for p in range(c.face_tab.size):
        st.s_face[k, p, 0] = c.lam_face[p] / c.face_area[p]
        st.s_face[k, p, 1] = c.tau_face[p]
        st.s_face[k, p, 2] = c.slip_face[p]
    st.s_hammer[k, 0] = st.ham[3]
    st.s_hammer[k, 1] = st.ham[1]
    st.s_hammer[k, 2] = st.ham[0]
    ke = 0.0
    for n in range(cs.m.size):
        ke += 0.5 * cs.m[n] * (st.v[n, 0] ** 2 + st.v[n, 1] ** 2)
    st.s_energy[k, 0] = 0.5 * cs.M * st.ham[1] ** 2
    st.s_energy[k, 1] = ke
    st.s_energy[k, 2] = st.energy[1] + st.energy[2]
    st.s_energy[k, 3] = st.energy[3]
    for q in range(7):
        st.s_energy[k, 4 + q] = st.integrals[q]
    st.clock[SAMPLES] = k + 1


@njit(cache=True)
def _kinetic(cs: Setup, st: State) -> float:
    ke = 0.5 * cs.M * st.ham[1] ** 2
    for n in range(cs.m.size):
        ke += 0.5 * cs.m[n] * (st.v[n, 0] ** 2 + st.v[n, 1] ** 2)
    return ke


@njit(cache=True)
def start(cs: Setup, c: Contacts, ps: Material, t: Points, st: State,
          velocity: float) -> None:
    """The state at impact: the hammer at ``velocity`` [m/s] on its face (merged with the
    nodes in contact, momentum conserved; the kinetic energy lost is W_contact)."""
    st.ham[1] = velocity
    before = _kinetic(cs, st)
    for i in range(c.hammer_nodes.size):
        c.ham_active[i] = True
    # the merge: the hammer and its nodes take their common momentum
    total = cs.M
    for i in range(c.hammer_nodes.size):
        total += cs.m[c.hammer_nodes[i]]
    common = cs.M * velocity / total
    st.ham[1] = common
    for i in range(c.hammer_nodes.size):
        st.v[c.hammer_nodes[i], 1] = common
    st.integrals[W_CONTACT] += before - _kinetic(cs, st)
    _forces(cs, t, st)
    _accelerations(cs, c, st, 0.0)
    st.clock[DT_TABLET] = _tablet_limit(cs, t)
    st.clock[WAVE_VERSION] = t.count[INFO_VERSION]


@njit(cache=True)
def advance(cs: Setup, c: Contacts, ps: Material, t: Points, st: State,
            t_stop: float) -> None:
    """Run the loop (module docstring) until ``t_stop`` or the duration [s], recording a sample
    at the first step past each multiple of the sample interval; a failure stops it with the
    error code, its time and where (element or node) in st.clock."""
    n_t = cs.t_conn.shape[0]
    fr = cs.friction
    while True:
        time = st.clock[TIME]
        if time >= st.clock[NEXT_SAMPLE] - 1e-15:
            _record(cs, c, t, st, time)
            st.clock[NEXT_SAMPLE] += cs.sample_interval
        if time >= cs.duration or time >= t_stop or st.clock[ERR] != 0.0:
            return
        if t.count[INFO_VERSION] != st.clock[WAVE_VERSION]:
            st.clock[WAVE_VERSION] = t.count[INFO_VERSION]
            st.clock[DT_TABLET] = _tablet_limit(cs, t)
        dt = cs.cfl * min(st.clock[DT_TABLET], cs.dt_steel)
        # half kick and drift
        for n in range(cs.m.size):
            for d in range(2):
                st.v[n, d] += 0.5 * dt * st.a[n, d]
                st.u[n, d] += dt * st.v[n, d]
        st.ham[1] += 0.5 * dt * st.ham[2]
        st.ham[0] += dt * st.ham[1]
        before = _kinetic(cs, st)
        project_positions(c, cs.X, cs.m, cs.M, st.u, st.v, st.ham, dt)
        st.integrals[W_CONTACT] += before - _kinetic(cs, st)
        # the tablet: strain rates at the half step, material update, hourglass forces
        for e in range(n_t):
            element_rate(cs.t_conn, e, cs.t_dr[e], cs.t_dz[e], cs.t_rc[e], st.v, st.D[e])
        advance_points(ps, t, st.D, dt, time, cs.every, st.work, st.diss)
        if t.err[0] != 0.0:
            st.clock[ERR] = t.err[0]
            st.clock[ERR_TIME] = t.err[2]
            st.clock[ERR_WHERE] = t.err[1]
            return
        work = 0.0
        for e in range(n_t):
            qr, qz = hourglass_rate(cs.t_conn, e, st.v)
            G = 0.5 * t.info[e, I_A]
            dQr = cs.kappa * G * (cs.t_hg[e, 0, 0] * qr + cs.t_hg[e, 0, 1] * qz) * dt
            dQz = cs.kappa * G * (cs.t_hg[e, 1, 0] * qr + cs.t_hg[e, 1, 1] * qz) * dt
            work += cs.t_vol[e] * st.work[e] + dt * ((st.Q[e, 0] + 0.5 * dQr) * qr
                                                     + (st.Q[e, 1] + 0.5 * dQz) * qz)
            st.Q[e, 0] += dQr
            st.Q[e, 1] += dQz
            for q in range(3):
                st.integrals[q] += cs.t_vol[e] * st.diss[e, q]
        st.integrals[W_TS] += work
        _forces(cs, t, st)
        _accelerations(cs, c, st, time + dt)
        for n in range(cs.m.size):
            for d in range(2):
                st.v[n, d] += 0.5 * dt * st.a[n, d]
        st.ham[1] += 0.5 * dt * st.ham[2]
        lost, ok = wall_friction(c, fr, cs.m, cs.M, st.v, st.ham, t.info, I_YM, I_P, dt)
        st.integrals[W_FW] += lost
        if ok:
            lost, ok = face_friction(c, fr, cs.m, cs.X, st.v, t.info, I_YM, I_P, dt)
            st.integrals[W_FF] += lost
        if not ok:
            st.clock[ERR] = FRICTION_FAILED
            st.clock[ERR_TIME] = time
            return
        before = _kinetic(cs, st)
        project_wall_velocities(c, cs.m, st.v)
        st.integrals[W_CONTACT] += before - _kinetic(cs, st)
        if not (math.isfinite(st.ham[1]) and math.isfinite(st.v.sum())):
            st.clock[ERR] = NODES_NON_FINITE
            st.clock[ERR_TIME] = time
            return
        st.clock[TIME] = time + dt
        st.clock[STEPS] += 1
