"""Porosity evolution: void collapse and shear (distortion) damage (docs/model.md section 6).

    f_c_dot  = (1 - f_c) tr(D_p)                                  (true porosity)
    f_sh_dot = k_omega f_star omega (s : D_p) / sigma_e           (Nahshon-Hutchinson 2008)
    omega    = 1 - (27 J3 / (2 sigma_e^3))^2

f_star = f_c + f_sh enters the yield function; only f_c enters the EOS and the void hot spot.
f_c is kept >= f_min = 1e-3 f0: collapse stops there.  Compiled kernels of one state.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from pbxmat.material.tensors import double_dot, third_invariant, trace

#: f_min / f0 (docs/model.md section 6)
F_MIN_RATIO = 1.0e-3


@njit(cache=True)
def lode_factor(s: np.ndarray, sigma_e: float) -> float:
    """omega = 1 - (27 J3 / (2 sigma_e^3))^2 in [0, 1] (1 in pure shear, 0 in axisymmetric)."""
    xi = 13.5 * third_invariant(s) / sigma_e**3 if sigma_e > 0.0 else 1.0
    return min(max(1.0 - xi**2, 0.0), 1.0)


@njit(cache=True)
def porosity_rates(f_c: float, f_star: float, s: np.ndarray, sigma_e: float, D_p: np.ndarray,
                   k_omega: float, f_min: float) -> tuple[float, float]:
    """(f_c_dot, f_sh_dot) [1/s] from the plastic strain rate D_p (6,) [1/s]."""
    f_c_dot = (1.0 - f_c) * trace(D_p)
    if f_c <= f_min and f_c_dot < 0.0:
        f_c_dot = 0.0
    shear = double_dot(s, D_p) / sigma_e if sigma_e > 0.0 else 0.0
    return f_c_dot, k_omega * f_star * lode_factor(s, sigma_e) * max(shear, 0.0)
