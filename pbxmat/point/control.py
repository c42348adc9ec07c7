"""Mixed loading control: the strain rate that satisfies imposed strains and stresses.

Each of the six components i obeys one linear control law

    a_i sigma_dot_i + b_i D_i = g_dot_i

strain control (a = 0, b = 1), stress control (a = 1, b = 0; a component left out is stress
control with g = 0, i.e. traction-free) or spring control (a = 1, b = k, the elastic sleeve of
the drop-weight column).  The stress rate is affine in D (the crack-speed law sees the strain
rate through a first-order lag, docs/model.md), so one Newton step with the exact tangent of
``pbxmat.material.model.tangent`` solves the control law to round-off and a second evaluation
confirms it.  The terms of the state alone (``state_terms``: EOS, plastic flow, crack growth,
porosity, reaction) are computed once per solve, and so is the tangent (it depends on the state
alone); the first residual, at the guess, takes the stress rate alone (``stress_rate_at``) and
each later evaluation the strain-rate part of the rates (``rates_at``), so a solve that takes
its one Newton step evaluates the full rates once.  :func:`solve_point` is the compiled kernel
of one point; :func:`solve_strain_rate` solves arrays of points.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pbxmat.errors import SolverError
from pbxmat.kernel_status import NON_FINITE, NOT_CONVERGED, OK, SINGULAR
from pbxmat.linalg import solve_linear
from pbxmat.material.model import (
    Info,
    MaterialConstants,
    MaterialModel,
    rates_at,
    state_terms,
    stress_rate_at,
    tangent,
)
from pbxmat.material.state import I_A, I_SIGDOT, I_STRESS, INFO_SIZE, S_STRAIN
from pbxmat.material.tensors import COMPONENTS
from pbxmat.scratch import local_matrix, local_vector

#: relative tolerance on the control residual; the iteration ceiling; the residual accepted after
#: the last iteration (the tangent is exact, so what is left then is round-off, amplified where
#: cracks have taken the deviatoric stiffness nearly to zero).  The tolerance stays below the
#: point integration's Jacobian increment (1e-8, ``pbxmat.point.integrators``): a perturbed
#: state whose residual at the unperturbed solution fell within it would keep that solution,
#: and its column of the Jacobian would miss the strain rate's response
CONTROL_RTOL = 1e-12
CONTROL_MAX_ITER = 4
CONTROL_ACCEPT = 1e-6


@njit(cache=True)
def _converged(res: np.ndarray, a: np.ndarray, b: np.ndarray, D: np.ndarray,
               stress_rate: np.ndarray, g_dot: np.ndarray, A: float, tol: float,
               scale: np.ndarray) -> bool:
    D_max = 0.0
    for k in range(6):
        D_max = max(D_max, abs(D[k]))
    ok = True
    for k in range(6):
        # every term of the scale is a magnitude (A = 2 G_eff turns negative at a trial state
        # beyond the model's range, c < -a_cr, and a negative scale refused even a zero residual)
        scale[k] = (abs(a[k]) * (abs(stress_rate[k]) + abs(A) * D_max) + abs(b[k] * D[k])
                    + abs(g_dot[k]) + 1e-30)
        if not abs(res[k]) <= tol * scale[k] + 1e-300:
            ok = False
    return ok


@njit(cache=True)
def solve_point(y: np.ndarray, D: np.ndarray, a: np.ndarray, b: np.ndarray, g_dot: np.ndarray,
                g: np.ndarray, drift_time: float, burning: bool, K: MaterialConstants,
                info: np.ndarray, ydot: np.ndarray) -> tuple[int, int, int, float, float]:
    """Strain rate D (6,) [1/s] of one point that meets its control laws (see the module
    docstring), solved in place from the guess in D, with the state rate ``ydot`` and the
    ``info`` row there.

    Parameters
    ----------
    y : (STATE_SIZE,) state; D : (6,) guess in, solution out [1/s]
    a, b : (6,) control coefficients (a [-], b [Pa] for spring control, 1 for strain control)
    g_dot : (6,) imposed rates (Pa/s for stress rows, 1/s for strain rows)
    g, drift_time : imposed values (6,) and a relaxation time [s]; with drift_time > 0 the rates
        also pull a sigma + b eps back onto g: g_dot + (g - (a sigma + b eps)) / drift_time
        (Baumgarte stabilisation of the algebraic control law); drift_time <= 0 ignores g
    burning : the burn term of docs/model.md section 8 is on

    Returns
    -------
    (status, component, Newton steps, residual, relative residual): status OK (0) when
    converged, else a code of ``pbxmat.kernel_status``: NOT_CONVERGED (component: the worst
    residual's), NON_FINITE (component: the first residual that is not finite) or SINGULAR
    (component 0).
    """
    state_terms(y, burning, K, info)
    target = local_vector(6)
    for k in range(6):
        target[k] = g_dot[k]
        if drift_time > 0.0:
            target[k] += (g[k] - (a[k] * info[I_STRESS + k] + b[k] * y[S_STRAIN + k])) \
                / drift_time
        if a[k] == 0.0:
            D[k] = target[k] / b[k]
    stress_rate = local_vector(6)
    res = local_vector(6)
    scale = local_vector(6)
    dD = local_vector(6)
    J = local_matrix(6, 6)
    T = local_matrix(6, 6)
    have_tangent = False
    full = False
    A = info[I_A]
    for it in range(CONTROL_MAX_ITER):
        if it == 0:
            stress_rate_at(y, info, D, K, stress_rate)
        else:
            rates_at(y, info, D, K, ydot)
            full = True
            for k in range(6):
                stress_rate[k] = info[I_SIGDOT + k]
        for k in range(6):
            res[k] = target[k] - (a[k] * stress_rate[k] + b[k] * D[k])
        if _converged(res, a, b, D, stress_rate, target, A, CONTROL_RTOL, scale):
            if not full:
                rates_at(y, info, D, K, ydot)
            return OK, 0, it, 0.0, 0.0
        if not have_tangent:
            tangent(info, T)
            have_tangent = True
        for i in range(6):
            for j in range(6):
                J[i, j] = a[i] * T[i, j] + (b[i] if i == j else 0.0)
        if not solve_linear(J, res, dD):
            return SINGULAR, 0, it, 0.0, 0.0
        for k in range(6):
            D[k] += dD[k]
    rates_at(y, info, D, K, ydot)
    for k in range(6):
        stress_rate[k] = info[I_SIGDOT + k]
        res[k] = target[k] - (a[k] * stress_rate[k] + b[k] * D[k])
    if _converged(res, a, b, D, stress_rate, target, A, CONTROL_ACCEPT, scale):
        return OK, 0, CONTROL_MAX_ITER, 0.0, 0.0
    worst = 0
    for k in range(6):
        if not math.isfinite(res[k]):
            return NON_FINITE, k, CONTROL_MAX_ITER, res[k], res[k]
        if abs(res[k]) / scale[k] > abs(res[worst]) / scale[worst]:
            worst = k
    return (NOT_CONVERGED, worst, CONTROL_MAX_ITER, abs(res[worst]),
            abs(res[worst]) / scale[worst])


@njit(cache=True)
def solve_rows(Y: np.ndarray, D: np.ndarray, A: np.ndarray, B: np.ndarray, G_dot: np.ndarray,
               G: np.ndarray, drift_time: float, burning: np.ndarray, K: MaterialConstants,
               info: np.ndarray, ydot: np.ndarray) -> tuple[int, int, int, float, float]:
    """:func:`solve_point` for every row; returns (first failed row or -1, its status, its
    component, its residual, its relative residual)."""
    for i in range(Y.shape[0]):
        status, comp, _, r, rel = solve_point(Y[i], D[i], A[i], B[i], G_dot[i], G[i],
                                              drift_time, burning[i], K, info[i], ydot[i])
        if status:
            return i, status, comp, r, rel
    return -1, OK, 0, 0.0, 0.0


def raise_control_failure(row: int, status: int, component: int, residual: float,
                          relative: float, point: str | None = None,
                          time_s: float | None = None) -> None:
    """The SolverError of a control solve that failed with ``status`` in ``component``
    (``solve_point``)."""
    where = dict(point=point or f"row {row}", time_s=time_s)
    if status == SINGULAR:
        raise SolverError("mixed-control tangent is singular: the material has no stiffness "
                          "left against an imposed stress", variable="strain_rate", **where)
    if status == NON_FINITE:
        raise SolverError("mixed-control residual is not finite (the imposed loading has driven "
                          "the state out of the model's range)",
                          variable=f"strain_rate_{COMPONENTS[component]}", **where)
    raise SolverError(f"mixed-control iteration did not converge (residual {residual:.3g}, "
                      f"relative {relative:.3g})",
                      variable=f"strain_rate_{COMPONENTS[component]}", **where)


def solve_strain_rate(model: MaterialModel, y: np.ndarray, D_guess: np.ndarray, a: np.ndarray,
                      b: np.ndarray, g_dot: np.ndarray, burning: np.ndarray | bool = False,
                      g: np.ndarray | None = None, drift_time: float | None = None
                      ) -> tuple[np.ndarray, np.ndarray, Info]:
    """Strain rate D (n, 6) [1/s] that meets the control laws, with the state rates there.

    Parameters
    ----------
    model : MaterialModel
    y : (n, size) state
    D_guess : (n, 6) starting strain rate [1/s] (the previous solution is a good one)
    a, b : (n, 6) control coefficients (a [-], b [Pa] for spring control, 1 for strain control)
    g_dot : (n, 6) imposed rates (Pa/s for stress rows, 1/s for strain rows)
    burning : the burn term of docs/model.md section 8 is on (per point or for all)
    g, drift_time : optional imposed values (n, 6) and a relaxation time [s]: the rates then
        also pull a sigma + b eps back onto g, g_dot + (g - (a sigma + b eps)) / drift_time
        (Baumgarte stabilisation of the algebraic control law)

    Returns
    -------
    D, ydot, info

    Raises
    ------
    SolverError
        If the residual does not fall below its tolerance within CONTROL_MAX_ITER iterations.
    """
    Y = np.ascontiguousarray(y, dtype=float)
    n = Y.shape[0]
    K: MaterialConstants = model.constants
    fire = np.broadcast_to(np.asarray(burning, dtype=bool), (n,)).copy()
    info = np.zeros((n, INFO_SIZE))
    A, B = (np.ascontiguousarray(np.broadcast_to(x, (n, 6)), dtype=float) for x in (a, b))
    G_dot = np.ascontiguousarray(np.broadcast_to(g_dot, (n, 6)), dtype=float)
    G = np.zeros((n, 6)) if g is None else \
        np.ascontiguousarray(np.broadcast_to(g, (n, 6)), dtype=float)
    D = np.array(np.broadcast_to(D_guess, (n, 6)), dtype=float)
    ydot = np.empty_like(Y)
    row, status, comp, res, rel = solve_rows(Y, D, A, B, G_dot, G, -1.0 if g is None else
                                             float(drift_time), fire, K, info, ydot)
    if row >= 0:
        raise_control_failure(row, status, comp, res, rel)
    return D, ydot, Info(info)
