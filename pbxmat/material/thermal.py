"""Bulk temperature, internal energy and reaction (docs/model.md section 8).

    rho c_v dT_b/dt = rho c_v (dT_b/dt)_mech + rho Q_r dlam/dt
    rho c_v (dT_b/dt)_mech = chi (sigma:D_p + W_ve + W_cr) - w_f
                             - Gamma_s rho c_v T_b (tr D - tr D_p)
    rho de/dt = sigma : D + rho Q_r dlam/dt
    dlam_a/dt = Z (1 - lam) exp(-T_a / T_b)
    dlam/dt   = dlam_a/dt + S_v r_b(p) (1 - lam)     (burn term only once Tc is reached)

S_v = 2 pi c^2 N_c is the crack-face area per volume [1/m] and r_b = r0 (p / 1 MPa)^n_b [m/s].
w_f is the heat the crack faces take (docs/model.md section 7.1).  All of the reaction heat,
the burn's included, goes to T_b (v4: T_b is the temperature of the reacting mixture) and to e
(and so to the pressure).  The rates are ufuncs (scalars or arrays).
"""

from __future__ import annotations

import math

from numba import vectorize

P_REF_BURN = 1.0e6  # Pa: reference pressure of the burn-rate law


def crack_density(nu: float, a_cr: float) -> float:
    """N_c = 15 (2 - nu) / (32 (1 - nu) a_cr^3) [1/m^3] (docs/model.md section 2,
    Budiansky-O'Connell)."""
    return 15.0 * (2.0 - nu) / (32.0 * (1.0 - nu) * a_cr**3)


@vectorize(cache=True)
def arrhenius_rate(T: float, progress: float, Z: float, T_a: float) -> float:
    """Z (1 - progress) exp(-T_a / T) [1/s]."""
    return Z * (1.0 - progress) * math.exp(-T_a / max(T, 1.0))


@vectorize(cache=True)
def burn_rate(p: float, lam: float, c: float, N_c: float, r0: float, n_b: float) -> float:
    """Surface burning from the crack faces S_v r_b(p) (1 - lam) [1/s] (0 in tension)."""
    S_v = 2.0 * math.pi * c**2 * N_c
    return S_v * r0 * (max(p, 0.0) / P_REF_BURN) ** n_b * (1.0 - lam)


@vectorize(cache=True)
def mechanical_heating(chi: float, plastic_power: float, W_ve: float, W_cr: float,
                       face_heat: float, Gamma_s: float, rho: float, c_v: float, T_b: float,
                       tr_D: float, tr_Dp: float) -> float:
    """(dT_b/dt)_mech [K/s]: inelastic heating less the share ``face_heat`` [W/m^3] that the
    crack faces take (docs/model.md section 7.1), and thermoelastic coupling."""
    heat = chi * (plastic_power + W_ve + W_cr) - face_heat
    return heat / (rho * c_v) - Gamma_s * T_b * (tr_D - tr_Dp)
