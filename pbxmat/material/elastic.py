"""Isotropic linear-elastic tablet: the material of the analytic checks (docs/model.md section 9
"Checks").

The drop-weight models run it in place of the PBX model (``simulate_column(params, v,
ElasticTablet(params))``; the kind ELASTIC of ``pbxmat.material.update``): its compiled kernels
fill the same state and info layouts (``pbxmat.material.state``), with the strain as the only
state (the other slots stay zero), the stress C : eps, no dissipation, an infinite matrix
strength (no friction cap), no cracks and the bulk temperature T0.  Its mixed control is solved
exactly (the stress rate C : D is linear).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from pbxmat.kernel_cache import internal
from pbxmat.kernel_status import OK, SINGULAR
from pbxmat.linalg import solve_linear
from pbxmat.material.state import (
    I_A,
    I_DEV,
    I_DPDE,
    I_KT,
    I_P,
    I_RHO,
    I_SIGDOT,
    I_SIGE,
    I_STRESS,
    I_TB,
    I_WAVE,
    I_YM,
    INFO_SIZE,
    S_STRAIN,
    STATE_SIZE,
)
from pbxmat.material.tensors import double_dot
from pbxmat.parameters import Parameters
from pbxmat.scratch import local_matrix, local_vector


class ElasticConstants(NamedTuple):
    """Elastic constants of the tablet [Pa] (lam, G: Lame; K: bulk), rho0 [kg/m^3], T0 [K]."""

    lam: float
    G: float
    K: float
    rho0: float
    T0: float


class ElasticTablet:
    """Linear-elastic isotropic tablet with the instantaneous E, nu and rho0 of the parameters.

    Parameters
    ----------
    params : Parameters
        Uses ``params.E`` (= 2 sum(G_n) (1 + nu)) [Pa], ``params.elastic.nu`` [-],
        ``params.elastic.rho0`` [kg/m^3] and ``params.thermal.T0`` [K] (reported as T_bulk).

    Attributes E, nu, G, lam, K [Pa], rho0, T0 and the stiffness C (6, 6) [Pa] (Voigt order,
    tensor shear components).
    """

    def __init__(self, params: Parameters) -> None:
        self.E = float(params.E)
        self.nu = float(params.elastic.nu)
        self.rho0 = float(params.elastic.rho0)
        self.T0 = float(params.thermal.T0)
        self.G = self.E / (2.0 * (1.0 + self.nu))
        self.lam = self.E * self.nu / ((1.0 + self.nu) * (1.0 - 2.0 * self.nu))
        self.K = self.lam + 2.0 * self.G / 3.0
        self.constants = ElasticConstants(self.lam, self.G, self.K, self.rho0, self.T0)
        C = np.zeros((6, 6))
        C[:3, :3] = self.lam
        C[np.arange(6), np.arange(6)] += 2.0 * self.G
        self.C = C

    def solve(self, a: np.ndarray, b: np.ndarray, g_dot: np.ndarray,
              strain: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The exact mixed control a sigma_dot + b D = g_dot (6,) at the strain (6,) (zero by
        default): returns the strain rate D [1/s] and the stress rate [Pa/s]."""
        y = np.zeros(STATE_SIZE)
        if strain is not None:
            y[S_STRAIN:S_STRAIN + 6] = strain
        D = np.zeros(6)
        info = np.zeros(INFO_SIZE)
        elastic_solve(y, D, np.asarray(a, dtype=float), np.asarray(b, dtype=float),
                      np.asarray(g_dot, dtype=float), self.constants, info, np.empty(STATE_SIZE))
        return D, info[I_SIGDOT:I_SIGDOT + 6].copy()


@internal
def _stress_of(strain: np.ndarray, K: ElasticConstants, out: np.ndarray) -> None:
    """out = C : strain (6,) [Pa]."""
    tr = strain[0] + strain[1] + strain[2]
    for k in range(6):
        out[k] = 2.0 * K.G * strain[k] + (K.lam * tr if k < 3 else 0.0)


@internal
def elastic_state_terms(y: np.ndarray, K: ElasticConstants, info: np.ndarray) -> None:
    """The info row of the elastic state y (the ``state_terms`` protocol)."""
    info[:] = 0.0
    sigma = info[I_STRESS:I_STRESS + 6]
    _stress_of(y[S_STRAIN:S_STRAIN + 6], K, sigma)
    p = -(sigma[0] + sigma[1] + sigma[2]) / 3.0
    info[I_P] = p
    for k in range(6):
        info[I_DEV + k] = sigma[k] + (p if k < 3 else 0.0)
    info[I_SIGE] = np.sqrt(1.5 * max(double_dot(info[I_DEV:I_DEV + 6],
                                                info[I_DEV:I_DEV + 6]), 0.0))
    info[I_YM] = np.inf
    info[I_TB] = K.T0
    info[I_A] = 2.0 * K.G
    info[I_KT] = K.K
    info[I_DPDE] = 0.0
    info[I_RHO] = K.rho0
    info[I_WAVE] = K.K + 4.0 / 3.0 * K.G


@internal
def elastic_rates_at(y: np.ndarray, info: np.ndarray, D: np.ndarray, K: ElasticConstants,
                     ydot: np.ndarray) -> None:
    """State rate (the strain rate D) and the stress rate C : D into info (``rates_at``)."""
    ydot[:] = 0.0
    for k in range(6):
        ydot[S_STRAIN + k] = D[k]
    _stress_of(D, K, info[I_SIGDOT:I_SIGDOT + 6])


@njit(cache=True)
def elastic_solve(y: np.ndarray, D: np.ndarray, a: np.ndarray, b: np.ndarray,
                  g_dot: np.ndarray, K: ElasticConstants, info: np.ndarray,
                  ydot: np.ndarray) -> int:
    """Exact mixed control a C : D + b D = g_dot (6,) of the elastic state y: D in place, the
    state rate and the info row; returns OK or SINGULAR (``pbxmat.kernel_status``)."""
    elastic_state_terms(y, K, info)
    J = local_matrix(6, 6)
    unit = local_vector(6)
    col = local_vector(6)
    for j in range(6):
        unit[:] = 0.0
        unit[j] = 1.0
        _stress_of(unit, K, col)
        for i in range(6):
            J[i, j] = a[i] * col[i] + (b[i] if i == j else 0.0)
    rhs = g_dot.copy()
    if not solve_linear(J, rhs, D):
        return SINGULAR
    elastic_rates_at(y, info, D, K, ydot)
    return OK

