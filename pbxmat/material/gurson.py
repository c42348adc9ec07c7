"""Porous (Gurson-Tvergaard) viscoplasticity with a Johnson-Cook matrix strength (docs/model.md
section 4).

Yield function, with the collapsible porosity f (the true porosity above its floor, f_c - f_min),
the shear damage f_sh, f_star = f + f_sh, the matrix strength Y and the pressure sensitivity
alpha_p of the shear term (v3; alpha_p = 0 is the v2 surface), <p> = max(p, 0):

    Phi = (sigma_e / (Y + alpha_p <p>))^2 + 2 q1 (f cosh(3 q2 p / (2 Y)) + f_sh) - (1 + q3 f_star^2)

Only the shear term sees the confinement: at s = 0 the surface is the v2 one, so the
Carroll-Holt collapse pressure (2 Y / 3) ln(1/f) is unchanged.  Only the porosity that can
collapse carries the pressure term: the shear damage changes no volume (docs/model.md section 6),
so it softens the surface at its p = 0 value, and neither it nor the porosity at its floor makes
a dense matrix yield under pressure alone (docs/model.md, "Deviation: the pressure term of the
Gurson surface").

Rate dependence.  docs/model.md section 4 gives Y_M = Y_s (1 + C ln(max(eps_dot/eps_dot0, 1))) with
the static
strength Y_s = sigma0 + h (eps_p + 1e-6)^n.  pbxmat reads this law as a viscoplastic (overstress)
flow rule: the matrix flow stress Y_flow(sigma, f) is the Y at which Phi = 0, and the matrix
plastic strain rate is the rate at which the Johnson-Cook strength equals it,

    eps_p_dot = eps_dot0 [exp((Y_flow / Y_s - 1) / C) - 1]    for Y_flow > Y_s, else 0,

i.e. Y_flow = Y_s (1 + C ln(1 + eps_p_dot / eps_dot0)): the paper's law with max(r, 1) smoothed
to 1 + r (a 3.5 % difference at r = 1, below 0.2 % above r = 100; docs/model.md).  C > 0 makes
this an ODE without a yield-surface switch; C -> 0 is the rate-independent limit.
Flow D_p = dgamma n with the direction

    n = 3 s / (Y + alpha_p <p>)^2 - (q1 q2 f / Y) sinh(3 q2 p / (2 Y)) I

(associated for alpha_p = 0; for alpha_p > 0 the derivative of the shear term's denominator is
left out, so confinement strengthens the matrix without dilatancy: docs/model.md section 4), and
dgamma from the work equivalence (1 - f_star) (Y + alpha_p <p>) eps_p_dot = sigma : D_p (the
matrix dissipates its shear strength times its plastic strain rate).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, vectorize

#: cap of the exponent of the overstress law (exp(40) = 2.4e17): keeps trial states finite
MAX_OVERSTRESS_EXPONENT = 40.0
#: cap of the cosh argument (cosh(700) is finite; beyond, Phi > 0 by far anyway)
MAX_COSH_ARGUMENT = 700.0


@vectorize(cache=True)
def static_strength(eps_p: float, sigma0: float, h: float, n_JC: float) -> float:
    """Rate-free matrix strength Y_s = sigma0 + h (eps_p + 1e-6)^n_JC [Pa]."""
    return sigma0 + h * (max(eps_p, 0.0) + 1e-6) ** n_JC


@vectorize(cache=True)
def johnson_cook_strength(Y_s: float, eps_dot: float, C_JC: float, eps_dot0: float) -> float:
    """Y_M = Y_s (1 + C ln(1 + eps_dot/eps_dot0)) [Pa]: the smoothed docs/model.md section 4 law."""
    return Y_s * (1.0 + C_JC * math.log1p(max(eps_dot, 0.0) / eps_dot0))


@vectorize(cache=True)
def yield_function(sigma_e: float, p: float, Y: float, f: float, f_sh: float, q1: float,
                   q2: float, q3: float, alpha_p: float) -> float:
    """Gurson-Tvergaard Phi [-] (negative inside the surface) with the v3 pressure term, the
    collapsible porosity f and the shear damage f_sh (module docstring)."""
    shear = Y + alpha_p * max(p, 0.0)
    u = min(1.5 * q2 * abs(p) / Y, MAX_COSH_ARGUMENT)
    return (sigma_e / shear) ** 2 + 2.0 * q1 * (f * math.cosh(u) + f_sh) \
        - (1.0 + q3 * (f + f_sh) ** 2)


@vectorize(cache=True)
def flow_stress(sigma_e: float, p: float, f: float, f_sh: float, q1: float, q2: float,
                q3: float, alpha_p: float) -> float:
    """Matrix flow stress: the Y > 0 with Phi(sigma, Y) = 0 [Pa] (0 where no Y > 0 solves it),
    for the collapsible porosity f and the shear damage f_sh.

    Phi decreases and is convex in Y, so Newton's method from a lower bound converges
    monotonically.  The lower bound is the larger of the two one-term roots (the shear term's
    less alpha_p <p>).
    """
    a = 1.5 * q2 * abs(p)
    shift = alpha_p * max(p, 0.0)
    rhs = 1.0 + q3 * (f + f_sh) ** 2 - 2.0 * q1 * f_sh
    lo_dev = sigma_e / math.sqrt(max(rhs - 2.0 * q1 * f, 1e-12)) - shift
    lo_vol = 0.0
    if f > 0.0:
        acosh = math.acosh(max(rhs / (2.0 * q1 * f), 1.0))
        if acosh > 0.0:
            lo_vol = a / acosh
    Y = max(lo_dev, lo_vol)
    if Y <= 0.0:
        return 0.0
    two_q1_f = 2.0 * q1 * f
    for _ in range(30):
        u = min(a / Y, MAX_COSH_ARGUMENT)
        shear = Y + shift
        phi = (sigma_e / shear) ** 2 + two_q1_f * math.cosh(u) - rhs
        dphi = -2.0 * sigma_e**2 / shear**3 - two_q1_f * math.sinh(u) * u / Y
        step = -phi / (dphi if dphi < 0.0 else -1.0)
        Y = Y + max(step, 0.0)
        if abs(step) <= 1e-13 * Y:
            break
    return Y


@vectorize(cache=True)
def plastic_strain_rate(Y_flow: float, Y_s: float, C_JC: float, eps_dot0: float) -> float:
    """Matrix equivalent plastic strain rate of the overstress law [1/s] (>= 0)."""
    x = min((Y_flow / Y_s - 1.0) / C_JC, MAX_OVERSTRESS_EXPONENT)
    return eps_dot0 * max(math.expm1(x), 0.0)


@njit(cache=True)
def plastic_flow(s: np.ndarray, p: float, sigma_e: float, f: float, f_sh: float,
                 eps_p: float, sigma0: float, h: float, n_JC: float, C_JC: float,
                 eps_dot0: float, q1: float, q2: float, q3: float, alpha_p: float,
                 D_p: np.ndarray) -> tuple[float, float, float]:
    """Plastic strain rate tensor of one point and the quantities that go with it.

    Parameters
    ----------
    s : (6,) deviatoric stress [Pa]; p : pressure [Pa]; sigma_e : von Mises stress [Pa]
    f : collapsible porosity f_c - f_min [-]; f_sh : shear damage [-] (f_star = f + f_sh)
    eps_p : matrix equivalent plastic strain [-]
    sigma0, h, n_JC, C_JC, eps_dot0, q1, q2, q3, alpha_p : the ``plasticity`` parameters
    D_p : (6,) output, the plastic strain rate [1/s]

    Returns
    -------
    (eps_p_dot [1/s], Y_M [Pa] (the flow stress while flowing, else Y_s), plastic power
    sigma : D_p [W/m^3])
    """
    Y_s = static_strength(eps_p, sigma0, h, n_JC)
    for k in range(6):
        D_p[k] = 0.0
    if yield_function(sigma_e, p, Y_s, f, f_sh, q1, q2, q3, alpha_p) <= 0.0:
        return 0.0, Y_s, 0.0
    Y_flow = flow_stress(sigma_e, p, f, f_sh, q1, q2, q3, alpha_p)
    eps_p_dot = plastic_strain_rate(Y_flow, Y_s, C_JC, eps_dot0)
    if not eps_p_dot > 0.0:
        return 0.0, Y_s, 0.0
    shear = Y_flow + alpha_p * max(p, 0.0)
    vol = (q1 * q2 * f / Y_flow) * math.sinh(1.5 * q2 * p / Y_flow)
    # sigma : n = 2 sigma_e^2 / shear^2 + 3 p vol >= 0
    sigma_n_dir = 2.0 * sigma_e**2 / shear**2 + 3.0 * p * vol
    power = (1.0 - f - f_sh) * shear * eps_p_dot
    dgamma = power / sigma_n_dir
    # the direction of the deviator of s: a trace of s (a difference quotient's increment of
    # one normal component, a corrector's iterate) changes no volume (docs/model.md appendix A,
    # "The porosity floor")
    third = (s[0] + s[1] + s[2]) / 3.0
    for k in range(6):
        D_p[k] = dgamma * 3.0 * (s[k] - (third if k < 3 else 0.0)) / shear**2
    for k in range(3):
        D_p[k] -= dgamma * vol
    return eps_p_dot, Y_flow, power
