"""The axisymmetric 4-node element with one-point quadrature and hourglass stiffness
(docs/model.md, "The r-z model: element, hourglass control and contact").

Small strain on the reference configuration, as in the column.  For a rectangular element
[r1, r2] x [z1, z2] with nodes (r1, z1), (r2, z1), (r2, z2), (r1, z2) the one-point rule at the
centroid (r_c, z_c) gives, in Voigt order (rr = xx, tt = yy, zz, rz = xz; tensor shear):

    D_rr = sum dN/dr v_r,  D_tt = sum N v_r / r_c = mean(v_r) / r_c,  D_zz = sum dN/dz v_z,
    D_rz = (sum dN/dz v_r + sum dN/dr v_z) / 2,

with dN/dr = (-1, 1, 1, -1) / (2 dr), dN/dz = (-1, -1, 1, 1) / (2 dz), N = 1/4; the internal
force of node I is V B_I^T sigma with V = 2 pi r_c dr dz, so the nodal power equals the stress
power V sigma : D exactly.  The one-point rule leaves the two hourglass modes u = q h,
h = (1, -1, 1, -1) (in r and in z) without stiffness; they get the stiffness of the deviatoric
part of the fully integrated (2 x 2 Gauss) element in those modes, times the coefficient kappa
(``hourglass_stiffness``): kappa = 1 is then the selectively integrated element (one-point
volumetric, full deviatoric), which locks neither in volume nor, for these rectangles, much in
bending.  h is orthogonal to every linear field on a rectangle, so the element passes the
patch test whatever kappa.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pbxmat.kernel_cache import internal

#: the one-point derivative signs of the four nodes and the hourglass vector
SIGN_R = np.array([-1.0, 1.0, 1.0, -1.0])
SIGN_Z = np.array([-1.0, -1.0, 1.0, 1.0])
HOURGLASS = np.array([1.0, -1.0, 1.0, -1.0])
#: default hourglass coefficient kappa (1: the selectively integrated element's stiffness)
KAPPA = 1.0


def hourglass_stiffness(dr: float, dz: float, rc: float) -> np.ndarray:
    """The 2 x 2 stiffness per unit shear modulus [m^3] of the hourglass modes (q_r, q_z) of a
    rectangle dr x dz at r_c: 2 x 2 Gauss integration of 2 e:e 2 pi r over the element, e the
    deviatoric strain of u_r = q_r xi eta, u_z = q_z xi eta (energy (1/2) q^T K q G)."""
    g = 1.0 / math.sqrt(3.0)
    K = np.zeros((2, 2))
    for xi in (-g, g):
        for eta in (-g, g):
            r = rc + 0.5 * xi * dr
            # strains (rr, tt, zz, rz tensor) of a unit q_r and a unit q_z
            modes = np.array([[2.0 * eta / dr, xi * eta / r, 0.0, xi / dz],
                              [0.0, 0.0, 2.0 * xi / dz, eta / dr]])
            tr = modes[:, :3].sum(axis=1, keepdims=True) / 3.0
            dev = modes.copy()
            dev[:, :3] -= tr
            w = 2.0 * math.pi * r * 0.25 * dr * dz
            inner = dev[:, :3] @ dev[:, :3].T + 2.0 * np.outer(dev[:, 3], dev[:, 3])
            K += 2.0 * inner * w
    return K


def step_limit_factor(dr: np.ndarray, dz: np.ndarray, rc: np.ndarray) -> np.ndarray:
    """The element's stable step times its longitudinal wave speed [m]:
    1 / sqrt(1/dr^2 + 1/dz^2 + 1/(2 r_c)^2) (the hoop term matters on the axis; checked against
    the largest eigenfrequency of the assembled mesh in the tests)."""
    return 1.0 / np.sqrt(1.0 / dr**2 + 1.0 / dz**2 + 1.0 / (2.0 * rc) ** 2)


@internal(inline=True)
def element_rate(conn: np.ndarray, e: int, dr: float, dz: float, rc: float, x: np.ndarray,
                 out: np.ndarray) -> None:
    """The one-point strain (rate) of element e from nodal displacements (velocities) x
    (n_nodes, 2) into out (6,) (Voigt, tensor shear; tz and rt stay zero)."""
    drr = 0.0
    dzz = 0.0
    dzr = 0.0
    drz = 0.0
    mean_r = 0.0
    for k in range(4):
        n = conn[e, k]
        sr = SIGN_R[k] / (2.0 * dr)
        sz = SIGN_Z[k] / (2.0 * dz)
        drr += sr * x[n, 0]
        dzz += sz * x[n, 1]
        dzr += sz * x[n, 0]
        drz += sr * x[n, 1]
        mean_r += 0.25 * x[n, 0]
    out[0] = drr
    out[1] = mean_r / rc
    out[2] = dzz
    out[3] = 0.0
    out[4] = 0.5 * (dzr + drz)
    out[5] = 0.0


@internal(inline=True)
def hourglass_rate(conn: np.ndarray, e: int, x: np.ndarray) -> tuple[float, float]:
    """The hourglass coordinates q = h . x / 4 (r, z) of element e."""
    qr = 0.0
    qz = 0.0
    for k in range(4):
        n = conn[e, k]
        qr += 0.25 * HOURGLASS[k] * x[n, 0]
        qz += 0.25 * HOURGLASS[k] * x[n, 1]
    return qr, qz


@internal(inline=True)
def add_element_force(conn: np.ndarray, e: int, dr: float, dz: float, rc: float, vol: float,
                      sigma: np.ndarray, Qr: float, Qz: float, f: np.ndarray) -> None:
    """f -= V B^T sigma + the hourglass forces (Q_r, Q_z) h / 4 of element e [N]."""
    for k in range(4):
        n = conn[e, k]
        sr = SIGN_R[k] / (2.0 * dr)
        sz = SIGN_Z[k] / (2.0 * dz)
        f[n, 0] -= vol * (sr * sigma[0] + 0.25 * sigma[1] / rc + sz * sigma[4]) \
            + 0.25 * HOURGLASS[k] * Qr
        f[n, 1] -= vol * (sz * sigma[2] + sr * sigma[4]) + 0.25 * HOURGLASS[k] * Qz


@njit(cache=True)
def steel_forces(conn: np.ndarray, dr: np.ndarray, dz: np.ndarray, rc: np.ndarray,
                 vol: np.ndarray, hg: np.ndarray, body: np.ndarray, lam: float, mu: float,
                 kappa: float, u: np.ndarray, f: np.ndarray, energy: np.ndarray) -> None:
    """Add the linear-elastic steel elements' forces to f and their strain energy per body
    code to energy (4,) [J] (both zeroed by the caller)."""
    eps = np.empty(6)
    sig = np.empty(6)
    for e in range(conn.shape[0]):
        element_rate(conn, e, dr[e], dz[e], rc[e], u, eps)
        tr = eps[0] + eps[1] + eps[2]
        for k in range(6):
            sig[k] = 2.0 * mu * eps[k] + (lam * tr if k < 3 else 0.0)
        qr, qz = hourglass_rate(conn, e, u)
        Qr = kappa * mu * (hg[e, 0, 0] * qr + hg[e, 0, 1] * qz)
        Qz = kappa * mu * (hg[e, 1, 0] * qr + hg[e, 1, 1] * qz)
        add_element_force(conn, e, dr[e], dz[e], rc[e], vol[e], sig, Qr, Qz, f)
        w = sig[0] * eps[0] + sig[1] * eps[1] + sig[2] * eps[2] + 2.0 * sig[4] * eps[4]
        energy[body[e]] += 0.5 * (vol[e] * w + Qr * qr + Qz * qz)
