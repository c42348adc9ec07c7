"""The tablet cells of the drop-weight column: material state and its mixed-control update.

Each cell carries a material-point state (``pbxmat.material``; the PBX model, or the elastic
tablet of the analytic checks) under mixed control: its axial strain follows the column's nodes
(strain control), its radial stresses sigma_rr = sigma_tt = -k_sleeve (R_tab eps_rr - g) while
it presses on the sleeve (R_tab eps_rr > g, g the clearance; spring control) and 0 when the gap
is open, its shears stress free (docs/model.md section 9).  The sleeve branch is a complementarity
condition: a cell whose end state contradicts the branch it was stepped with is redone with the
other branch (a lagged choice pumps energy into the column).

Two update modes (docs/dropweight.md, "Multirate tablet update"):

- a full update per step: one Newton step of the control law from the previous step's tangent
  and stress rate (one-pass mode), one forward-Euler step of the state; a cell whose fastest
  material rate would make the step unstable (stiffness_rate dt > STIFFNESS_LIMIT) is
  subcycled with the iterating solve;
- a macro step of up to ``material_every`` steps: the stress follows the exact affine stress
  rate sigma_dot = r0 + T D of the macro step's start state (tangent T, D-free part r0), and the
  material state is updated once when the macro step closes, by one forward-Euler step with the
  mean strain rate of its steps.

All kernels are compiled and work cell by cell on the arrays of a :class:`TabletState`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from pbxmat.dropweight.elastic import (
    ElasticConstants,
    elastic_rates_at,
    elastic_solve,
    elastic_state_terms,
)
from pbxmat.material.model import (
    MaterialConstants,
    rates_at,
    state_terms,
    stress_rate_at,
    tangent,
)
from pbxmat.material.state import (
    I_SIGDOT,
    I_STIFF,
    I_STRESS,
    I_WCR,
    I_WP,
    I_WVE,
    INFO_SIZE,
    S_STRAIN,
    STATE_SIZE,
)
from pbxmat.point.control import solve_linear, solve_point

#: material kinds of the tablet
PBX, ELASTIC = 0, 1
#: the largest stiffness_rate * dt [-] of one forward-Euler material update: cells beyond are
#: subcycled, and a multirate macro step is no longer than this allows
STIFFNESS_LIMIT = 0.5
#: slots of TabletState.count
UPDATES, SUBSTEPS, INFO_VERSION, MACRO_OPEN, MACRO_K, MACRO_STEPS, INFO_CURRENT = range(7)
#: error codes of the tablet kernels (0: none)
NON_FINITE, CONTROL_FAILED, TOO_STIFF = 1, 2, 5
#: the most material subcycles one column step may take: 2 at 12 m/s, 147 at 20 m/s (20 cells);
#: a cell that needs more has a runaway material rate (at 50 m/s the crushed tablet asked for
#: 3e11), and the run stops with a solver error instead of subcycling without end
MAX_SUBSTEPS = 1000
#: False as a run-time value (an array element): numba compiles a kernel apart for each literal
#: argument, so a literal False here would compile the material's state terms, the point solve
#: and the cell update a second time beside the points' own, non-literal, flags
_FALSE = np.zeros(1, np.bool_)


class TabletState(NamedTuple):
    """The arrays of the tablet's n cells.

    y (n, STATE_SIZE) material states; terms (n, INFO_SIZE) the state terms of y; info
    (n, INFO_SIZE) the rates info the one-pass update and the friction caps use (of the state
    the last update started from, or of y after a macro step; ``count[INFO_CURRENT]``);
    sigma, eps, D (n, 6) stress [Pa], strain [-], strain rate [1/s]; the open macro step's start
    strain m_eps (n, 6), tangent m_T (n, 6, 6) [Pa], D-free stress rate m_r0 (n, 6) [Pa/s] and
    dissipation rates m_diss (n, 3) [W/m^3], the inverses of its control matrices per sleeve
    branch m_inv (2, n, 6, 6) and which are computed m_done (2, n); count (7,) int64 (the slots
    UPDATES ... INFO_CURRENT) and m_elapsed (1,) [s] of the open macro step; err (3,) float64:
    error code, cell, time [s] of a failure; work arrays w_* of the kernels.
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
    m_inv: np.ndarray
    m_done: np.ndarray
    count: np.ndarray
    m_elapsed: np.ndarray
    err: np.ndarray
    #: work arrays of the per-cell kernels: a, b, target, g_dot (6,); J (6, 6)
    w_a: np.ndarray
    w_b: np.ndarray
    w_target: np.ndarray
    w_g_dot: np.ndarray
    w_J: np.ndarray


