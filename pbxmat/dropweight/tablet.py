"""The tablet cells of the drop-weight column: the sleeve branch and the control rows of each
cell's mixed control, on the material update of ``pbxmat.material.update``.

Each cell is a material point (the PBX model, or the elastic tablet of the analytic checks)
under mixed control: its axial strain follows the column's nodes (strain control), its radial
stresses sigma_rr = sigma_tt = -k_sleeve (R_tab eps_rr - g) while it presses on the sleeve
(R_tab eps_rr > g, g the clearance; spring control) and 0 when the gap is open, its shears stress
free (docs/model.md section 9).  The sleeve branch is a complementarity condition: a cell whose
end strain contradicts the branch it was stepped with is redone with the other branch (a lagged
choice pumps energy into the column).

This module finds each cell's strain rate D from its control law a sigma_dot + b D = g_dot
(with the drift term (target - (a sigma + b eps)) / dt); the material update does the rest, in
the two modes of docs/dropweight.md, "Multirate tablet update":

- a full update per step: one Newton step of the control law from the previous update's tangent
  and stress rate (one-pass mode; the iterating solve otherwise and for redone branches), then
  one forward-Euler step of the state at D (``euler_point``); the cells whose fastest material
  rate makes the step unstable (``begin_update``) are subcycled, each substep solving the
  control law again with the axial strain ramped linearly;
- a macro step of up to ``material_every`` steps: D from the inverse of a T + b I of the macro
  step's start state (T its tangent) per sleeve branch, the stress by ``predict_points``.

All kernels are compiled and work cell by cell on the arrays of a :class:`TabletState`.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numba import njit

from pbxmat.array_copy import copy_vector
from pbxmat.kernel_cache import internal
from pbxmat.kernel_status import NON_FINITE, OK, SINGULAR
from pbxmat.linalg import invert, solve_linear
from pbxmat.material.elastic import elastic_solve
from pbxmat.material.model import tangent
from pbxmat.material.state import I_SIGDOT, INFO_SIZE, S_STRAIN, STATE_SIZE
from pbxmat.material.update import (
    IMPLICIT,
    MACRO_OPEN,
    PBX,
    RUNTIME_FALSE,
    Material,
    Points,
    all_finite,
    begin_update,
    commit_update,
    euler_point,
    fail,
    implicit_plastic_step,
    new_points,
    open_macro,
    predict_points,
    rates_from_terms,
    rates_of,
    start_points,
    stress_rate_of,
    substeps_needed,
    terms_of,
)
from pbxmat.point.control import solve_point
from pbxmat.scratch import local_matrix, local_vector


class TabletState(NamedTuple):
    """The arrays of the tablet's n cells: their material points, the inverses of the open
    macro step's control matrices per sleeve branch m_inv (2, n, 6, 6) and which are computed
    m_done (2, n), the macro step's strain rates D_next (n, 6) [1/s] and the work arrays w_* of
    the per-cell kernels (a, b, target, g_dot (6,); J (6, 6))."""

    points: Points
    m_inv: np.ndarray
    m_done: np.ndarray
    D_next: np.ndarray
    w_a: np.ndarray
    w_b: np.ndarray
    w_target: np.ndarray
    w_g_dot: np.ndarray
    w_J: np.ndarray


class TabletSetup(NamedTuple):
    """Constants of the tablet update: the material (``pbxmat.material.update.Material``), the
    sleeve's k_sleeve R_tab [Pa] and clearance as a radial strain g / R_tab [-], the macro-step
    length ``material_every`` and the one-pass flag."""

    material: Material
    kR: float
    gap_strain: float
    material_every: int
    one_pass: bool


def new_tablet(y0: np.ndarray) -> TabletState:
    """The arrays of a tablet from its initial states y0 (n, STATE_SIZE)."""
    n = y0.shape[0]
    return TabletState(
        points=new_points(y0), m_inv=np.zeros((2, n, 6, 6)), m_done=np.zeros((2, n), bool),
        D_next=np.zeros((n, 6)), w_a=np.zeros(6), w_b=np.zeros(6), w_target=np.zeros(6),
        w_g_dot=np.zeros(6), w_J=np.zeros((6, 6)))


# -- control rows ------------------------------------------------------------------------------
@internal(inline=True)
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


@internal(inline=True)
def _contradicted(s: TabletSetup, pressing: bool, eps1_rr: float) -> bool:
    """The end strain contradicts the sleeve branch: pressing needs eps_rr >= g/R, free needs
    eps_rr <= g/R."""
    return eps1_rr < s.gap_strain if pressing else eps1_rr > s.gap_strain


@internal(inline=True)
def _solve(m: Material, y: np.ndarray, D: np.ndarray, a: np.ndarray, b: np.ndarray,
           g_dot: np.ndarray, info: np.ndarray, ydot: np.ndarray) -> int:
    """The iterating mixed-control solve (exact for the elastic tablet): D in place, the rates
    info and the state rate there; a ``pbxmat.kernel_status`` code."""
    if m.kind == PBX:
        return solve_point(y, D, a, b, g_dot, g_dot, -1.0, RUNTIME_FALSE[0], m.K, info, ydot)[0]
    return elastic_solve(y, D, a, b, g_dot, m.Ke, info, ydot)


# -- strain rate of one cell -------------------------------------------------------------------
@internal
def _branch_rate(s: TabletSetup, y: np.ndarray, sigma: np.ndarray, eps: np.ndarray,
                 D: np.ndarray, eps_zz: float, dt: float, pressing: bool, one_pass: bool,
                 terms: np.ndarray, prior: np.ndarray, D1: np.ndarray, info1: np.ndarray,
                 ydot: np.ndarray) -> int:
    """The strain rate D1 of a cell stepped by dt to the axial strain eps_zz on the sleeve
    branch ``pressing``, with its rates info info1 and state rate ydot there.

    One-pass: one Newton step of the control law from the tangent and stress rate of ``prior``
    and one evaluation of the strain-rate part of the rates from ``terms`` (what is left of the
    control residual is removed by the next step's drift term (target - (a sigma + b eps)) /
    dt); otherwise the iterating solve.  Returns a ``pbxmat.kernel_status`` code.
    """
    a = local_vector(6)
    b = local_vector(6)
    target = local_vector(6)
    _controls_of(s.kR, s.gap_strain, pressing, a, b, target, eps_zz)
    g_dot = local_vector(6)
    for k in range(6):
        g_dot[k] = (target[k] - (a[k] * sigma[k] + b[k] * eps[k])) / dt
        D1[k] = D[k]
    if not one_pass:
        return _solve(s.material, y, D1, a, b, g_dot, info1, ydot)
    T = local_matrix(6, 6)
    J = local_matrix(6, 6)
    res = local_vector(6)
    dD = local_vector(6)
    tangent(prior, T)
    for i in range(6):
        res[i] = g_dot[i] - (a[i] * prior[I_SIGDOT + i] + b[i] * D[i])
        for j in range(6):
            J[i, j] = a[i] * T[i, j] + (b[i] if i == j else 0.0)
    if not solve_linear(J, res, dD):
        return SINGULAR
    for k in range(6):
        D1[k] += dD[k]
    rates_from_terms(s.material, y, terms, D1, info1, ydot)
    return OK


@internal(inline=True)
def _cell_rate(s: TabletSetup, y: np.ndarray, sigma: np.ndarray, eps: np.ndarray,
               D: np.ndarray, eps_zz: float, dt: float, one_pass: bool, terms: np.ndarray,
               prior: np.ndarray, D1: np.ndarray, info1: np.ndarray, ydot: np.ndarray) -> int:
    """:func:`_branch_rate` with the branch guessed from the start (pressing if eps_rr > g/R),
    redone with the other branch and the iterating solve where the end strain contradicts it."""
    pressing = eps[0] > s.gap_strain
    status = _branch_rate(s, y, sigma, eps, D, eps_zz, dt, pressing, one_pass, terms, prior, D1,
                          info1, ydot)
    if status == OK and _contradicted(s, pressing, y[S_STRAIN] + dt * ydot[S_STRAIN]):
        status = _branch_rate(s, y, sigma, eps, D, eps_zz, dt, not pressing, RUNTIME_FALSE[0],
                              terms, prior, D1, info1, ydot)
    return status


# -- full update -------------------------------------------------------------------------------
@internal(inline=True)
def _full_update(s: TabletSetup, t: TabletState, eps_zz: np.ndarray, dt: float, time: float,
                 work: np.ndarray, diss: np.ndarray) -> None:
    """Update every cell by dt to the axial strains eps_zz (n,): work (n,) and diss (n, 3) get
    the step's stress work and dissipation densities [J/m^3]; failures go to the points' err."""
    p = t.points
    m = s.material
    n = eps_zz.size
    k = begin_update(m, p, dt, time)
    if k == 0:
        return
    y1 = np.empty_like(p.y)
    s1 = np.empty((n, 6))
    D1 = np.empty((n, 6))
    info1 = np.empty_like(p.info)
    terms1 = np.empty_like(p.terms)
    ydot = local_vector(STATE_SIZE)
    for i in range(n):
        if substeps_needed(m, p.terms[i], dt) > 1:
            continue
        status = _cell_rate(s, p.y[i], p.sigma[i], p.eps[i], p.D[i], eps_zz[i], dt, s.one_pass,
                            p.terms[i], p.info[i], D1[i], info1[i], ydot)
        if status:
            fail(p, status if all_finite(p.y[i]) else NON_FINITE, i, time)
            return
        work[i], implicit = euler_point(m, p.y[i], p.sigma[i], D1[i], dt, info1[i], ydot,
                                        y1[i], s1[i], terms1[i], diss[i])
        p.count[IMPLICIT] += implicit
    if k > 1:
        y = local_vector(STATE_SIZE)
        sig = local_vector(6)
        eps = local_vector(6)
        Dc = local_vector(6)
        d_i = local_vector(3)
        for i in range(n):
            if substeps_needed(m, p.terms[i], dt) <= 1:
                continue
            copy_vector(y, p.y[i])
            copy_vector(sig, p.sigma[i])
            copy_vector(eps, p.eps[i])
            copy_vector(Dc, p.D[i])
            start = eps[2]
            work[i] = 0.0
            diss[i] = 0.0
            for j in range(k):
                target = start + (j + 1) / k * (eps_zz[i] - start)
                status = _cell_rate(s, y, sig, eps, Dc, target, dt / k, RUNTIME_FALSE[0],
                                    p.terms[i], p.info[i], D1[i], info1[i], ydot)
                if status:
                    fail(p, status, i, time)
                    return
                w_j, implicit = euler_point(m, y, sig, D1[i], dt / k, info1[i], ydot, y1[i],
                                            s1[i], terms1[i], d_i)
                p.count[IMPLICIT] += implicit
                work[i] += w_j
                for q in range(3):
                    diss[i, q] += d_i[q]
                copy_vector(y, y1[i])
                copy_vector(sig, s1[i])
                copy_vector(eps, y1[i, S_STRAIN:S_STRAIN + 6])
                copy_vector(Dc, D1[i])
    commit_update(p, y1, s1, D1, info1, terms1, time)


# -- multirate macro step ----------------------------------------------------------------------
@internal(inline=True)
def _predict(s: TabletSetup, t: TabletState, eps_zz: np.ndarray, dt: float, time: float,
             work: np.ndarray, diss: np.ndarray) -> None:
    """One step of the open macro step (the rates info stays the start state's until it
    closes).

    Per cell, the strain rate D of the step to eps_zz with sigma_dot = r0 + T D: the control
    a (sigma + dt sigma_dot) + b (eps + dt D) = target holds exactly.  The inverse of a T + b I
    (m_inv[branch, i]) is computed once per cell and sleeve branch in a macro step
    (m_done[branch, i]).  A step whose end strain contradicts its sleeve branch is redone on
    the other branch.  The cell's step is written out in the loop, its arrays indexed rather
    than sliced or passed to a helper (both cost reference counting on every cell and step);
    ``predict_points`` then advances stress and strain."""
    p = t.points
    n = eps_zz.size
    kR, gap = s.kR, s.gap_strain
    sigma, eps, m_T, m_r0 = p.sigma, p.eps, p.m_T, p.m_r0
    m_inv, m_done, D = t.m_inv, t.m_done, t.D_next
    a, b, target, g_dot, J = t.w_a, t.w_b, t.w_target, t.w_g_dot, t.w_J
    for i in range(n):
        pressing = eps[i, 0] > gap
        for attempt in range(2):
            _controls_of(kR, gap, pressing, a, b, target, eps_zz[i])
            br = 1 if pressing else 0
            if not m_done[br, i]:
                for r in range(6):
                    for q in range(6):
                        J[r, q] = a[r] * m_T[i, r, q] + (b[r] if r == q else 0.0)
                if not invert(J, m_inv[br, i]):
                    fail(p, SINGULAR, i, time)
                    return
                m_done[br, i] = True
            for k in range(6):
                g_dot[k] = (target[k] - (a[k] * sigma[i, k] + b[k] * eps[i, k])) / dt \
                    - a[k] * m_r0[i, k]
            for r in range(6):
                acc = 0.0
                for c in range(6):
                    acc += m_inv[br, i, r, c] * g_dot[c]
                D[i, r] = acc
            e1_rr = eps[i, 0] + dt * D[i, 0]
            if attempt == 0 and (e1_rr < gap if pressing else e1_rr > gap):
                pressing = not pressing
            else:
                break
    predict_points(s.material, p, D, dt, time, work, diss)


@njit(cache=True)
def tablet_start(s: TabletSetup, t: TabletState) -> None:
    """State terms, stress, strain and rates info (at D = 0) of the initial states."""
    start_points(s.material, t.points)


def example_calls(s: TabletSetup, t: TabletState, work: np.ndarray,
                  diss: np.ndarray) -> dict[str, tuple[Any, tuple[Any, ...]]]:
    """Example calls of the kernels ``tablet_start`` and ``tablet_step`` reach, by name: each a
    kernel and arguments of the types its callers pass it (rows of the cells' arrays, scratch
    vectors, the step's work (n,) and dissipation (n, 3) arrays, floats and flags), for
    ``pbxmat.kernel_cache.compile_step`` (the column's compile plan,
    ``pbxmat.dropweight.column.compile_plan``)."""
    p = t.points
    m = s.material
    ydot = np.empty(STATE_SIZE)
    D1 = np.empty_like(p.D)
    info1 = np.empty_like(p.info)
    return {
        "terms_of": (terms_of, (m, p.y[0], p.terms[0])),
        "stress_rate_of": (stress_rate_of, (m, p.y[0], p.info[0], p.D[0])),
        "tangent": (tangent, (p.info[0], t.w_J)),
        "rates_of": (rates_of, (m, p.y[0], p.info[0], p.D[0], ydot)),
        "implicit_plastic_step": (implicit_plastic_step, (m, ydot, np.empty(6), 1.0,
                                                          np.empty(INFO_SIZE), ydot, p.y[0],
                                                          p.terms[0])),
        "predict_points": (predict_points, (m, p, t.D_next, 1.0, 0.0, work, diss)),
        "tablet_start": (tablet_start, (s, t)),
        "open_macro": (open_macro, (m, p, 1.0, s.material_every)),
        "invert": (invert, (t.w_J, t.m_inv[0, 0])),
        "branch_rate": (_branch_rate, (s, p.y[0], p.sigma[0], p.eps[0], p.D[0], 0.0, 1.0, True,
                                       s.one_pass, p.terms[0], p.info[0], D1[0], info1[0],
                                       ydot)),
        "begin_update": (begin_update, (m, p, 1.0, 0.0)),
        "euler_point": (euler_point, (m, p.y[0], p.sigma[0], D1[0], 1.0, info1[0], ydot, p.y[0],
                                      p.sigma[0], p.terms[0], np.empty(3))),
        "commit_update": (commit_update, (p, p.y, p.sigma, D1, info1, p.terms, 0.0)),
    }


@njit(cache=True, inline="always")
def tablet_step(s: TabletSetup, t: TabletState, eps_zz: np.ndarray, dt: float, time: float,
                work: np.ndarray, diss: np.ndarray) -> None:
    """Advance every cell by dt to the axial strains eps_zz (n,) in the update mode of the
    module docstring; work (n,) and diss (n, 3) receive the step's stress work and dissipation
    densities [J/m^3]; a failure sets t.points.err (code, cell, time)."""
    p = t.points
    if not p.count[MACRO_OPEN] and s.one_pass and s.material_every > 1:
        if open_macro(s.material, p, dt, s.material_every):
            t.m_done[:] = False
    if p.count[MACRO_OPEN]:
        _predict(s, t, eps_zz, dt, time, work, diss)
    else:
        _full_update(s, t, eps_zz, dt, time, work, diss)
