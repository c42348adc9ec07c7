"""The r-z tablet elements' material update at a given strain rate (docs/model.md sections 2-6,
8; the multirate update of docs/dropweight.md).

Each element is one material point (the PBX model, or the elastic tablet of the checks) driven
by its one-point strain rate D (6,).  Two update modes, as in the column:

- a full update per step: one forward-Euler step of the state at D, subcycled (k equal
  substeps at the same D) where stiffness_rate dt > STIFFNESS_LIMIT;
- a macro step of up to ``material_every`` steps: the stress follows the exact affine stress
  rate sigma_dot = r0 + T D of the macro step's start state, and the state takes one
  forward-Euler step with the mean strain rate when the macro step closes.

The column's update does the same under its 1D mixed control (``pbxmat.dropweight.tablet``);
this module is its strain-driven counterpart for elements whose strain rate the mesh gives.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from pbxmat.dropweight.elastic import ElasticConstants, elastic_rates_at, elastic_state_terms
from pbxmat.dropweight.tablet import (
    ELASTIC,
    MAX_SUBSTEPS,
    NON_FINITE,
    PBX,
    STIFFNESS_LIMIT,
    TOO_STIFF,
)
from pbxmat.material.model import MaterialConstants, rates_at, state_terms, stress_rate_at, tangent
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

__all__ = ["ELASTIC", "PBX", "MAX_SUBSTEPS", "NON_FINITE", "TOO_STIFF", "PointsSetup",
           "PointsState", "new_points", "points_start", "points_step"]

#: slots of PointsState.count
UPDATES, SUBSTEPS, INFO_VERSION, MACRO_OPEN, MACRO_K, MACRO_STEPS = range(6)


class PointsSetup(NamedTuple):
    """Material kind (PBX or ELASTIC), its constants and the macro-step length."""

    kind: int
    K: MaterialConstants
    Ke: ElasticConstants
    material_every: int


class PointsState(NamedTuple):
    """n material points: y (n, STATE_SIZE); terms (n, INFO_SIZE) the state terms of y; info
    (n, INFO_SIZE) with the stress rate at the last D (the open macro step's start state while
    one is open); sigma, eps, D (n, 6); the macro step's start strain m_eps, tangent m_T
    (n, 6, 6), D-free stress rate m_r0 and dissipation rates m_diss (n, 3); count (6,); m_elapsed
    (1,) [s]; err (3,): code, point, time [s]."""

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


def new_points(y0: np.ndarray) -> PointsState:
    """The arrays of n points from their initial states y0 (n, STATE_SIZE)."""
    n = y0.shape[0]
    return PointsState(y=y0.copy(), terms=np.zeros((n, INFO_SIZE)),
                       info=np.zeros((n, INFO_SIZE)), sigma=np.zeros((n, 6)),
                       eps=np.zeros((n, 6)), D=np.zeros((n, 6)), m_eps=np.zeros((n, 6)),
                       m_T=np.zeros((n, 6, 6)), m_r0=np.zeros((n, 6)), m_diss=np.zeros((n, 3)),
                       count=np.zeros(6, np.int64), m_elapsed=np.zeros(1), err=np.zeros(3))


@njit(cache=True)
def _terms(s: PointsSetup, y: np.ndarray, info: np.ndarray) -> None:
    if s.kind == PBX:
        state_terms(y, False, s.K, info)
    else:
        elastic_state_terms(y, s.Ke, info)


@njit(cache=True)
def _rates(s: PointsSetup, y: np.ndarray, info: np.ndarray, D: np.ndarray,
           ydot: np.ndarray) -> None:
    if s.kind == PBX:
        rates_at(y, info, D, s.K, ydot)
    else:
        elastic_rates_at(y, info, D, s.Ke, ydot)


@njit(cache=True)
def _stress_rate_info(s: PointsSetup, y: np.ndarray, info: np.ndarray, D: np.ndarray) -> None:
    if s.kind == PBX:
        stress_rate_at(y, info, D, s.K, info[I_SIGDOT:I_SIGDOT + 6])
    else:
        elastic_rates_at(y, info, D, s.Ke, np.empty(STATE_SIZE))


@njit(cache=True)
def _finite(x: np.ndarray) -> bool:
    for v in x.ravel():
        if not math.isfinite(v):
            return False
    return True


@njit(cache=True)
def points_start(s: PointsSetup, t: PointsState) -> None:
    """State terms, stress, strain and rates info (at D = 0) of the initial states."""
    for i in range(t.y.shape[0]):
        _terms(s, t.y[i], t.terms[i])
        t.sigma[i] = t.terms[i, I_STRESS:I_STRESS + 6]
        t.eps[i] = t.y[i, S_STRAIN:S_STRAIN + 6]
        t.info[i] = t.terms[i]
        _stress_rate_info(s, t.y[i], t.info[i], t.D[i])


@njit(cache=True)
def _full_update(s: PointsSetup, t: PointsState, D: np.ndarray, dt: float, time: float,
                 work: np.ndarray, diss: np.ndarray) -> None:
    ydot = np.empty(STATE_SIZE)
    scratch = np.empty(INFO_SIZE)
    t.count[UPDATES] += 1
    for i in range(t.y.shape[0]):
        y, terms = t.y[i], t.terms[i]
        n_sub = max(1, math.ceil(min(t.info[i, I_STIFF] * dt / STIFFNESS_LIMIT, 1e15)))
        if n_sub > MAX_SUBSTEPS:
            t.err[0], t.err[1], t.err[2] = TOO_STIFF, i, time
            return
        t.count[SUBSTEPS] += n_sub - 1
        h = dt / n_sub
        w = 0.0
        d0 = d1 = d2 = 0.0
        for _ in range(n_sub):
            scratch[:] = terms
            _rates(s, y, scratch, D[i], ydot)
            for k in range(STATE_SIZE):
                y[k] += h * ydot[k]
            _terms(s, y, terms)
            for k in range(6):
                x = 0.5 * (t.sigma[i, k] + terms[I_STRESS + k]) * D[i, k]
                w += h * (x if k < 3 else 2.0 * x)
                t.sigma[i, k] = terms[I_STRESS + k]
            d0 += h * scratch[I_WVE]
            d1 += h * scratch[I_WP]
            d2 += h * scratch[I_WCR]
        if not (_finite(t.sigma[i]) and _finite(y)):
            t.err[0], t.err[1], t.err[2] = NON_FINITE, i, time
            return
        work[i] = w
        diss[i, 0], diss[i, 1], diss[i, 2] = d0, d1, d2
        for k in range(6):
            t.eps[i, k] = y[S_STRAIN + k]
            t.D[i, k] = D[i, k]
        t.info[i] = terms
        _stress_rate_info(s, y, t.info[i], D[i])
    t.count[INFO_VERSION] += 1


@njit(cache=True)
def _open_macro(s: PointsSetup, t: PointsState, dt: float) -> None:
    stiff = 0.0
    for i in range(t.y.shape[0]):
        stiff = max(stiff, t.info[i, I_STIFF])
    k = s.material_every
    if stiff > 0.0:
        k = min(k, int(STIFFNESS_LIMIT / (stiff * dt)))
    if k < 2:
        return
    for i in range(t.y.shape[0]):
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
    t.count[MACRO_OPEN] = 1
    t.count[MACRO_K] = k
    t.count[MACRO_STEPS] = 0
    t.m_elapsed[0] = 0.0


@njit(cache=True)
def _close_macro(s: PointsSetup, t: PointsState, time: float) -> None:
    elapsed = t.m_elapsed[0]
    D_mean = np.empty(6)
    ydot = np.empty(STATE_SIZE)
    scratch = np.empty(INFO_SIZE)
    for i in range(t.y.shape[0]):
        y, terms, info = t.y[i], t.terms[i], t.info[i]
        for k in range(6):
            D_mean[k] = (t.eps[i, k] - t.m_eps[i, k]) / elapsed
        scratch[:] = terms
        _rates(s, y, scratch, D_mean, ydot)
        for k in range(STATE_SIZE):
            y[k] += elapsed * ydot[k]
        _terms(s, y, terms)
        for k in range(6):
            t.sigma[i, k] = terms[I_STRESS + k]
            t.eps[i, k] = y[S_STRAIN + k]
        if not (_finite(t.sigma[i]) and _finite(y)):
            t.err[0], t.err[1], t.err[2] = NON_FINITE, i, time
            return
        info[:] = terms
        _stress_rate_info(s, y, info, t.D[i])
    t.count[INFO_VERSION] += 1
    t.count[UPDATES] += 1
    t.count[MACRO_OPEN] = 0


@njit(cache=True)
def _predict(t: PointsState, D: np.ndarray, dt: float, work: np.ndarray,
             diss: np.ndarray) -> None:
    for i in range(t.y.shape[0]):
        w = 0.0
        for r in range(6):
            acc = t.m_r0[i, r]
            for c in range(6):
                acc += t.m_T[i, r, c] * D[i, c]
            s1 = t.sigma[i, r] + dt * acc
            x = 0.5 * (t.sigma[i, r] + s1) * D[i, r]
            w += x if r < 3 else 2.0 * x
            t.sigma[i, r] = s1
            t.eps[i, r] += dt * D[i, r]
            t.D[i, r] = D[i, r]
        work[i] = dt * w
        for k in range(3):
            diss[i, k] = dt * t.m_diss[i, k]
    t.count[MACRO_STEPS] += 1
    t.m_elapsed[0] += dt


@njit(cache=True)
def points_step(s: PointsSetup, t: PointsState, D: np.ndarray, dt: float, time: float,
                work: np.ndarray, diss: np.ndarray) -> None:
    """Advance every point by dt at the strain rates D (n, 6) [1/s]; work (n,) and diss (n, 3)
    receive the step's stress work and dissipation (W_ve, W_p, W_cr) densities [J/m^3]; a
    failure sets t.err (code, point, time [s])."""
    if not t.count[MACRO_OPEN] and s.material_every > 1:
        _open_macro(s, t, dt)
    if t.count[MACRO_OPEN]:
        _predict(t, D, dt, work, diss)
        if t.count[MACRO_STEPS] >= t.count[MACRO_K]:
            _close_macro(s, t, time + dt)
    else:
        _full_update(s, t, D, dt, time, work, diss)