class TabletSetup(NamedTuple):
    """Constants of the tablet update: material kind (PBX or ELASTIC) and constants, the
    sleeve's k_sleeve R_tab [Pa] and clearance as a radial strain g / R_tab [-], the macro-step
    length ``material_every`` and the one-pass flag."""

    kind: int
    K: MaterialConstants
    Ke: ElasticConstants
    kR: float
    gap_strain: float
    material_every: int
    one_pass: bool


def new_tablet(y0: np.ndarray) -> TabletState:
    """The arrays of a tablet from its initial states y0 (n, STATE_SIZE)."""
    n = y0.shape[0]
    return TabletState(
        y=y0.copy(), terms=np.zeros((n, INFO_SIZE)), info=np.zeros((n, INFO_SIZE)),
        sigma=np.zeros((n, 6)), eps=np.zeros((n, 6)), D=np.zeros((n, 6)),
        m_eps=np.zeros((n, 6)), m_T=np.zeros((n, 6, 6)), m_r0=np.zeros((n, 6)),
        m_diss=np.zeros((n, 3)), m_inv=np.zeros((2, n, 6, 6)), m_done=np.zeros((2, n), bool),
        count=np.zeros(7, np.int64), m_elapsed=np.zeros(1), err=np.zeros(3),
        w_a=np.zeros(6), w_b=np.zeros(6), w_target=np.zeros(6), w_g_dot=np.zeros(6),
        w_J=np.zeros((6, 6)))


# -- material dispatch -------------------------------------------------------------------------
@njit(cache=True)
def _terms(s: TabletSetup, y: np.ndarray, info: np.ndarray) -> None:
    if s.kind == PBX:
        state_terms(y, _FALSE[0], s.K, info)
    else:
        elastic_state_terms(y, s.Ke, info)


@njit(cache=True)
def _rates(s: TabletSetup, y: np.ndarray, info: np.ndarray, D: np.ndarray,
           ydot: np.ndarray) -> None:
    if s.kind == PBX:
        rates_at(y, info, D, s.K, ydot)
    else:
        elastic_rates_at(y, info, D, s.Ke, ydot)


@njit(cache=True)
def _stress_rate_info(s: TabletSetup, y: np.ndarray, info: np.ndarray, D: np.ndarray) -> None:
    """The stress rate at D into info's stress_rate slots (``stress_rate_at``: bit for bit the
    stress rate of the full rates, which the column's updates use alone)."""
    if s.kind == PBX:
        stress_rate_at(y, info, D, s.K, info[I_SIGDOT:I_SIGDOT + 6])
    else:
        elastic_rates_at(y, info, D, s.Ke, np.empty(STATE_SIZE))


@njit(cache=True)
def _solve(s: TabletSetup, y: np.ndarray, D: np.ndarray, a: np.ndarray, b: np.ndarray,
           g_dot: np.ndarray, info: np.ndarray, ydot: np.ndarray) -> int:
    """The iterating mixed-control solve (exact for the elastic tablet); 0 when converged."""
    if s.kind == PBX:
        return solve_point(y, D, a, b, g_dot, g_dot, -1.0, _FALSE[0], s.K, info, ydot)[0]
    return elastic_solve(y, D, a, b, g_dot, s.Ke, info, ydot)


@njit(cache=True)
def _controls(s: TabletSetup, pressing: bool, a: np.ndarray, b: np.ndarray,
              target: np.ndarray, eps_zz: float) -> None:
    """(a, b) and the imposed values of one cell (:func:`_controls_of` with the setup's
    sleeve)."""
    _controls_of(s.kR, s.gap_strain, pressing, a, b, target, eps_zz)


@njit(cache=True, inline="always")
def _controls_of(kR: float, gap_strain: float, pressing: bool, a: np.ndarray, b: np.ndarray,
                 target: np.ndarray, eps_zz: float) -> None:
    """(a, b) and the imposed values of one cell: axial strain eps_zz; on the sleeve
    sigma_rr + kR eps_rr = kR g / R_tab, else stress free; shears free."""
    for k in range(6):
        a[k] = 1.0
        b[k] = 0.0
        target[k] = 0.0
    a[2] = 0.0
    b[2] = 1.0
    target[2] = eps_zz
    if pressing:
        b[0] = b[1] = kR
        target[0] = target[1] = kR * gap_strain


