"""Explicit update of n material points at given strain rates: the material layer of the
drop-weight models (docs/dropweight.md, "Material update of the tablet").

A drop-weight model holds its tablet's material points in a :class:`Points` and advances them by
its time step at their strain rates:

    m = make_material(params)             # or make_material(params, ElasticTablet(params))
    pts = new_points(MaterialModel(params).initial_state(n))
    start_points(m, pts)                  # stress, strain, state terms and rates info of y0
    for each step:
        advance_points(m, pts, D, dt, time, every, work, diss)
        if pts.err[0]:
            raise_update_failure(pts.err, "element")

Contract of :func:`advance_points`
----------------------------------
m : :class:`Material`, the kind PBX (the model of docs/model.md sections 1-6 and 8, constants
    ``K``) or ELASTIC (the linear-elastic material of the analytic checks, constants ``Ke``).
D : (n, 6) strain rate of each point over the step [1/s], Voigt order (xx, yy, zz, yz, xz, xy)
    with tensor shear components (D_xz = (dv_x/dz + dv_z/dx) / 2).  Every component is imposed.
    An axisymmetric element maps (rr, tt, zz, rz) to (xx, yy, zz, xz) with yz = xy = 0 (the
    material is isotropic and knows no geometry).
dt, time : step and the time at its start [s] (time only labels a failure).
every : steps per material update (1: every step; > 1: multirate, below).
work : (n,) out, the step's stress work density [J/m^3], trapezoidal,
    dt sum_k w_k (sigma_k(t) + sigma_k(t + dt)) / 2 D_k with w_k = 1 for the normal and 2 for
    the shear components (so that V times it is the work the model's nodes did on the point).
diss : (n, 3) out, the step's dissipated densities W_ve, W_p, W_cr times dt [J/m^3]
    (docs/model.md sections 2 and 4; the rates of the state the update started from).
After the call ``pts.sigma`` (n, 6) is the Cauchy stress at t + dt [Pa] (tension positive),
``pts.eps`` the small strain [-], ``pts.D`` the step's D, and ``pts.info`` (n, INFO_SIZE) the
derived quantities (``INFO_LAYOUT``: pressure, Y_M, wave_modulus for a CFL step, damage, T_bulk,
...) of the state the last material update started from; ``pts.count[INFO_VERSION]`` changes
whenever ``pts.info`` does.  ``pts.count[UPDATES]`` counts the material updates and
``pts.count[SUBSTEPS]`` the extra subcycles.
Errors : ``pts.err`` = (code, point, time [s]) of the first failure, 0 while there is none;
    codes of ``pbxmat.kernel_status``: NON_FINITE (a state or stress turned non-finite) and
    TOO_STIFF (a point would need more than MAX_SUBSTEPS subcycles: a runaway material rate).
    The call returns at once and the points are not advanced past the failure: stop there
    (:func:`raise_update_failure` gives the SolverError).

Update modes
------------
- Full update: per point one forward-Euler step of the state, y(t + dt) = y + dt ydot(y, D)
  (:func:`euler_point`).  Where a point's stiffness rate (info ``stiffness_rate``: the fastest
  rate of its state) times dt exceeds STIFFNESS_LIMIT, the point takes k substeps of dt / k at
  the same D, k the largest ceil(stiffness_rate dt / STIFFNESS_LIMIT) over the points.
- Multirate (every > 1): a macro step of up to ``every`` steps (fewer where
  stiffness_rate k dt would pass STIFFNESS_LIMIT) in which each step's stress follows the stress
  rate sigma_dot = r0 + T D, exactly affine in D at the macro step's start state (T its tangent,
  r0 its D-free part), and the state is updated once when the macro step closes, by one
  forward-Euler step from its start state with the mean strain rate of its steps.

A caller under mixed control (the column: axial strain and sleeve stresses imposed) solves each
point's D itself, from the tangent (``pbxmat.material.model.tangent``) and the stress rate in
``pts.info`` or by an iterating control solve, and calls the kernels this function is made of:
:func:`begin_update`, :func:`rates_from_terms`, :func:`euler_point`, :func:`commit_update`,
:func:`open_macro` and :func:`predict_points`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from pbxmat.array_copy import copy_matrix, copy_vector
from pbxmat.errors import SolverError
from pbxmat.kernel_cache import internal
from pbxmat.kernel_status import NON_FINITE, NOT_CONVERGED, SINGULAR, TOO_STIFF
from pbxmat.material.elastic import (
    ElasticConstants,
    ElasticTablet,
    elastic_rates_at,
    elastic_state_terms,
)
from pbxmat.material.model import (
    MaterialConstants,
    MaterialModel,
    explicit_stiffness,
    plastic_stiffness,
    rates_at,
    state_terms,
    stress_rate_at,
    tangent,
)
from pbxmat.material.state import (
    I_A,
    I_DP,
    I_EPDOT,
    I_FCDOT,
    I_FSHDOT,
    I_SIGDOT,
    I_SIGE,
    I_STIFF,
    I_STRESS,
    I_WCR,
    I_WP,
    I_WVE,
    I_YM,
    INFO_SIZE,
    S_FC,
    S_STRAIN,
    STATE_SIZE,
)
from pbxmat.parameters import Parameters
from pbxmat.scratch import local_vector

#: material kinds
PBX, ELASTIC = 0, 1
#: the largest stiffness_rate * dt [-] of one forward-Euler material update: points beyond are
#: subcycled, and a multirate macro step is no longer than this allows
STIFFNESS_LIMIT = 0.5
#: the most subcycles one step may take: a point that needs more has a runaway material rate,
#: and the update stops with TOO_STIFF instead of subcycling without end
MAX_SUBSTEPS = 1000
#: slots of Points.count (IMPLICIT: the point updates whose plastic flow was backward Euler)
(UPDATES, SUBSTEPS, INFO_VERSION, MACRO_OPEN, MACRO_K, MACRO_STEPS, INFO_CURRENT,
 IMPLICIT) = range(8)
#: the rates-info slots of the plastic flow (docs/model.md sections 4 and 6): the plastic strain
#: rate D_p, the matrix plastic strain rate eps_p_dot, the plastic power and the porosity rates.
#: At a given flow direction each is proportional to eps_p_dot, and the state rate is affine in
#: them
PLASTIC_SLOTS = np.array([I_DP, I_DP + 1, I_DP + 2, I_DP + 3, I_DP + 4, I_DP + 5, I_EPDOT, I_WP,
                          I_FCDOT, I_FSHDOT])
#: their number (a constant of the kernels: the size of their scratch arrays)
PLASTIC_SIZE = int(PLASTIC_SLOTS.size)
#: the implicit plastic rate's tolerance on ln(1 + eps_p_dot / eps_dot0) between the rate taken
#: and the end state's own, and its iteration ceiling (a bracketed Illinois iteration)
PLASTIC_TOL = 1e-10
PLASTIC_MAX_ITER = 60


class Material(NamedTuple):
    """The material of the points: its kind (PBX or ELASTIC) and the constants of both kinds
    (the kernels read those of their kind)."""

    kind: int
    K: MaterialConstants
    Ke: ElasticConstants


def make_material(params: Parameters, elastic: ElasticTablet | None = None) -> Material:
    """The PBX material of a validated parameter set, or the elastic material ``elastic``."""
    Ke = (ElasticTablet(params) if elastic is None else elastic).constants
    return Material(PBX if elastic is None else ELASTIC, MaterialModel(params).constants, Ke)


class Points(NamedTuple):
    """The arrays of n material points (SI units).

    y (n, STATE_SIZE) states; terms (n, INFO_SIZE) the state terms of y; info (n, INFO_SIZE) the
    rates info of the state the last update started from, or of y after a macro step
    (``count[INFO_CURRENT]``; :func:`open_macro` leaves a point whose plastic flow is too stiff
    for forward Euler at the last update's); sigma, eps, D (n, 6) stress [Pa], strain [-],
    strain rate [1/s]; the open macro step's start strain m_eps (n, 6), tangent m_T (n, 6, 6)
    [Pa], D-free stress rate m_r0 (n, 6) [Pa/s] and dissipation rates m_diss (n, 3) [W/m^3];
    count (8,) int64 (the slots UPDATES ... IMPLICIT) and m_elapsed (1,) [s] of the open macro
    step; err (3,): code, point, time [s] of a failure.
    """

    y: np.ndarray
    terms: np.ndarray
    info: np.ndarray
    sigma: np.ndarray
    eps: np.ndarray
    D: np.ndarray
    m_eps: np.ndarray
    m_T: np.ndarray
    m_r0: np.ndarray
    m_diss: np.ndarray
    count: np.ndarray
    m_elapsed: np.ndarray
    err: np.ndarray


def new_points(y0: np.ndarray) -> Points:
    """The arrays of n points from their initial states y0 (n, STATE_SIZE); then
    :func:`start_points`."""
    n = y0.shape[0]
    return Points(
        y=np.array(y0, dtype=float), terms=np.zeros((n, INFO_SIZE)),
        info=np.zeros((n, INFO_SIZE)), sigma=np.zeros((n, 6)), eps=np.zeros((n, 6)),
        D=np.zeros((n, 6)), m_eps=np.zeros((n, 6)), m_T=np.zeros((n, 6, 6)),
        m_r0=np.zeros((n, 6)), m_diss=np.zeros((n, 3)), count=np.zeros(8, np.int64),
        m_elapsed=np.zeros(1), err=np.zeros(3))


#: False as a run-time value (an array element) for the kernels' flags: numba compiles a kernel
#: apart for each literal argument, so a literal False would compile the material's state
#: terms, the point solve and the cell update a second time beside the points' own, non-literal,
#: flags
RUNTIME_FALSE = np.zeros(1, np.bool_)


# -- the kinds' kernels ------------------------------------------------------------------------
@internal
def terms_of(m: Material, y: np.ndarray, info: np.ndarray) -> None:
    """The state terms of y into info (``state_terms`` of the kind; not burning)."""
    if m.kind == PBX:
        state_terms(y, RUNTIME_FALSE[0], m.K, info)
    else:
        elastic_state_terms(y, m.Ke, info)


@internal
def rates_of(m: Material, y: np.ndarray, info: np.ndarray, D: np.ndarray,
             ydot: np.ndarray) -> None:
    """The state rate ydot at D from the state terms in info, whose strain-rate slots it fills
    (``rates_at`` of the kind)."""
    if m.kind == PBX:
        rates_at(y, info, D, m.K, ydot)
    else:
        elastic_rates_at(y, info, D, m.Ke, ydot)


@internal
def stress_rate_of(m: Material, y: np.ndarray, info: np.ndarray, D: np.ndarray) -> None:
    """The stress rate at D into info's stress_rate slots (``stress_rate_at``: bit for bit the
    stress rate of the full rates)."""
    if m.kind == PBX:
        stress_rate_at(y, info, D, m.K, info[I_SIGDOT:I_SIGDOT + 6])
    else:
        elastic_rates_at(y, info, D, m.Ke, np.empty(STATE_SIZE))


@internal
def all_finite(x: np.ndarray) -> bool:
    """Every entry of x is finite."""
    for v in x.ravel():
        if not math.isfinite(v):
            return False
    return True


# -- one point -------------------------------------------------------------------------------
@internal
def rates_from_terms(m: Material, y: np.ndarray, terms: np.ndarray, D: np.ndarray,
                     info1: np.ndarray, ydot: np.ndarray) -> None:
    """The rates info info1 and the state rate ydot of the state y at D from its state terms."""
    copy_vector(info1, terms)
    rates_of(m, y, info1, D, ydot)


@internal
def _plastic_stiffness_of(m: Material, info: np.ndarray) -> float:
    """The plastic part of the stiffness rate [1/s] of the state whose terms are in info."""
    if m.kind != PBX:
        return 0.0
    return plastic_stiffness(0.5 * info[I_A], info[I_EPDOT], info[I_YM], m.K)


@internal
def too_stiff_for_euler(m: Material, info0: np.ndarray, terms1: np.ndarray, dt: float) -> bool:
    """Forward Euler over dt [s] cannot follow the plastic flow of a step from the state with
    terms info0 to the state with terms terms1: the overstress law's stiffness rate at either end
    times dt exceeds STIFFNESS_LIMIT."""
    return max(_plastic_stiffness_of(m, info0), _plastic_stiffness_of(m, terms1)) * dt \
        > STIFFNESS_LIMIT


@internal
def _step_at(m: Material, y: np.ndarray, D: np.ndarray, dt: float, base: np.ndarray, q: float,
             direction: np.ndarray, info1: np.ndarray, ydot: np.ndarray, y1: np.ndarray,
             terms1: np.ndarray) -> float:
    """The step from y at D with the plastic slots of ``base`` set to q times ``direction``
    (the matrix plastic strain rate q [1/s] along a given flow direction): info1, ydot, the end
    state y1 and its terms terms1; returns ln(1 + eps_p_dot(y1) / eps_dot0) - ln(1 + q /
    eps_dot0), which decreases in q and vanishes at the backward-Euler rate."""
    copy_vector(info1, base)
    for j in range(PLASTIC_SLOTS.size):
        info1[PLASTIC_SLOTS[j]] = q * direction[j]
    rates_of(m, y, info1, D, ydot)
    for k in range(STATE_SIZE):
        y1[k] = y[k] + dt * ydot[k]
    terms_of(m, y1, terms1)
    e0 = m.K.eps_dot0
    return math.log1p(terms1[I_EPDOT] / e0) - math.log1p(q / e0)


@internal
def _flow_along(m: Material, y: np.ndarray, D: np.ndarray, dt: float, base: np.ndarray,
                direction: np.ndarray, g: float, sigma_e: float, Y_M: float, floor_cap: float,
                info1: np.ndarray, ydot: np.ndarray, y1: np.ndarray, terms1: np.ndarray) -> bool:
    """The backward-Euler plastic rate of :func:`implicit_plastic_step` along ``direction``
    from the elastic trial's rate g [1/s], von Mises stress sigma_e and strength Y_M [Pa], the
    rate capped at floor_cap [1/s] (the porosity's floor); fills info1, ydot, y1, terms1 at it.
    Returns whether the porosity's floor bounds the step."""
    K = m.K
    cap = min(g, floor_cap)
    third = (direction[0] + direction[1] + direction[2]) / 3.0
    dev2 = 0.0
    for k in range(6):
        d = direction[k] - (third if k < 3 else 0.0)
        dev2 += d * d if k < 3 else 2.0 * d * d
    e_dev = math.sqrt(2.0 / 3.0 * dev2)
    x = math.log1p(g / K.eps_dot0)
    over = Y_M * K.C_JC * x / (1.0 + K.C_JC * x)
    hi = cap
    if e_dev > 0.0:
        # never past the rate that would take the trial's deviator through zero
        cap = min(cap, sigma_e / (1.5 * base[I_A] * dt * e_dev))
        hi = min(cap, over / (1.5 * base[I_A] * dt * e_dev))
    lo = 0.0
    f_lo = x
    f_hi = _step_at(m, y, D, dt, base, hi, direction, info1, ydot, y1, terms1)
    while f_hi > 0.0 and hi < cap:
        hi = min(2.0 * hi, cap)
        f_hi = _step_at(m, y, D, dt, base, hi, direction, info1, ydot, y1, terms1)
    if f_hi >= 0.0:
        # the cap (the porosity's floor, the deviator's zero) bounds the step
        return cap == floor_cap
    side = 0
    for _ in range(PLASTIC_MAX_ITER):
        q = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        f_q = _step_at(m, y, D, dt, base, q, direction, info1, ydot, y1, terms1)
        if abs(f_q) <= PLASTIC_TOL:
            return False
        if f_q > 0.0:
            lo, f_lo = q, f_q
            if side == 1:
                f_hi *= 0.5
            side = 1
        else:
            hi, f_hi = q, f_q
            if side == -1:
                f_lo *= 0.5
            side = -1
    # not met within the ceiling: the last iterate, inside the bracket, is the step
    return False


@internal
def _trial_direction(terms1: np.ndarray, direction: np.ndarray) -> float:
    """The plastic slots per unit eps_p_dot of the trial state whose terms are in terms1 into
    direction; returns the trial's eps_p_dot [1/s] (direction untouched where it is 0)."""
    g = terms1[I_EPDOT]
    if g > 0.0:
        for j in range(PLASTIC_SLOTS.size):
            direction[j] = terms1[PLASTIC_SLOTS[j]] / g
    return g


@internal
def implicit_plastic_step(m: Material, y: np.ndarray, D: np.ndarray, dt: float,
                          info1: np.ndarray, ydot: np.ndarray, y1: np.ndarray,
                          terms1: np.ndarray) -> None:
    """Redo a step of one point with its plastic flow by backward Euler in magnitude
    (docs/model.md, "Stiff plastic flow in the explicit update").

    The elastic trial (the step with the plastic slots of info1 set to zero) gives the flow
    direction, the plastic slots per unit eps_p_dot at the trial state (the elastic predictor
    and plastic corrector of a return mapping, the normal taken at the trial state).  The step's
    rate q along it is the one the end state itself flows at, eps_p_dot(y1(q)) = q, a root of a
    function that decreases in q, bracketed in [0, the trial's rate], narrowed so that the
    porosity stays above its floor and by the rate that brings the trial's deviator back to the
    static strength (the J2 estimate over / (3 G_eff dt e_dev)), and found by the Illinois
    iteration.  Where the porosity's floor bounds the step and the trial would still flow with
    its collapsible porosity gone, the step is redone along that trial's direction (no pressure
    term, no volume change; the porosity left above its floor): the collapse of the last
    collapsible porosity must not hold the deviator's flow back.  Fills info1 (the step's rates
    info, plastic slots included, as the dissipation reads it), ydot, y1 and terms1, as a
    forward-Euler step does; y, D, dt as for euler_point.
    """
    K = m.K
    base = local_vector(INFO_SIZE)
    copy_vector(base, info1)
    direction = local_vector(PLASTIC_SIZE)
    direction[:] = 0.0
    _step_at(m, y, D, dt, base, 0.0, direction, info1, ydot, y1, terms1)
    g = _trial_direction(terms1, direction)
    if not g > 0.0:
        return  # the elastic trial stays inside the yield surface: an elastic step
    porosity_rate = direction[8]
    floor_cap = math.inf
    if porosity_rate < 0.0:
        floor_cap = max(y[S_FC] - K.f_min, 0.0) / (dt * -porosity_rate)
    trial = local_vector(STATE_SIZE)
    copy_vector(trial, y1)
    if not _flow_along(m, y, D, dt, base, direction, g, terms1[I_SIGE], terms1[I_YM], floor_cap,
                       info1, ydot, y1, terms1):
        return
    trial[S_FC] = K.f_min
    dense = local_vector(INFO_SIZE)
    terms_of(m, trial, dense)
    g_dense = _trial_direction(dense, direction)
    if g_dense > 0.0:
        _flow_along(m, y, D, dt, base, direction, g_dense, dense[I_SIGE], dense[I_YM], math.inf,
                    info1, ydot, y1, terms1)


@internal
def euler_point(m: Material, y: np.ndarray, sigma: np.ndarray, D: np.ndarray, dt: float,
                info1: np.ndarray, ydot: np.ndarray, y1: np.ndarray, s1: np.ndarray,
                terms1: np.ndarray, diss: np.ndarray) -> tuple[float, bool]:
    """One forward-Euler step of one point by dt [s], its plastic flow backward Euler where
    the overstress law is too stiff for forward Euler (:func:`implicit_plastic_step`).

    From the state y (STATE_SIZE,) with stress sigma (6,) [Pa] at the strain rate D (6,) [1/s],
    info1 (INFO_SIZE,) and ydot (STATE_SIZE,) being y's rates info and state rate at D
    (:func:`rates_from_terms`, or a control solve that leaves both; the implicit step replaces
    their plastic part): fills y1, terms1 (the state terms of y1), s1 (its stress [Pa]) and diss
    (W_ve, W_p, W_cr) dt [J/m^3]; returns the step's stress work density [J/m^3] (module
    docstring) and whether the plastic flow was backward Euler.
    """
    for k in range(STATE_SIZE):
        y1[k] = y[k] + dt * ydot[k]
    terms_of(m, y1, terms1)
    implicit = too_stiff_for_euler(m, info1, terms1, dt)
    if implicit:
        implicit_plastic_step(m, y, D, dt, info1, ydot, y1, terms1)
    work = 0.0
    for k in range(6):
        s1[k] = terms1[I_STRESS + k]
        w = 0.5 * (sigma[k] + s1[k]) * D[k]
        work += w if k < 3 else 2.0 * w
    diss[0] = dt * info1[I_WVE]
    diss[1] = dt * info1[I_WP]
    diss[2] = dt * info1[I_WCR]
    return dt * work, implicit


@internal
def substeps_needed(m: Material, terms: np.ndarray, dt: float) -> int:
    """Forward-Euler substeps of dt [s] that keep the explicit stiffness rate (the state's,
    without the plastic flow, which :func:`euler_point` integrates implicitly where it is stiff)
    times the substep within STIFFNESS_LIMIT, for the state whose terms are in ``terms``."""
    rate = explicit_stiffness(m.K) if m.kind == PBX else terms[I_STIFF]
    return max(1, math.ceil(min(rate * dt / STIFFNESS_LIMIT, 1e15)))


@internal(inline=True)
def fail(pts: Points, code: int, point: int, time: float) -> None:
    """Record a failure (code of ``pbxmat.kernel_status``, point, time [s]) in pts.err."""
    pts.err[0] = code
    pts.err[1] = point
    pts.err[2] = time


@internal
def begin_update(m: Material, pts: Points, dt: float, time: float) -> int:
    """Count a full update by dt [s] and return the substeps k it takes: the most any point
    needs (``substeps_needed``; the points that need one take one step, the others k); 0, with
    TOO_STIFF and the first such point in pts.err, where a point would need more than
    MAX_SUBSTEPS."""
    k = 1
    worst = 0
    for i in range(pts.terms.shape[0]):
        n_i = substeps_needed(m, pts.terms[i], dt)
        if n_i > k:
            k = n_i
            worst = i
    pts.count[UPDATES] += 1
    if k > MAX_SUBSTEPS:
        fail(pts, TOO_STIFF, worst, time)
        return 0
    pts.count[SUBSTEPS] += k - 1
    return k


@internal
def commit_update(pts: Points, y1: np.ndarray, s1: np.ndarray, D1: np.ndarray,
                  info1: np.ndarray, terms1: np.ndarray, time: float) -> bool:
    """Take the full update's end states y1 (n, STATE_SIZE), stresses s1 (n, 6), strain rates
    D1, start rates info info1 and end state terms terms1; False (and NON_FINITE in pts.err) if a
    point's end state or stress is not finite."""
    for i in range(y1.shape[0]):
        if not (all_finite(s1[i]) and all_finite(y1[i])):
            fail(pts, NON_FINITE, i, time)
            return False
    copy_matrix(pts.y, y1)
    copy_matrix(pts.sigma, s1)
    copy_matrix(pts.eps, y1[:, S_STRAIN:S_STRAIN + 6])
    copy_matrix(pts.D, D1)
    copy_matrix(pts.info, info1)
    copy_matrix(pts.terms, terms1)
    pts.count[INFO_CURRENT] = 0
    pts.count[INFO_VERSION] += 1
    return True


# -- updates of all points -------------------------------------------------------------------
@njit(cache=True, inline="always")
def start_points(m: Material, pts: Points) -> None:
    """State terms, stress, strain and rates info (at pts.D) of the initial states."""
    for i in range(pts.y.shape[0]):
        terms_of(m, pts.y[i], pts.terms[i])
        copy_vector(pts.sigma[i], pts.terms[i, I_STRESS:I_STRESS + 6])
        copy_vector(pts.eps[i], pts.y[i, S_STRAIN:S_STRAIN + 6])
        copy_vector(pts.info[i], pts.terms[i])
        stress_rate_of(m, pts.y[i], pts.info[i], pts.D[i])
    pts.count[INFO_CURRENT] = 1


@njit(cache=True)
def _full_update(m: Material, pts: Points, D: np.ndarray, dt: float, time: float,
                 work: np.ndarray, diss: np.ndarray) -> None:
    """Full update of every point by dt at its strain rate D (module docstring)."""
    n = D.shape[0]
    k = begin_update(m, pts, dt, time)
    if k == 0:
        return
    y1 = np.empty_like(pts.y)
    s1 = np.empty((n, 6))
    info1 = np.empty_like(pts.info)
    terms1 = np.empty_like(pts.terms)
    ydot = local_vector(STATE_SIZE)
    y = local_vector(STATE_SIZE)
    sig = local_vector(6)
    terms = local_vector(INFO_SIZE)
    d_i = local_vector(3)
    for i in range(n):
        if substeps_needed(m, pts.terms[i], dt) <= 1:
            rates_from_terms(m, pts.y[i], pts.terms[i], D[i], info1[i], ydot)
            work[i], implicit = euler_point(m, pts.y[i], pts.sigma[i], D[i], dt, info1[i], ydot,
                                            y1[i], s1[i], terms1[i], diss[i])
            pts.count[IMPLICIT] += implicit
            continue
        copy_vector(y, pts.y[i])
        copy_vector(sig, pts.sigma[i])
        copy_vector(terms, pts.terms[i])
        work[i] = 0.0
        diss[i] = 0.0
        for _ in range(k):
            rates_from_terms(m, y, terms, D[i], info1[i], ydot)
            w_j, implicit = euler_point(m, y, sig, D[i], dt / k, info1[i], ydot, y1[i], s1[i],
                                        terms1[i], d_i)
            pts.count[IMPLICIT] += implicit
            work[i] += w_j
            for q in range(3):
                diss[i, q] += d_i[q]
            copy_vector(y, y1[i])
            copy_vector(sig, s1[i])
            copy_vector(terms, terms1[i])
    commit_update(pts, y1, s1, D, info1, terms1, time)


@internal
def open_macro(m: Material, pts: Points, dt: float, every: int) -> bool:
    """Open a macro step of up to ``every`` steps of dt [s] from the current state, unless the
    fastest material rate allows only one (stiffness_rate * k dt <= STIFFNESS_LIMIT); True if
    it opened.  The rates info is made that of the current state first, but for the points
    whose plastic flow is too stiff for forward Euler over dt (no macro step opens then)."""
    n = pts.y.shape[0]
    if not pts.count[INFO_CURRENT]:
        for i in range(n):
            if _plastic_stiffness_of(m, pts.terms[i]) * dt > STIFFNESS_LIMIT:
                # no step takes the explicit rates of a state whose plastic flow forward Euler
                # cannot follow (no macro step opens on it): the control of the next full
                # update keeps the last update's rates, its plastic flow backward Euler, as
                # its predictor
                continue
            copy_vector(pts.info[i], pts.terms[i])
            stress_rate_of(m, pts.y[i], pts.info[i], pts.D[i])
        pts.count[INFO_CURRENT] = 1
        pts.count[INFO_VERSION] += 1
    stiff = 0.0
    for i in range(n):
        stiff = max(stiff, pts.terms[i, I_STIFF])
    stiff *= dt
    k = every
    if stiff > 0.0:
        k = min(k, int(STIFFNESS_LIMIT / stiff))
    if k < 2:
        return False
    for i in range(n):
        tangent(pts.info[i], pts.m_T[i])
        for r in range(6):
            acc = 0.0
            for c in range(6):
                acc += pts.m_T[i, r, c] * pts.D[i, c]
            pts.m_r0[i, r] = pts.info[i, I_SIGDOT + r] - acc
        pts.m_diss[i, 0] = pts.info[i, I_WVE]
        pts.m_diss[i, 1] = pts.info[i, I_WP]
        pts.m_diss[i, 2] = pts.info[i, I_WCR]
    copy_matrix(pts.m_eps, pts.eps)
    pts.count[MACRO_OPEN] = 1
    pts.count[MACRO_K] = k
    pts.count[MACRO_STEPS] = 0
    pts.m_elapsed[0] = 0.0
    return True


@internal
def _close_macro(m: Material, pts: Points, time: float) -> None:
    """Update the material over the macro step: one forward-Euler step from its start state with
    the mean strain rate of its steps (the sum of their steps with the state frozen, the state
    rate being affine in D but for |D'|); stress, terms and rates info from the new state."""
    n = pts.y.shape[0]
    elapsed = pts.m_elapsed[0]
    D_mean = local_vector(6)
    ydot = local_vector(STATE_SIZE)
    scratch = local_vector(INFO_SIZE)
    y0 = local_vector(STATE_SIZE)
    for i in range(n):
        # the point's rows, each viewed once (every view costs reference counting)
        y, terms, info = pts.y[i], pts.terms[i], pts.info[i]
        for k in range(6):
            D_mean[k] = (pts.eps[i, k] - pts.m_eps[i, k]) / elapsed
        copy_vector(scratch, terms)
        rates_of(m, y, scratch, D_mean, ydot)
        copy_vector(y0, y)
        for k in range(STATE_SIZE):
            y[k] += elapsed * ydot[k]
        terms_of(m, y, terms)
        if too_stiff_for_euler(m, scratch, terms, elapsed):
            implicit_plastic_step(m, y0, D_mean, elapsed, scratch, ydot, y, terms)
            pts.count[IMPLICIT] += 1
        finite = True
        for k in range(6):
            pts.sigma[i, k] = terms[I_STRESS + k]
            finite = finite and math.isfinite(terms[I_STRESS + k])
        if not (finite and all_finite(y)):
            fail(pts, NON_FINITE, i, time)
            return
        for k in range(6):
            pts.eps[i, k] = y[S_STRAIN + k]
        copy_vector(info, terms)
        stress_rate_of(m, y, info, pts.D[i])
    pts.count[INFO_CURRENT] = 1
    pts.count[INFO_VERSION] += 1
    pts.count[UPDATES] += 1
    pts.count[MACRO_OPEN] = 0


@internal
def predict_points(m: Material, pts: Points, D: np.ndarray, dt: float, time: float,
                   work: np.ndarray, diss: np.ndarray) -> None:
    """One step of dt [s] of the open macro step at the strain rates D (n, 6) [1/s]: stress and
    strain by sigma_dot = r0 + T D of the macro step's start state, work and dissipation as in
    :func:`advance_points`; the macro step closes after its last step."""
    n = D.shape[0]
    sigma, eps, Dt, m_T, m_r0, m_diss = pts.sigma, pts.eps, pts.D, pts.m_T, pts.m_r0, pts.m_diss
    s1 = local_vector(6)
    e1 = local_vector(6)
    for i in range(n):
        for r in range(6):
            acc = m_r0[i, r]
            for c in range(6):
                acc += m_T[i, r, c] * D[i, c]
            s1[r] = sigma[i, r] + dt * acc
            e1[r] = eps[i, r] + dt * D[i, r]
        w = 0.0
        finite = True
        for k in range(6):
            if not math.isfinite(s1[k]):
                finite = False
            x = 0.5 * (sigma[i, k] + s1[k]) * D[i, k]
            w += x if k < 3 else 2.0 * x
            sigma[i, k] = s1[k]
            eps[i, k] = e1[k]
            Dt[i, k] = D[i, k]
        if not finite:
            fail(pts, NON_FINITE, i, time)
            return
        work[i] = dt * w
        for k in range(3):
            diss[i, k] = dt * m_diss[i, k]
    pts.count[MACRO_STEPS] += 1
    pts.m_elapsed[0] += dt
    if pts.count[MACRO_STEPS] >= pts.count[MACRO_K]:
        _close_macro(m, pts, time + dt)


@njit(cache=True)
def advance_points(m: Material, pts: Points, D: np.ndarray, dt: float, time: float,
                   every: int, work: np.ndarray, diss: np.ndarray) -> None:
    """Advance every point by dt [s] at its strain rate D (n, 6) [1/s]: the contract of the
    module docstring (work (n,) and diss (n, 3) [J/m^3] out, failures in pts.err)."""
    if not pts.count[MACRO_OPEN] and every > 1:
        open_macro(m, pts, dt, every)
    if pts.count[MACRO_OPEN]:
        predict_points(m, pts, D, dt, time, work, diss)
    else:
        _full_update(m, pts, D, dt, time, work, diss)


def raise_update_failure(err: np.ndarray, what: str = "point") -> None:
    """The SolverError of a failure recorded in ``err`` (``Points.err``: code, point, time),
    the point named ``f"{what} {index}"``; nothing when err holds none.  Callers under mixed
    control record their control failures (NOT_CONVERGED, SINGULAR) there too."""
    code = int(err[0])
    if code == 0:
        return
    where = dict(time_s=float(err[2]), point=f"{what} {int(err[1])}")
    if code == NON_FINITE:
        raise SolverError("non-finite stress", variable="stress", **where)
    if code == TOO_STIFF:
        raise SolverError(f"the material needs more than {MAX_SUBSTEPS} subcycles in one step (a "
                          "runaway material rate)", variable="stiffness_rate", **where)
    if code == NOT_CONVERGED:
        raise SolverError("mixed-control solve did not converge", variable="strain rate",
                          **where)
    if code == SINGULAR:
        raise SolverError("mixed-control matrix is singular", variable="strain rate", **where)
    raise SolverError(f"material update failure code {code}", **where)  # pragma: no cover
