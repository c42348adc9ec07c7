"""Generalized Maxwell deviatoric response with crack softening: Visco-SCRAM (docs/model.md section
2).

With x = (c/a_cr)^3 and the elastic deviatoric strain rate e* = D' - D'_p:

    s_dot    = [2 G e* - sum_n r_n s_n - 3 x (c_dot/c) s] / (1 + x)
    s_n_dot  = 2 G_n e* - r_n s_n - (G_n/G) [3 x (c_dot/c) s + x s_dot]

so that sum_n s_n_dot = s_dot.  Stresses in Pa, rates in Pa/s.  Compiled kernels on one point:
``s_n`` is (5, 6), tensors are (6,).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from pbxmat.kernel_cache import internal
from pbxmat.material.tensors import double_dot
from pbxmat.scratch import local_vector

#: the five element moduli [Pa] or rates [1/s]: a tuple in the kernels (``MaterialConstants``
#: holds no array, docs/model.md "Compiled kernels"), an array from Python
Moduli = np.ndarray | tuple[float, ...]


@internal
def crack_compliance(c: float, a_cr: float) -> float:
    """x = (c/a_cr)^3 [-], the crack compliance factor (scalars or arrays)."""
    return (c / a_cr) ** 3


@njit(cache=True)
def damage(c: float, a_cr: float) -> float:
    """Microcrack damage d_cr = c^3 / (a_cr^3 + c^3) [-], in [0, 1) (scalars or arrays)."""
    x = (c / a_cr) ** 3
    return x / (1.0 + x)


@internal(inline=True)
def total_modulus(G_n: Moduli) -> float:
    """sum(G_n) [Pa] of the five element moduli, added in order from 0 (``ndarray.sum``'s
    arithmetic, for an array or a tuple)."""
    G = 0.0
    for n in range(5):
        G += G_n[n]
    return G


@internal
def deviatoric_stress_rate(s_n: np.ndarray, e_star: np.ndarray, c: float, c_dot: float,
                           G_n: Moduli, r_n: Moduli, a_cr: float,
                           s_dot: np.ndarray, growth: np.ndarray) -> float:
    """The rate of the total deviatoric stress alone, into ``s_dot`` (6,) [Pa/s].

    Also fills ``growth`` (6,) with the crack-growth term 3 x (c_dot/c) s [Pa/s] and returns
    x [-], which the element rates reuse.  Arguments as for :func:`maxwell_rates`.
    """
    G = total_modulus(G_n)
    x = (c / a_cr) ** 3
    k = 3.0 * x * (c_dot / c)
    for j in range(6):
        s = 0.0
        relax = 0.0
        for n in range(5):
            s += s_n[n, j]
            relax += r_n[n] * s_n[n, j]
        growth[j] = k * s
        s_dot[j] = (2.0 * G * e_star[j] - relax - growth[j]) / (1.0 + x)
    return x


@njit(cache=True)
def maxwell_rates(s_n: np.ndarray, e_star: np.ndarray, c: float, c_dot: float,
                  G_n: Moduli, r_n: Moduli, a_cr: float, s_n_dot: np.ndarray,
                  s_dot: np.ndarray) -> None:
    """Rates of the Maxwell element stresses and of their sum.

    Parameters
    ----------
    s_n : (5, 6) element deviatoric stresses [Pa]
    e_star : (6,) elastic deviatoric strain rate D' - D'_p [1/s]
    c, c_dot : crack radius [m] and its rate [m/s]
    G_n, r_n : (5,) element shear moduli [Pa] and relaxation rates [1/s]
    a_cr : crack parameter [m]
    s_n_dot : (5, 6) output, element stress rates [Pa/s]
    s_dot : (6,) output, their sum [Pa/s] (:func:`deviatoric_stress_rate`)
    """
    growth = local_vector(6)
    x = deviatoric_stress_rate(s_n, e_star, c, c_dot, G_n, r_n, a_cr, s_dot, growth)
    G = total_modulus(G_n)
    for n in range(5):
        share = G_n[n] / G
        for j in range(6):
            s_n_dot[n, j] = (2.0 * G_n[n] * e_star[j] - r_n[n] * s_n[n, j]
                             - share * (growth[j] + x * s_dot[j]))


@njit(cache=True)
def viscous_heating(s_n: np.ndarray, G_n: Moduli, r_n: Moduli) -> float:
    """W_ve = sum_n r_n s_n:s_n / (2 G_n) [W/m^3], >= 0."""
    total = 0.0
    for n in range(5):
        total += double_dot(s_n[n], s_n[n]) * (r_n[n] / (2.0 * G_n[n]))
    return total


@njit(cache=True)
def crack_dissipation(s: np.ndarray, c: float, c_dot: float, G: float, a_cr: float) -> float:
    """W_cr = 3 c^2 c_dot (s:s) / (4 G a_cr^3) [W/m^3], >= 0 (cracks never heal)."""
    return 3.0 * c**2 * c_dot * double_dot(s, s) / (4.0 * G * a_cr**3)


@internal
def crack_strain_power(s: np.ndarray, s_dot: np.ndarray, c: float, c_dot: float, G: float,
                       a_cr: float) -> float:
    """s : d/dt[(c/a_cr)^3 s / (2G)] [W/m^3]: the crack work rate (reversible part included).

    Used only as the upper bound of the friction heat of the crack hot spot (docs/model.md section
    7.1);
    it is negative on unloading, so it never heats.
    """
    x = (c / a_cr) ** 3
    return (3.0 * x * (c_dot / c) * double_dot(s, s) + x * double_dot(s, s_dot)) / (2.0 * G)