@njit(cache=True)
def _contradicted(s: TabletSetup, pressing: bool, eps1_rr: float) -> bool:
    """The end strain contradicts the sleeve branch: pressing needs eps_rr >= g/R, free needs
    eps_rr <= g/R."""
    return eps1_rr < s.gap_strain if pressing else eps1_rr > s.gap_strain


@njit(cache=True)
def _all_finite(x: np.ndarray) -> bool:
    for v in x.ravel():
        if not math.isfinite(v):
            return False
    return True


# -- full update of one cell -------------------------------------------------------------------
@njit(cache=True)
def _advance_branch(s: TabletSetup, y: np.ndarray, sigma: np.ndarray, eps: np.ndarray,
                    D: np.ndarray, eps_zz: float, dt: float, pressing: bool, one_pass: bool,
                    terms: np.ndarray, prior: np.ndarray, y1: np.ndarray, s1: np.ndarray,
                    D1: np.ndarray, info1: np.ndarray, terms1: np.ndarray,
                    diss: np.ndarray) -> tuple[float, int]:
    """One forward-Euler update of a cell by dt with the sleeve branch ``pressing``.

    One-pass: one Newton step of the control law from the tangent and stress rate of ``prior``
    and one evaluation of the strain-rate part of the rates from ``terms`` (what is left of the
    control residual is removed by the next step's drift term (target - (a sigma + b eps)) /
    dt); otherwise the iterating solve.  Fills y1, s1 (the new stress), D1, info1 (the rates
    info of the start state), terms1 (the state terms of y1) and diss (W_ve, W_p, W_cr) dt
    [J/m^3]; returns (the stress work density [J/m^3], status).
    """
    a = np.empty(6)
    b = np.empty(6)
    target = np.empty(6)
    _controls(s, pressing, a, b, target, eps_zz)
    g_dot = np.empty(6)
    for k in range(6):
        g_dot[k] = (target[k] - (a[k] * sigma[k] + b[k] * eps[k])) / dt
        D1[k] = D[k]
    ydot = np.empty(STATE_SIZE)
    if one_pass:
        T = np.empty((6, 6))
        J = np.empty((6, 6))
        res = np.empty(6)
        dD = np.empty(6)
        tangent(prior, T)
        for i in range(6):
            res[i] = g_dot[i] - (a[i] * prior[I_SIGDOT + i] + b[i] * D[i])
            for j in range(6):
                J[i, j] = a[i] * T[i, j] + (b[i] if i == j else 0.0)
        if not solve_linear(J, res, dD):
            return 0.0, CONTROL_FAILED
        for k in range(6):
            D1[k] += dD[k]
        info1[:] = terms
        _rates(s, y, info1, D1, ydot)
    elif _solve(s, y, D1, a, b, g_dot, info1, ydot):
        return 0.0, CONTROL_FAILED
    for k in range(STATE_SIZE):
        y1[k] = y[k] + dt * ydot[k]
    _terms(s, y1, terms1)
    work = 0.0
    for k in range(6):
        s1[k] = terms1[I_STRESS + k]
        w = 0.5 * (sigma[k] + s1[k]) * D1[k]
        work += w if k < 3 else 2.0 * w
    diss[0] = dt * info1[I_WVE]
    diss[1] = dt * info1[I_WP]
    diss[2] = dt * info1[I_WCR]
    return dt * work, 0


@njit(cache=True)
def _advance(s: TabletSetup, y: np.ndarray, sigma: np.ndarray, eps: np.ndarray,
             D: np.ndarray, eps_zz: float, dt: float, one_pass: bool, terms: np.ndarray,
             prior: np.ndarray, y1: np.ndarray, s1: np.ndarray, D1: np.ndarray,
             info1: np.ndarray, terms1: np.ndarray, diss: np.ndarray) -> tuple[float, int]:
    """:func:`_advance_branch` with the branch guessed from the start (pressing if eps_rr > g/R),
    redone with the other branch and the iterating solve where the end state contradicts it."""
    pressing = eps[0] > s.gap_strain
    work, status = _advance_branch(s, y, sigma, eps, D, eps_zz, dt, pressing, one_pass, terms,
                                   prior, y1, s1, D1, info1, terms1, diss)
    if status == 0 and _contradicted(s, pressing, y1[S_STRAIN]):
        work, status = _advance_branch(s, y, sigma, eps, D, eps_zz, dt, not pressing, _FALSE[0],
                                       terms, prior, y1, s1, D1, info1, terms1, diss)
    return work, status


