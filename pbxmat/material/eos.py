"""Porous Mie-Grueneisen equation of state (docs/model.md section 5).

    p = (1 - f_c) p_s(rho_s, e),   rho_s = rho / (1 - f_c),   eta = 1 - rho_s0 / rho_s
    p_s = rho_s0 c_B^2 eta (1 - Gamma eta / 2) / (1 - s_H eta)^2 + Gamma rho_s0 e   (eta > 0)
    p_s = rho_s0 c_B^2 eta + Gamma rho_s0 e                                         (eta <= 0)

with the spall cutoff p >= -p_spall.  e is the specific internal energy from the reference state
[J/kg], so p = 0 at rest.  Returned with the partial derivatives the mixed-control tangent needs.
Compiled kernels of one state.
"""

from __future__ import annotations

from numba import njit

from pbxmat.kernel_cache import internal


@internal
def mie_gruneisen(rho_s: float, e: float, rho_s0: float, c_B: float, s_H: float,
                  Gamma: float) -> tuple[float, float, float]:
    """Dense-matrix pressure p_s [Pa] with dp_s/drho_s [Pa m^3/kg] and dp_s/de [Pa kg/J]."""
    eta = 1.0 - rho_s0 / rho_s
    deta = rho_s0 / rho_s**2
    k = rho_s0 * c_B**2
    if eta > 0.0:
        den = 1.0 - s_H * eta
        hug = k * eta * (1.0 - 0.5 * Gamma * eta) / den**2
        dhug = k * ((1.0 - Gamma * eta) / den**2
                    + 2.0 * s_H * eta * (1.0 - 0.5 * Gamma * eta) / den**3)
    else:
        hug = k * eta
        dhug = k
    return hug + Gamma * rho_s0 * e, dhug * deta, Gamma * rho_s0


@njit(cache=True)
def porous_pressure(rho: float, f_c: float, e: float, rho_s0: float, c_B: float, s_H: float,
                    Gamma: float, p_spall: float) -> tuple[float, float, float, float]:
    """p = (1 - f_c) p_s(rho/(1 - f_c), e) with the spall cutoff (docs/model.md section 5).

    Returns
    -------
    (p [Pa], dp/drho [Pa m^3/kg], dp/de [Pa kg/J], dp/df_c [Pa]), each partial derivative at
    fixed other arguments (zero on the spall cutoff); rho dp/drho is the tangent bulk modulus.
    """
    one_f = 1.0 - f_c
    rho_s = rho / one_f
    p_s, dps_drhos, dps_de = mie_gruneisen(rho_s, e, rho_s0, c_B, s_H, Gamma)
    p = one_f * p_s
    if p < -p_spall:
        return -p_spall, 0.0, 0.0, 0.0
    # dp/drho = (1 - f) dp_s/drho_s / (1 - f)
    return p, dps_drhos, one_f * dps_de, -p_s + one_f * dps_drhos * rho / one_f**2
