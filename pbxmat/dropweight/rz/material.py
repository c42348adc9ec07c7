"""The r-z tablet elements' material update at a given strain rate (docs/model.md sections 2-6,
8; the multirate update of docs/dropweight.md).

Each element is one material point (the PBX model, or the elastic tablet of the checks) driven
by its one-point strain rate D (6,), on the column's tablet arrays (``TabletState``): a full
update per step is one forward-Euler step of the state at D, subcycled (k equal substeps at the
same D) where stiffness_rate dt > STIFFNESS_LIMIT; a macro step of up to ``material_every``
steps lets the stress follow the exact affine stress rate r0 + T D of its start state and
updates the state once with the mean strain rate when it closes (the column's ``_open_macro``
and ``_close_macro``, which do not depend on its 1D control).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pbxmat.dropweight.elastic import ElasticConstants
from pbxmat.dropweight.tablet import (
    INFO_CURRENT,
    INFO_VERSION,
    MACRO_K,
    MACRO_OPEN,
    MACRO_STEPS,
    MAX_SUBSTEPS,
    NON_FINITE,
    STIFFNESS_LIMIT,
    SUBSTEPS,
    TOO_STIFF,
    UPDATES,
    TabletSetup,
    TabletState,
    _all_finite,
    _close_macro,
    _open_macro,
    _rates,
    _stress_rate_info,
    _terms,
)
from pbxmat.material.model import MaterialConstants
from pbxmat.material.state import (
    I_STIFF,
    I_STRESS,
    I_WCR,
    I_WP,
    I_WVE,
    INFO_SIZE,
    S_STRAIN,
    STATE_SIZE,
)


def material_setup(kind: int, K: MaterialConstants, Ke: ElasticConstants,
                   material_every: int) -> TabletSetup:
    """The tablet setup of strain-driven points (no sleeve control)."""
    return TabletSetup(kind=kind, K=K, Ke=Ke, kR=0.0, gap_strain=0.0,
                       material_every=material_every, one_pass=True)


@njit(cache=True)
def _full_update(s: TabletSetup, t: TabletState, D: np.ndarray, dt: float, time: float,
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
        if not (_all_finite(t.sigma[i]) and _all_finite(y)):
            t.err[0], t.err[1], t.err[2] = NON_FINITE, i, time
            return
        work[i] = w
        diss[i, 0], diss[i, 1], diss[i, 2] = d0, d1, d2
        for k in range(6):
            t.eps[i, k] = y[S_STRAIN + k]
            t.D[i, k] = D[i, k]
        t.info[i] = terms
        _stress_rate_info(s, y, t.info[i], D[i])
    t.count[INFO_CURRENT] = 1
    t.count[INFO_VERSION] += 1


@njit(cache=True)
def _predict(t: TabletState, D: np.ndarray, dt: float, work: np.ndarray,
             diss: np.ndarray) -> None:
    """One step of the open macro step: sigma += dt (r0 + T D), eps += dt D."""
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
def points_step(s: TabletSetup, t: TabletState, D: np.ndarray, dt: float, time: float,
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


__all__ = ["INFO_VERSION", "MAX_SUBSTEPS", "NON_FINITE", "SUBSTEPS", "TOO_STIFF", "UPDATES",
           "material_setup", "points_step"]
