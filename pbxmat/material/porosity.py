"""Porosity evolution: void collapse and shear (distortion) damage (docs/model.md section 6).

    f_c_dot  = (1 - f_c) tr(D_p)                                  (true porosity)
    f_sh_dot = k_omega f_star omega (s : D_p) / sigma_e           (Nahshon-Hutchinson 2008)
    omega    = 1 - (27 J3 / (2 sigma_e^3))^2 = 1 - 27 J3^2 / (4 J2^3)     (of dev(s))

f_star = f_c + f_sh enters the yield function; only f_c enters the EOS and the void hot spot.
f_c is kept >= f_min = 1e-3 f0: collapse stops there.  Compiled kernels of one state.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from pbxmat.material.tensors import deviator_into, double_dot, third_invariant, trace
from pbxmat.scratch import local_vector

#: f_min / f0 (docs/model.md section 6)
F_MIN_RATIO = 1.0e-3


@njit(cache=True)
def lode_factor(s: np.ndarray) -> float:
    """omega = 1 - 27 J3^2 / (4 J2^3) [-] of the deviatoric part d of the stress s (6,) [Pa]
    (J2 = d:d / 2, J3 = det d): 1 in pure shear, 0 in axisymmetric states, 0 at d = 0.

    For a deviator 27 J3^2 <= 4 J2^3 (its discriminant), so omega lies in [0, 1] without a
    clip: it is a smooth function of s whose minimum 0 is the axisymmetric states, where a
    clip of 1 - xi^2 at 0 (xi of s off the deviatoric plane can exceed 1 on one side) would
    be a kink exactly at the state a flowing uniaxial point sits at (docs/model.md section 6).
    The max(., 0) only takes off the rounding below 0 there."""
    d = local_vector(6)
    deviator_into(s, d)
    J2 = 0.5 * double_dot(d, d)
    if not J2 > 0.0:
        return 0.0
    J3 = third_invariant(d)
    return max(1.0 - 6.75 * J3 * J3 / (J2 * J2 * J2), 0.0)


@njit(cache=True)
def porosity_rates(f_c: float, f_star: float, s: np.ndarray, sigma_e: float, D_p: np.ndarray,
                   k_omega: float, f_min: float) -> tuple[float, float]:
    """(f_c_dot, f_sh_dot) [1/s] from the plastic strain rate D_p (6,) [1/s]."""
    f_c_dot = (1.0 - f_c) * trace(D_p)
    if f_c <= f_min and f_c_dot < 0.0:
        f_c_dot = 0.0
    shear = double_dot(s, D_p) / sigma_e if sigma_e > 0.0 else 0.0
    return f_c_dot, k_omega * f_star * lode_factor(s) * max(shear, 0.0)