@njit(cache=True)
def _full_update(s: TabletSetup, t: TabletState, eps_zz: np.ndarray, dt: float, time: float,
                 work: np.ndarray, diss: np.ndarray) -> None:
    """Update every cell by dt to the axial strains eps_zz (n,): work (n,) and diss (n, 3) get
    the step's stress work and dissipation densities [J/m^3]; failures go to t.err."""
    n = eps_zz.size
    y1 = np.empty_like(t.y)
    s1 = np.empty((n, 6))
    D1 = np.empty((n, 6))
    info1 = np.empty_like(t.info)
    terms1 = np.empty_like(t.terms)
    n_sub = np.ones(n, np.int64)
    t.count[UPDATES] += 1
    for i in range(n):
        work[i], status = _advance(s, t.y[i], t.sigma[i], t.eps[i], t.D[i], eps_zz[i], dt,
                                   s.one_pass, t.terms[i], t.info[i], y1[i], s1[i], D1[i],
                                   info1[i], terms1[i], diss[i])
        if status:
            t.err[0] = CONTROL_FAILED if _all_finite(t.y[i]) else NON_FINITE
            t.err[1], t.err[2] = i, time
            return
        n_sub[i] = max(1, math.ceil(min(info1[i, I_STIFF] * dt / STIFFNESS_LIMIT, 1e15)))
    k = n_sub.max()
    if k > MAX_SUBSTEPS:
        t.err[0], t.err[1], t.err[2] = TOO_STIFF, np.argmax(n_sub), time
        return
    if k > 1:
        t.count[SUBSTEPS] += k - 1
        y = np.empty(STATE_SIZE)
        sig = np.empty(6)
        eps = np.empty(6)
        Dc = np.empty(6)
        d_i = np.empty(3)
        for i in range(n):
            if n_sub[i] <= 1:
                continue
            y[:] = t.y[i]
            sig[:] = t.sigma[i]
            eps[:] = t.eps[i]
            Dc[:] = t.D[i]
            start = eps[2]
            work[i] = 0.0
            diss[i] = 0.0
            for j in range(k):
                target = start + (j + 1) / k * (eps_zz[i] - start)
                w_i, status = _advance(s, y, sig, eps, Dc, target, dt / k, _FALSE[0], t.terms[i],
                                       t.info[i], y1[i], s1[i], D1[i], info1[i], terms1[i], d_i)
                if status:
                    t.err[0], t.err[1], t.err[2] = CONTROL_FAILED, i, time
                    return
                work[i] += w_i
                diss[i] += d_i
                y[:] = y1[i]
                sig[:] = s1[i]
                eps[:] = y1[i, S_STRAIN:S_STRAIN + 6]
                Dc[:] = D1[i]
    for i in range(n):
        if not (_all_finite(s1[i]) and _all_finite(y1[i])):
            t.err[0], t.err[1], t.err[2] = NON_FINITE, i, time
            return
    t.y[:] = y1
    t.sigma[:] = s1
    t.eps[:] = y1[:, S_STRAIN:S_STRAIN + 6]
    t.D[:] = D1
    t.info[:] = info1
    t.terms[:] = terms1
    t.count[INFO_CURRENT] = 0
    t.count[INFO_VERSION] += 1


# -- multirate macro step ----------------------------------------------------------------------
@njit(cache=True)
def _open_macro(s: TabletSetup, t: TabletState, dt: float) -> None:
    """Open a macro step of up to ``material_every`` steps from the current state, unless the
    fastest material rate allows only one (stiffness_rate * k dt <= STIFFNESS_LIMIT)."""
    n = t.y.shape[0]
    if not t.count[INFO_CURRENT]:
        for i in range(n):
            t.info[i] = t.terms[i]
            _stress_rate_info(s, t.y[i], t.info[i], t.D[i])
        t.count[INFO_CURRENT] = 1
        t.count[INFO_VERSION] += 1
    stiff = 0.0
    for i in range(n):
        stiff = max(stiff, t.info[i, I_STIFF])
    stiff *= dt
    k = s.material_every
    if stiff > 0.0:
        k = min(k, int(STIFFNESS_LIMIT / stiff))
    if k < 2:
        return
    for i in range(n):
        tangent(t.info[i], t.m_T[i])
        for r in range(6):
            acc = 0.0
            for c in range(6):
                acc += t.m_T[i, r, c] * t.D[i, c]
            t.m_r0[i, r] = t.info[i, I_SIGDOT + r] - acc
        t.m_diss[i, 0] = t.info[i, I_WVE]
        t.m_diss[i, 1] = t.info[i, I_WP]
        t.m_diss[i, 2] = t.info[i, I_WCR]
    t.m_eps[:] = t.eps
    t.m_done[:] = False
    t.count[MACRO_OPEN] = 1
    t.count[MACRO_K] = k
    t.count[MACRO_STEPS] = 0
    t.m_elapsed[0] = 0.0


@njit(cache=True)
def invert(J: np.ndarray, inv: np.ndarray) -> bool:
    """inv = J^-1 (n, n) by Gauss-Jordan elimination with partial pivoting (J is overwritten);
    False if J is singular."""
    n = J.shape[0]
    for i in range(n):
        for j in range(n):
            inv[i, j] = 1.0 if i == j else 0.0
    for k in range(n):
        piv = k
        for i in range(k + 1, n):
            if abs(J[i, k]) > abs(J[piv, k]):
                piv = i
        if J[piv, k] == 0.0:
            return False
        if piv != k:
            for j in range(n):
                J[k, j], J[piv, j] = J[piv, j], J[k, j]
                inv[k, j], inv[piv, j] = inv[piv, j], inv[k, j]
        d = 1.0 / J[k, k]
        for j in range(n):
            J[k, j] *= d
            inv[k, j] *= d
        for i in range(n):
            if i != k:
                f = J[i, k]
                if f != 0.0:
                    for j in range(n):
                        J[i, j] -= f * J[k, j]
                        inv[i, j] -= f * inv[k, j]
    return True


@njit(cache=True)
def _close_macro(s: TabletSetup, t: TabletState, time: float) -> None:
    """Update the material over the macro step: one forward-Euler step from its start state with
    the mean strain rate of its steps (the sum of their steps with the state frozen, the state
    rate being affine in D but for |D'|); stress, terms and rates info from the new state."""
    n = t.y.shape[0]
    elapsed = t.m_elapsed[0]
    D_mean = np.empty(6)
    ydot = np.empty(STATE_SIZE)
    scratch = np.empty(INFO_SIZE)
    for i in range(n):
        # the cell's rows, each viewed once (every view costs reference counting)
        y, terms, info = t.y[i], t.terms[i], t.info[i]
        for k in range(6):
            D_mean[k] = (t.eps[i, k] - t.m_eps[i, k]) / elapsed
        scratch[:] = terms
        _rates(s, y, scratch, D_mean, ydot)
        for k in range(STATE_SIZE):
            y[k] += elapsed * ydot[k]
        _terms(s, y, terms)
        finite = True
        for k in range(6):
            t.sigma[i, k] = terms[I_STRESS + k]
            finite = finite and math.isfinite(terms[I_STRESS + k])
        if not (finite and _all_finite(y)):
            t.err[0], t.err[1], t.err[2] = NON_FINITE, i, time
            return
        for k in range(6):
            t.eps[i, k] = y[S_STRAIN + k]
        info[:] = terms
        _stress_rate_info(s, y, info, t.D[i])
    t.count[INFO_CURRENT] = 1
    t.count[INFO_VERSION] += 1
    t.count[UPDATES] += 1
    t.count[MACRO_OPEN] = 0


@njit(cache=True)
def _predict(s: TabletSetup, t: TabletState, eps_zz: np.ndarray, dt: float, time: float,
             work: np.ndarray, diss: np.ndarray) -> None:
    """One step of the open macro step (the rates info stays the start state's until it
    closes).

    Per cell, (D, sigma1, eps1) of the step to eps_zz with sigma_dot = r0 + T D: the control
    a (sigma + dt sigma_dot) + b (eps + dt D) = target holds exactly.  The inverse of a T + b I
    (m_inv[branch, i]) is computed once per cell and sleeve branch in a macro step
    (m_done[branch, i]).  A step whose end state contradicts its sleeve branch is redone on
    the other branch.  The cell's step is written out in the loop, its arrays indexed rather
    than sliced or passed to a helper: both cost reference counting on every cell and step
    (about a tenth of an evaluation when the step was a helper)."""
    n = eps_zz.size
    kR, gap = s.kR, s.gap_strain
    sigma, eps, Dt, m_T, m_r0, m_inv, m_done, m_diss = (t.sigma, t.eps, t.D, t.m_T, t.m_r0,
                                                       t.m_inv, t.m_done, t.m_diss)
    a, b, target, g_dot, J = t.w_a, t.w_b, t.w_target, t.w_g_dot, t.w_J
    D = np.empty(6)
    s1 = np.empty(6)
    e1 = np.empty(6)
    for i in range(n):
        pressing = eps[i, 0] > gap
        ok = True
        for attempt in range(2):
            _controls_of(kR, gap, pressing, a, b, target, eps_zz[i])
            br = 1 if pressing else 0
            if not m_done[br, i]:
                for r in range(6):
                    for q in range(6):
                        J[r, q] = a[r] * m_T[i, r, q] + (b[r] if r == q else 0.0)
                if not invert(J, m_inv[br, i]):
                    ok = False
                    break
                m_done[br, i] = True
            for k in range(6):
                g_dot[k] = (target[k] - (a[k] * sigma[i, k] + b[k] * eps[i, k])) / dt \
                    - a[k] * m_r0[i, k]
            for r in range(6):
                acc = 0.0
                for c in range(6):
                    acc += m_inv[br, i, r, c] * g_dot[c]
                D[r] = acc
            for r in range(6):
                acc = m_r0[i, r]
                for c in range(6):
                    acc += m_T[i, r, c] * D[c]
                s1[r] = sigma[i, r] + dt * acc
                e1[r] = eps[i, r] + dt * D[r]
            if attempt == 0 and (e1[0] < gap if pressing else e1[0] > gap):
                pressing = not pressing
            else:
                break
        if not ok:
            t.err[0], t.err[1], t.err[2] = CONTROL_FAILED, i, time
            return
        w = 0.0
        finite = True
        for k in range(6):
            if not math.isfinite(s1[k]):
                finite = False
            x = 0.5 * (sigma[i, k] + s1[k]) * D[k]
            w += x if k < 3 else 2.0 * x
            sigma[i, k] = s1[k]
            eps[i, k] = e1[k]
            Dt[i, k] = D[k]
        if not finite:
            t.err[0], t.err[1], t.err[2] = NON_FINITE, i, time
            return
        work[i] = dt * w
        for k in range(3):
            diss[i, k] = dt * m_diss[i, k]
    t.count[MACRO_STEPS] += 1
    t.m_elapsed[0] += dt
    if t.count[MACRO_STEPS] >= t.count[MACRO_K]:
        _close_macro(s, t, time + dt)


@njit(cache=True)
def tablet_start(s: TabletSetup, t: TabletState) -> None:
    """State terms, stress, strain and rates info (at D = 0) of the initial states."""
    for i in range(t.y.shape[0]):
        _terms(s, t.y[i], t.terms[i])
        t.sigma[i] = t.terms[i, I_STRESS:I_STRESS + 6]
        t.eps[i] = t.y[i, S_STRAIN:S_STRAIN + 6]
        t.info[i] = t.terms[i]
        _stress_rate_info(s, t.y[i], t.info[i], t.D[i])
    t.count[INFO_CURRENT] = 1


@njit(cache=True)
def tablet_step(s: TabletSetup, t: TabletState, eps_zz: np.ndarray, dt: float, time: float,
                work: np.ndarray, diss: np.ndarray) -> None:
    """Advance every cell by dt to the axial strains eps_zz (n,) in the update mode of the
    module docstring; work (n,) and diss (n, 3) receive the step's stress work and dissipation
    densities [J/m^3]; a failure sets t.err (code, cell, time)."""
    if not t.count[MACRO_OPEN] and s.one_pass and s.material_every > 1:
        _open_macro(s, t, dt)
    if t.count[MACRO_OPEN]:
        _predict(s, t, eps_zz, dt, time, work, diss)
    else:
        _full_update(s, t, eps_zz, dt, time, work, diss)
