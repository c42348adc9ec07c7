"""The coupled mechanical-thermal material point (docs/model.md sections 1-6 and 8).

The rates of one point's state ``y`` (``STATE_LAYOUT``) for a strain rate ``D`` (6,) [1/s] come
from two compiled kernels:

- :func:`state_terms` (y -> info): everything that depends on the state alone (EOS, plastic
  flow, dominant crack and its growth, porosity, reaction, dissipation rates, the stiffness of
  the stress rate), written into one ``INFO_LAYOUT`` row;
- :func:`rates_at` (y, info, D -> ydot): the viscoelastic stress rates, energy, density,
  pressure and temperature rates at the strain rate D.  The stress rate is affine in D (the
  crack-speed law sees the strain rate through a first-order lag, docs/model.md), so
  :func:`tangent` gives its exact derivative and :func:`stress_rate_at` the stress rate alone.

``MaterialModel`` gathers the constants (:class:`MaterialConstants`) and offers the same
operations on arrays of points (``state_terms(Y)``, ``rates(Y, D)``, ...) for the driver, the
tables and the tests; the mixed-control solve (``pbxmat.point.control``) and the drop-weight
column (``pbxmat.dropweight.column``) call the kernels directly.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from pbxmat.kernel_cache import internal
from pbxmat.material import crack_growth, dominant_crack, eos, gurson, porosity, thermal
from pbxmat.material.state import (
    I_A,
    I_C,
    I_CDOT,
    I_CONTACT,
    I_DAMAGE,
    I_DEV,
    I_DP,
    I_DPDE,
    I_DPDF,
    I_DPDRHO,
    I_EPDOT,
    I_EPSDOTEFF,
    I_FCDOT,
    I_FSHDOT,
    I_FSTAR,
    I_K,
    I_KT,
    I_LAMADOT,
    I_LAMDOT,
    I_LOCK,
    I_LOCKTH,
    I_MU,
    I_N1,
    I_N3,
    I_P,
    I_QEL,
    I_QP,
    I_RATE,
    I_RHO,
    I_SIGDOT,
    I_SIGE,
    I_SIGN,
    I_SLIP,
    I_SLIPRATE,
    I_STIFF,
    I_STRESS,
    I_TAU,
    I_TAUEFF,
    I_TB,
    I_TMECHDOT,
    I_TYPE,
    I_VEL,
    I_VP,
    I_WAVE,
    I_WCR,
    I_WFRIC,
    I_WP,
    I_WVE,
    I_YM,
    INFO_LAYOUT,
    INFO_SIZE,
    S_C,
    S_E,
    S_EPSP,
    S_FACEHEAT,
    S_FC,
    S_FSH,
    S_LAM,
    S_LAMA,
    S_PSTRAIN,
    S_RATE,
    S_RHO,
    S_SLIDE,
    S_SN,
    S_STRAIN,
    S_TB,
    S_TMECH,
    S_WCR,
    S_WCRWORK,
    S_WFRIC,
    S_WP,
    S_WVE,
    S_WWORK,
    STATE_LAYOUT,
    STATE_SIZE,
    StateLayout,
)
from pbxmat.material.tensors import (
    deviator_into,
    double_dot,
    normal_component,
    principal_axes,
    trace,
)
from pbxmat.material.viscoelastic import (
    crack_dissipation,
    crack_strain_power,
    deviatoric_stress_rate,
    maxwell_rates,
    viscous_heating,
)
from pbxmat.parameters import Parameters
from pbxmat.scratch import borrowed_matrix, local_vector

#: f_star is kept below this share of 1/q1, where the Gurson surface shrinks to a point
F_STAR_CAP = 0.9
#: the lags of tau_rate (the crack-speed rate rate_seen and the sliding state) enter the
#: stiffness rate as LAG_STIFFNESS / tau_rate: forward Euler on a linear relaxation is stable for
#: dt < 2 tau_rate, so a step with stiffness_rate dt <= 0.5 (the column's limit) has
#: dt <= 1.5 tau_rate and damps the lag's error by at least half per step (docs/model.md,
#: "runaway guards")
LAG_STIFFNESS = 1.0 / 3.0


class MaterialConstants(NamedTuple):
    """The numbers of the material kernels, in SI units (from a validated parameter set)."""

    G_n: tuple[float, ...]  # (5,) Maxwell element shear moduli [Pa]
    r_n: tuple[float, ...]  # (5,) relaxation rates [1/s]
    G: float               # instantaneous shear modulus sum(G_n) [Pa]
    r_max: float           # fastest relaxation rate [1/s]
    nu: float              # Poisson's ratio [-]
    a_cr: float            # crack parameter [m]
    m: float               # crack-growth exponent [-]
    v_max: float           # terminal crack speed [m/s]
    beta_v: float          # crack-speed prefactor [m/s]
    alpha_v: float         # crack-speed exponent [-]
    K0: float              # crack-growth threshold [Pa m^0.5]
    mu_s: float            # static crack-face friction [-]
    mu_d: float            # kinetic crack-face friction [-]
    tau_rate: float        # lag of the crack-speed rate [s]
    q1: float
    q2: float
    q3: float              # Tvergaard's coefficients [-]
    sigma0: float          # matrix strength at eps_dot0 [Pa]
    h: float               # hardening modulus [Pa]
    n_JC: float            # hardening exponent [-]
    C_JC: float            # rate coefficient [-]
    eps_dot0: float        # reference strain rate [1/s]
    k_omega: float         # shear-porosity coefficient [-]
    alpha_p: float         # pressure sensitivity of the shear strength [-]
    f_min: float           # porosity floor of the collapse [-]
    f_star_max: float      # cap of f_star [-]
    rho_s0: float          # dense-matrix reference density [kg/m^3]
    c_B: float             # EOS bulk sound speed [m/s]
    s_H: float             # Hugoniot slope [-]
    Gamma_s: float         # Grueneisen coefficient [-]
    p_spall: float         # spall cutoff [Pa]
    c_v: float             # specific heat [J/(kg K)]
    chi: float             # share of inelastic work turned into heat [-]
    Z: float               # Arrhenius prefactor [1/s]
    T_a: float             # activation temperature [K]
    Q_r: float             # heat of reaction [J/kg]
    r0: float              # burn rate at 1 MPa [m/s]
    n_b: float             # burn-rate pressure exponent [-]
    N_c: float             # crack number density [1/m^3]
    slip_factor: float     # 16 (1 - nu) / (3 pi (2 - nu)) [-]
    kappa_v: float         # sliding-speed factor of the elastic slip, 1/(active share) [-]
    beta_p: float          # factor of the sliding from the plastic shear [-]
    a_p: float             # active share of the cracks that carry it [-]
    reactive: bool         # reaction terms on (False: the inert run of the P-jump criterion)

    @classmethod
    def from_parameters(cls, params: Parameters, reactive: bool = True) -> MaterialConstants:
        """The constants of a validated parameter set (docs/model.md section 11)."""
        G_n = np.asarray(params.viscoelastic.G_n, dtype=float)
        r_n = np.asarray(params.viscoelastic.r_n, dtype=float)
        nu = float(params.elastic.nu)
        cr, pl, eq, th, re = (params.crack, params.plasticity, params.eos, params.thermal,
                              params.reaction)
        return cls(
            G_n=tuple(float(g) for g in G_n), r_n=tuple(float(r) for r in r_n),
            G=float(G_n.sum()), r_max=float(r_n.max()), nu=nu, a_cr=cr.a_cr,
            m=cr.m, v_max=cr.v_max, beta_v=cr.beta_v, alpha_v=cr.alpha_v, K0=cr.K0,
            mu_s=cr.mu_s, mu_d=cr.mu_d, tau_rate=cr.tau_rate, q1=pl.q1, q2=pl.q2, q3=pl.q3,
            sigma0=pl.sigma0, h=pl.h, n_JC=pl.n_JC, C_JC=pl.C_JC, eps_dot0=pl.eps_dot0,
            k_omega=pl.k_omega, alpha_p=pl.alpha_p, f_min=porosity.F_MIN_RATIO * pl.f0,
            f_star_max=F_STAR_CAP / pl.q1,
            rho_s0=params.rho_s0, c_B=params.c_B, s_H=eq.s_H, Gamma_s=eq.Gamma_s,
            p_spall=eq.p_spall, c_v=th.c_v, chi=th.chi, Z=re.Z, T_a=re.T_a, Q_r=re.Q_r,
            r0=re.r0, n_b=re.n_b, N_c=thermal.crack_density(nu, cr.a_cr),
            slip_factor=16.0 * (1.0 - nu) / (3.0 * math.pi * (2.0 - nu)),
            kappa_v=params.hotspot.kappa_v, beta_p=params.hotspot.beta_p, a_p=params.hotspot.a_p,
            reactive=reactive)


# -- kernels of one point ------------------------------------------------------------------------
@internal
def friction_in_force(sliding: float, K: MaterialConstants) -> float:
    """mu = mu_s + (mu_k - mu_s) sliding [-]: static friction until the crack slides, kinetic
    friction mu_k = min(mu_d, mu_s) while it slides (docs/model.md section 7.1, v3).  A kinetic
    friction above the static one would re-lock a crack as soon as it slides and unlock it as
    soon as it sticks, without end; it is read as equal to the static one.  The state enters
    clipped to [0, 1], so mu stays between mu_k and mu_s whatever the integrator does to the
    state between two of its corrections (docs/model.md section 7.1)."""
    return K.mu_s + (min(K.mu_d, K.mu_s) - K.mu_s) * min(max(sliding, 0.0), 1.0)


@internal
def slip_drive(sigma1: float, sigma3: float, mu: float) -> float:
    """<tau - mu |sigma_n|> = <R_m S + mu pbar> on the friction plane tan 2theta = 1/mu [Pa]
    (S = sqrt(1 + mu^2); docs/model.md sections 3, 7.1)."""
    S = math.sqrt(1.0 + mu**2)
    return max(0.5 * (sigma1 - sigma3) * S + 0.5 * mu * (sigma1 + sigma3), 0.0)


@internal
def slip(sigma1: float, sigma3: float, c: float, mu: float, K: MaterialConstants) -> float:
    """Mean slip of a closed penny crack on the friction plane [m] (docs/model.md section 7.1).

    delta = 16 (1-nu) / (3 pi (2-nu)) <tau - mu |sigma_n|> c / G_eff with the friction mu in
    force.  Its rate is :func:`slip_rate`.
    """
    G_eff = K.G / (1.0 + (c / K.a_cr) ** 3)
    return K.slip_factor * slip_drive(sigma1, sigma3, mu) * c / G_eff


@internal
def explicit_stiffness(K: MaterialConstants) -> float:
    """The stiffness rate [1/s] of the state's rates without the plastic flow: the fastest Maxwell
    element and the lags of tau_rate (LAG_STIFFNESS / tau_rate; docs/model.md, "runaway
    guards")."""
    return max(K.r_max, LAG_STIFFNESS / K.tau_rate)


@internal
def plastic_stiffness(G_eff: float, eps_p_dot: float, Y_M: float, K: MaterialConstants) -> float:
    """The stiffness rate [1/s] of the overstress law at the matrix plastic strain rate eps_p_dot
    [1/s], flow stress Y_M [Pa] and effective shear modulus G_eff [Pa]: 3 G_eff eps_p_dot /
    (C_JC Y_M), the rate at which the plastic flow relaxes its own overstress (docs/model.md,
    "runaway guards")."""
    return 3.0 * G_eff * eps_p_dot / (K.C_JC * max(Y_M, 1.0))


@njit(cache=True)
def state_terms(y: np.ndarray, burning: bool, K: MaterialConstants, info: np.ndarray) -> None:
    """Everything in the rates of the state y (STATE_SIZE,) that does not depend on the strain
    rate, written into the ``INFO_LAYOUT`` row ``info`` (its strain-rate slots are left as
    they are)."""
    s = info[I_DEV:I_DEV + 6]
    for j in range(6):
        acc = 0.0
        for n in range(5):
            acc += y[S_SN + 6 * n + j]
        s[j] = acc
    c = y[S_C]
    f_c = y[S_FC]
    rho = y[S_RHO]
    T_b = y[S_TB]
    lam = y[S_LAM]

    pres, dp_drho, dp_de, dp_df = eos.porous_pressure(rho, f_c, y[S_E], K.rho_s0, K.c_B,
                                                      K.s_H, K.Gamma_s, K.p_spall)
    sigma = info[I_STRESS:I_STRESS + 6]
    for j in range(6):
        sigma[j] = s[j]
    for j in range(3):
        sigma[j] -= pres
    sigma_e = math.sqrt(1.5 * max(double_dot(s, s), 0.0))
    # the porosity that can collapse, f_c above its floor, carries the Gurson surface's pressure
    # term; the shear damage f_sh softens it at its p = 0 value (docs/model.md section 4).
    # f_sh >= 0 by its law but for round-off: it enters unclipped, so that an axisymmetric
    # state (f_sh = 0, omega = 0) is no kink of the rates
    f_void = min(max(y[S_FC] - K.f_min, 0.0), K.f_star_max)
    f_star = min(f_void + y[S_FSH], K.f_star_max)

    # plasticity (docs/model.md section 4)
    D_p = info[I_DP:I_DP + 6]
    eps_p_dot, Y_M, power = gurson.plastic_flow(
        s, pres, sigma_e, f_void, f_star - f_void, y[S_EPSP], K.sigma0, K.h, K.n_JC, K.C_JC,
        K.eps_dot0, K.q1, K.q2, K.q3, K.alpha_p, D_p)

    # dominant crack and growth (docs/model.md section 3) under the friction in force (7.1); the
    # crack-speed law sees the lagged rate
    s1, _, s3 = principal_axes(sigma, info[I_N1:I_N1 + 3], info[I_N3:I_N3 + 3])
    mu = friction_in_force(y[S_SLIDE], K)
    crack_type, g, sigma_n, tau = dominant_crack.crack_types(s1, s3, K.nu, mu)
    K_I = crack_growth.stress_intensity(c, g)
    rate_seen = y[S_RATE]
    v_res = crack_growth.crack_speed_limit(rate_seen, K.beta_v, K.alpha_v, K.v_max)
    c_dot = crack_growth.growth_rate(K_I, K.K0, K.m, v_res)

    # viscoelastic dissipation (docs/model.md section 2)
    s_n = borrowed_matrix(y, S_SN, 5, 6)
    W_ve = viscous_heating(s_n, K.G_n, K.r_n)
    W_cr = crack_dissipation(s, c, c_dot, K.G, K.a_cr)

    # porosity (docs/model.md section 6)
    f_c_dot, f_sh_dot = porosity.porosity_rates(f_c, f_star, s, sigma_e, D_p, K.k_omega,
                                                K.f_min)

    # reaction (docs/model.md section 8)
    lam_a_dot = 0.0
    burn = 0.0
    if K.reactive:
        lam_a_dot = thermal.arrhenius_rate(T_b, lam, K.Z, K.T_a)
        if burning:
            burn = thermal.burn_rate(pres, lam, c, K.N_c, K.r0, K.n_b)

    x = (c / K.a_cr) ** 3
    G_eff = K.G / (1.0 + x)
    info[I_P] = pres
    info[I_DPDRHO] = dp_drho
    info[I_DPDE] = dp_de
    info[I_DPDF] = dp_df
    info[I_SIGE] = sigma_e
    info[I_YM] = Y_M
    info[I_FSTAR] = f_star
    info[I_DAMAGE] = x / (1.0 + x)
    info[I_C] = c
    info[I_CDOT] = c_dot
    info[I_TYPE] = crack_type
    info[I_K] = K_I
    info[I_SIGN] = sigma_n
    info[I_TAU] = tau
    # crack-face contact (docs/model.md section 7.1): only a closed shear crack (type IV) rubs
    info[I_CONTACT] = max(-sigma_n, 0.0) if crack_type == 4 else 0.0
    info[I_SLIP] = slip(s1, s3, c, mu, K)
    info[I_MU] = mu
    pbar = 0.5 * (s1 + s3)
    info[I_LOCK] = 0.5 * (s1 - s3) / -pbar if pbar < 0.0 else 0.0
    info[I_LOCKTH] = mu / math.sqrt(1.0 + mu**2)
    info[I_TAUEFF] = slip_drive(s1, s3, mu)
    info[I_WVE] = W_ve
    info[I_WP] = power
    info[I_WCR] = W_cr
    info[I_EPDOT] = eps_p_dot
    info[I_FCDOT] = f_c_dot
    info[I_FSHDOT] = f_sh_dot
    info[I_LAMADOT] = lam_a_dot
    info[I_LAMDOT] = lam_a_dot + burn
    info[I_TB] = T_b
    info[I_A] = 2.0 * G_eff
    info[I_KT] = rho * dp_drho
    info[I_RHO] = rho
    info[I_WAVE] = rho * dp_drho + 4.0 / 3.0 * G_eff
    info[I_STIFF] = max(explicit_stiffness(K), plastic_stiffness(G_eff, eps_p_dot, Y_M, K))
    info[I_RATE] = rate_seen


@internal
def _volumetric_rates(info: np.ndarray, D: np.ndarray,
                      K: MaterialConstants) -> tuple[float, float, float, float, float]:
    """tr D [1/s], the stress power sigma : D [W/m^3], e_dot [J/(kg s)], rho_dot
    [kg/(m^3 s)] and p_dot [Pa/s] (docs/model.md section 5) at the strain rate D (6,)."""
    rho = info[I_RHO]
    tr_D = trace(D)
    stress_power = double_dot(info[I_STRESS:I_STRESS + 6], D)
    e_dot = stress_power / rho + K.Q_r * info[I_LAMDOT]
    rho_dot = -rho * tr_D
    p_dot = info[I_DPDRHO] * rho_dot + info[I_DPDE] * e_dot + info[I_DPDF] * info[I_FCDOT]
    return tr_D, stress_power, e_dot, rho_dot, p_dot


@internal
def _elastic_deviator_rate(info: np.ndarray, D: np.ndarray, D_dev: np.ndarray,
                           e_star: np.ndarray) -> None:
    """D' and the elastic deviatoric strain rate e* = D' - D'_p (6,) [1/s]."""
    third = trace(D) / 3.0
    third_p = (info[I_DP] + info[I_DP + 1] + info[I_DP + 2]) / 3.0
    for k in range(6):
        D_dev[k] = D[k] - (third if k < 3 else 0.0)
        e_star[k] = D_dev[k] - (info[I_DP + k] - (third_p if k < 3 else 0.0))


@njit(cache=True)
def stress_rate_at(y: np.ndarray, info: np.ndarray, D: np.ndarray, K: MaterialConstants,
                   sigma_dot: np.ndarray) -> None:
    """The stress rate (6,) [Pa/s] at the strain rate D (6,) [1/s] from the state's terms
    ``info``: ``rates_at``'s stress rate, bit for bit, at a fraction of its cost."""
    D_dev = local_vector(6)
    e_star = local_vector(6)
    growth = local_vector(6)
    _elastic_deviator_rate(info, D, D_dev, e_star)
    deviatoric_stress_rate(borrowed_matrix(y, S_SN, 5, 6), e_star, info[I_C], info[I_CDOT],
                           K.G_n, K.r_n, K.a_cr, sigma_dot, growth)
    p_dot = _volumetric_rates(info, D, K)[4]
    for k in range(3):
        sigma_dot[k] -= p_dot


@njit(cache=True)
def rates_at(y: np.ndarray, info: np.ndarray, D: np.ndarray, K: MaterialConstants,
             ydot: np.ndarray) -> None:
    """The state rate ``ydot`` (STATE_SIZE,) at the strain rate D (6,) [1/s] from the state's
    terms ``info`` (``state_terms``), whose strain-rate slots (stress_rate, T_mech_rate,
    eps_dot_eff) it fills."""
    D_dev = local_vector(6)
    e_star = local_vector(6)
    _elastic_deviator_rate(info, D, D_dev, e_star)
    eps_dot_eff = math.sqrt(1.5 * max(double_dot(D_dev, D_dev), 0.0))
    c, c_dot = info[I_C], info[I_CDOT]
    s = info[I_DEV:I_DEV + 6]

    # viscoelastic deviator (docs/model.md section 2)
    s_n_dot = borrowed_matrix(ydot, S_SN, 5, 6)
    s_dot = local_vector(6)
    maxwell_rates(borrowed_matrix(y, S_SN, 5, 6), e_star, c, c_dot, K.G_n, K.r_n, K.a_cr,
                  s_n_dot, s_dot)
    W_cr_work = crack_strain_power(s, s_dot, c, c_dot, K.G, K.a_cr)

    # energy, density, pressure rate
    tr_D, stress_power, e_dot, rho_dot, p_dot = _volumetric_rates(info, D, K)
    for k in range(6):
        info[I_SIGDOT + k] = s_dot[k] - (p_dot if k < 3 else 0.0)

    # crack-face friction (docs/model.md section 7.1): its heat per volume leaves the bulk heating
    slip_dot = slip_rate(info, K)
    friction_power = crack_face_friction(info, slip_dot, K)

    # bulk temperature (docs/model.md section 8): all of the reaction heat enters T_b (v4)
    tr_Dp = info[I_DP] + info[I_DP + 1] + info[I_DP + 2]
    T_mech_dot = thermal.mechanical_heating(K.chi, info[I_WP], info[I_WVE], info[I_WCR],
                                            friction_power, K.Gamma_s, info[I_RHO], K.c_v,
                                            info[I_TB], tr_D, tr_Dp)
    info[I_TMECHDOT] = T_mech_dot
    info[I_EPSDOTEFF] = eps_dot_eff

    for k in range(6):
        ydot[S_STRAIN + k] = D[k]
        ydot[S_PSTRAIN + k] = info[I_DP + k]
    ydot[S_C] = c_dot
    ydot[S_FC] = info[I_FCDOT]
    ydot[S_FSH] = info[I_FSHDOT]
    ydot[S_EPSP] = info[I_EPDOT]
    ydot[S_RHO] = rho_dot
    ydot[S_E] = e_dot
    ydot[S_TB] = T_mech_dot + K.Q_r * info[I_LAMDOT] / K.c_v
    ydot[S_LAMA] = info[I_LAMADOT]
    ydot[S_LAM] = info[I_LAMDOT]
    ydot[S_TMECH] = T_mech_dot
    ydot[S_WWORK] = stress_power
    ydot[S_WVE] = info[I_WVE]
    ydot[S_WP] = info[I_WP]
    ydot[S_WCR] = info[I_WCR]
    ydot[S_WCRWORK] = W_cr_work
    ydot[S_RATE] = (eps_dot_eff - y[S_RATE]) / K.tau_rate
    ydot[S_SLIDE] = _sliding_rate(y[S_SLIDE], info, K)
    ydot[S_WFRIC] = friction_power
    ydot[S_FACEHEAT] = info[I_QEL] + info[I_QP]


@internal
def lagged_rate_jacobian_row(J: np.ndarray, o: int, ydot: np.ndarray,
                             K: MaterialConstants) -> None:
    """Set the row of rate_seen in one point's block J[o:o + STATE_SIZE, o:o + STATE_SIZE] of a
    difference-quotient Jacobian to its chain-rule form from the block's strain rows, at the
    point's unperturbed rates ``ydot`` (STATE_SIZE,).

    rate_seen_dot = (eps_dot_eff - rate_seen) / tau_rate with eps_dot_eff = sqrt(3/2 D':D'),
    and the strain rows of the block are dD/dy (the strain's rate is D).  So
    d rate_seen_dot / dy_j = 3/2 D' : dD'/dy_j / (eps_dot_eff tau_rate) - delta_j / tau_rate.
    A difference quotient of the norm itself is wrong wherever an increment moves D by more
    than D: under mixed control the imposed stress is held by a Baumgarte relaxation, so an
    increment of a stress or of the density (0.1 Pa, 1e-5 kg/m^3: 0.1-120 Pa of stress) moves
    D by up to 0.02 1/s, fifteen times a quasi-static 1e-3 1/s, where |D'| is far from linear
    (docs/model.md appendix A).  At D' = 0, where the norm has its kink, the row is kept."""
    D_dev = local_vector(6)
    deviator_into(ydot[S_STRAIN:S_STRAIN + 6], D_dev)
    eff = math.sqrt(1.5 * max(double_dot(D_dev, D_dev), 0.0))
    if not eff > 0.0:
        return
    dD = local_vector(6)
    dD_dev = local_vector(6)
    row = o + S_RATE
    for j in range(STATE_SIZE):
        col = o + j
        for k in range(6):
            dD[k] = J[o + S_STRAIN + k, col]
        deviator_into(dD, dD_dev)
        J[row, col] = 1.5 * double_dot(D_dev, dD_dev) / (eff * K.tau_rate)
    J[row, o + S_RATE] -= 1.0 / K.tau_rate


@internal
def slip_rate(info: np.ndarray, K: MaterialConstants) -> float:
    """d delta/dt [m/s] of the mean slip of the dominant closed crack (docs/model.md section 7.1),
    from the state's terms and the stress rate in ``info``; also written into info.

    d delta/dt = (k_s / G) [(1 + x) c d<drive>/dt + (1 + 4x) <drive> c_dot], x = (c/a_cr)^3,
    the drive <R_m S + mu pbar> at the friction in force and its rate from the principal
    stresses' rates n . sigma_dot . n.
    """
    c, c_dot, mu = info[I_C], info[I_CDOT], info[I_MU]
    sigma_dot = info[I_SIGDOT:I_SIGDOT + 6]
    rate1 = normal_component(sigma_dot, info[I_N1:I_N1 + 3])
    rate3 = normal_component(sigma_dot, info[I_N3:I_N3 + 3])
    drive = info[I_TAUEFF]
    drive_rate = 0.5 * (rate1 - rate3) * math.sqrt(1.0 + mu**2) + 0.5 * mu * (rate1 + rate3) \
        if drive > 0.0 else 0.0
    x = (c / K.a_cr) ** 3
    rate = K.slip_factor / K.G * ((1.0 + x) * c * drive_rate + (1.0 + 4.0 * x) * drive * c_dot)
    info[I_SLIPRATE] = rate
    return rate


@internal
def crack_face_friction(info: np.ndarray, slip_dot: float, K: MaterialConstants) -> float:
    """The friction heat of the closed shear crack's faces (docs/model.md section 7.1, v4); writes
    the sliding speeds and the capped face fluxes into info and returns the heat per volume
    [W/m^3] that the faces take out of the bulk heating.

    Only a closed crack in shear friction (type IV, contact stress > 0) slides.  Two sources:

    - the elastic slip, v_c,el = kappa_v <d delta/dt> on the share 1/kappa_v of the cracks:
      q_el = min(tau_f v_c,el / 2, kappa_v chi W_cr / S_v), so that its heat per volume
      S_v q_el / kappa_v never exceeds the crack-growth dissipation chi W_cr;
    - the matrix's plastic shear, v_c,p = beta_p 2 c sqrt(3) eps_p_dot on the share a_p:
      q_p = min(tau_f v_c,p / 2, chi sigma:D_p / (a_p S_v)), heat per volume a_p S_v q_p <= the
      plastic heating;

    with tau_f = mu |sigma_n| (mu the friction in force) and S_v = 2 pi c^2 N_c.  Both are shares
    of the dissipation the bulk heating already counts, so energy is counted once and the face
    heat never exceeds the crack work plus the plastic work.
    """
    c = info[I_C]
    tau_f = info[I_MU] * info[I_CONTACT]
    v_el = 0.0
    v_p = 0.0
    if tau_f > 0.0:
        v_el = K.kappa_v * max(slip_dot, 0.0)
        v_p = K.beta_p * 2.0 * c * math.sqrt(3.0) * info[I_EPDOT]
    S_v = 2.0 * math.pi * c**2 * K.N_c
    q_el = min(0.5 * tau_f * v_el, K.kappa_v * K.chi * info[I_WCR] / S_v)
    q_p = min(0.5 * tau_f * v_p, K.chi * info[I_WP] / (K.a_p * S_v))
    info[I_VEL] = v_el
    info[I_VP] = v_p
    info[I_QEL] = q_el
    info[I_QP] = q_p
    power = S_v * (q_el / K.kappa_v + K.a_p * q_p)
    info[I_WFRIC] = power
    return power


@internal
def _sliding_rate(state: float, info: np.ndarray, K: MaterialConstants) -> float:
    """d(sliding)/dt [1/s] of the friction state ``state`` (docs/model.md section 7.1, v3), from
    the sliding speeds in ``info`` (:func:`crack_face_friction`).

    A closed crack in shear friction (type IV) whose faces slide (elastic slip growing, or the
    matrix's plastic shear) starts sliding: the state relaxes to 1 over tau_rate; one that locks
    or opens (any other type) sticks again: it relaxes to 0; a type-IV crack that does not slide
    keeps its state inside [0, 1] and relaxes back into it from outside.  The last rule makes
    [0, 1] attracting in every regime: without it, a BDF step across the switch between the
    regimes could leave the state at 33 with a zero rate (docs/model.md section 7.1).
    """
    if info[I_TYPE] != 4:
        return -state / K.tau_rate
    if info[I_SLIPRATE] > 0.0 or info[I_VP] > 0.0:
        return (1.0 - state) / K.tau_rate
    return (min(max(state, 0.0), 1.0) - state) / K.tau_rate


@njit(cache=True)
def tangent(info: np.ndarray, T: np.ndarray) -> None:
    """d(sigma_dot)/dD (6, 6) [Pa] into T from the state's terms: exact, since sigma_dot is
    affine in D,

        sigma_dot = A D' + I (rho dp/drho tr D - (dp/de) sigma:D / rho) + terms free of D.
    """
    A = info[I_A]
    kt = info[I_KT]
    de = info[I_DPDE] / info[I_RHO]
    for i in range(6):
        for j in range(6):
            dev = (1.0 if i == j else 0.0) - (1.0 / 3.0 if i < 3 and j < 3 else 0.0)
            T[i, j] = A * dev
    for j in range(6):
        vol = (kt if j < 3 else 0.0) - de * (1.0 if j < 3 else 2.0) * info[I_STRESS + j]
        for i in range(3):
            T[i, j] += vol


@njit(cache=True)
def initial_state(K: MaterialConstants, c_init: float, f0: float, rho0: float, T0: float,
                  y: np.ndarray) -> None:
    """The unloaded state of docs/model.md section 1 into y (STATE_SIZE,)."""
    for k in range(y.size):
        y[k] = 0.0
    y[S_C] = c_init
    y[S_FC] = f0
    y[S_RHO] = rho0
    y[S_TB] = T0


# -- loops over points -----------------------------------------------------------------------
@njit(cache=True)
def state_terms_rows(Y: np.ndarray, burning: np.ndarray, K: MaterialConstants,
                     info: np.ndarray) -> None:
    """:func:`state_terms` of every row of Y (n, STATE_SIZE) into info (n, INFO_SIZE)."""
    for i in range(Y.shape[0]):
        state_terms(Y[i], burning[i], K, info[i])


@njit(cache=True)
def rates_at_rows(Y: np.ndarray, info: np.ndarray, D: np.ndarray, K: MaterialConstants,
                  ydot: np.ndarray) -> None:
    """:func:`rates_at` of every row."""
    for i in range(Y.shape[0]):
        rates_at(Y[i], info[i], D[i], K, ydot[i])


@njit(cache=True)
def stress_rate_at_rows(Y: np.ndarray, info: np.ndarray, D: np.ndarray, K: MaterialConstants,
                        sigma_dot: np.ndarray) -> None:
    """:func:`stress_rate_at` of every row."""
    for i in range(Y.shape[0]):
        stress_rate_at(Y[i], info[i], D[i], K, sigma_dot[i])


@njit(cache=True)
def tangent_rows(info: np.ndarray, T: np.ndarray) -> None:
    """:func:`tangent` of every row into T (n, 6, 6)."""
    for i in range(info.shape[0]):
        tangent(info[i], T[i])


class Info:
    """The derived quantities of n points: rows of ``INFO_LAYOUT`` read by name with
    ``info["stress"]`` ((n, 6) or (n,) views of ``info.array``, units in ``INFO_UNITS``)."""

    def __init__(self, array: np.ndarray) -> None:
        self.array = array

    def __getitem__(self, name: str) -> np.ndarray:
        values = INFO_LAYOUT.view(self.array, name)
        return values.astype(int) if name == "crack_type" else values

    def __contains__(self, name: str) -> bool:
        return name in INFO_LAYOUT

    def keys(self) -> list[str]:
        return [s.name for s in INFO_LAYOUT.slots]


class MaterialModel:
    """The material point's rates for arrays of points (see the module docstring).

    Parameters
    ----------
    params : Parameters
        A validated parameter set.
    reactive : bool
        False switches every reaction term off (the inert run of the P-jump criterion,
        docs/model.md section 10); True keeps the bulk Arrhenius term, and the burn term where
        asked for.
    """

    def __init__(self, params: Parameters, reactive: bool = True) -> None:
        self.params = params
        self.reactive = reactive
        self.layout: StateLayout = STATE_LAYOUT
        self.constants = MaterialConstants.from_parameters(params, reactive)
        self.N_c = self.constants.N_c
        self._sl = {s.name: self.layout[s.name] for s in self.layout.slots}

    # -- state ------------------------------------------------------------------------------
    def initial_state(self, n: int = 1) -> np.ndarray:
        """The unloaded state of docs/model.md section 1, (n, STATE_SIZE)."""
        p = self.params
        y = np.empty((n, STATE_SIZE))
        for i in range(n):
            initial_state(self.constants, p.crack.c_init, p.plasticity.f0, p.elastic.rho0,
                          p.thermal.T0, y[i])
        return y

    def absolute_tolerance(self, scale: float = 1.0, strain_rate: float = 0.0) -> np.ndarray:
        """Per-variable absolute tolerances (size,) for CVODE, in each slot's unit, at rtol 1e-6;
        ``scale`` multiplies them (the driver uses rtol / 1e-6).

        The lagged effective strain rate ``rate_seen`` [1/s] gets 1e-6 max(1, strain_rate)
        [1/s] at rtol 1e-6, i.e. rtol times the loading's strain-rate scale ``strain_rate``
        [1/s] (the driver passes the path's peak imposed strain rate) and at least rtol x 1 1/s.
        Its own value passes through zero whenever the loading turns, where a tolerance relative
        to it alone makes CVODE resolve the 0.1 us lag's answer to every kink of eps_dot_eff
        (docs/model.md appendix A, "Choice 4"; at the drop-weight points 1.7 times the
        right-hand sides).
        """
        per_slot = {"strain": 1e-10, "s_n": 1e1, "c": 1e-11, "f_c": 1e-10, "f_sh": 1e-10,
                    "eps_p": 1e-10, "plastic_strain": 1e-10, "rho": 1e-7, "e_int": 1e-4,
                    "T_b": 1e-6, "lam_a": 1e-14, "lam": 1e-14, "T_mech": 1e-6, "W_work": 1e-2,
                    "W_ve": 1e-2, "W_p": 1e-2, "W_cr": 1e-2, "W_cr_work": 1e-2,
                    "rate_seen": 1e-6 * max(1.0, strain_rate), "sliding": 1e-6,
                    "W_fric": 1e-2, "face_heat": 1e-4}
        atol = np.empty(self.layout.size)
        for slot in self.layout.slots:
            atol[self._sl[slot.name]] = per_slot[slot.name] * scale
        return atol

    def strain(self, y: np.ndarray) -> np.ndarray:
        """Total small strain (n, 6) [-]."""
        return y[:, self._sl["strain"]]

    def damage(self, y: np.ndarray) -> np.ndarray:
        """Crack damage d_cr = c^3 / (a_cr^3 + c^3) (n,) [-] (docs/model.md section 2)."""
        x = (self.layout.view(y, "c") / self.constants.a_cr) ** 3
        return x / (1.0 + x)

    # -- rates ------------------------------------------------------------------------------
    def state_terms(self, y: np.ndarray, burning: np.ndarray | bool = False) -> Info:
        """The terms of the states y (n, STATE_SIZE) that do not depend on the strain rate
        (kernel :func:`state_terms`)."""
        y = np.ascontiguousarray(y, dtype=float)
        info = np.zeros((y.shape[0], INFO_SIZE))
        state_terms_rows(y, np.broadcast_to(np.asarray(burning, dtype=bool), y.shape[:1]).copy(),
                         self.constants, info)
        return Info(info)

    def rates_at(self, y: np.ndarray, terms: Info, D: np.ndarray) -> tuple[np.ndarray, Info]:
        """State rates (n, STATE_SIZE) at the strain rates D (n, 6) [1/s] from the states'
        terms; returns (ydot, info), info with its strain-rate slots filled (a copy)."""
        info = Info(terms.array.copy())
        ydot = np.empty_like(y)
        rates_at_rows(np.ascontiguousarray(y), info.array, np.ascontiguousarray(D, dtype=float),
                      self.constants, ydot)
        return ydot, info

    def rates(self, y: np.ndarray, D: np.ndarray,
              burning: np.ndarray | bool = False) -> tuple[np.ndarray, Info]:
        """State rates for the strain rates D (n, 6) [1/s] and the states' derived quantities:
        ``rates_at(y, state_terms(y, burning), D)``."""
        return self.rates_at(y, self.state_terms(y, burning), D)

    def stress_rate_at(self, y: np.ndarray, terms: Info, D: np.ndarray) -> np.ndarray:
        """The stress rates (n, 6) [Pa/s] at the strain rates D (kernel :func:`stress_rate_at`)."""
        out = np.empty((y.shape[0], 6))
        stress_rate_at_rows(np.ascontiguousarray(y), terms.array,
                            np.ascontiguousarray(D, dtype=float), self.constants, out)
        return out

    def tangent(self, terms: Info) -> np.ndarray:
        """d(sigma_dot)/dD (n, 6, 6) [Pa] (kernel :func:`tangent`)."""
        T = np.empty((terms.array.shape[0], 6, 6))
        tangent_rows(terms.array, T)
        return T

    def stress(self, y: np.ndarray) -> np.ndarray:
        """Cauchy stress (n, 6) [Pa], tension positive."""
        return self.state_terms(y)["stress"]

    def pressure(self, y: np.ndarray) -> np.ndarray:
        """Porous EOS pressure (n,) [Pa] (docs/model.md section 5)."""
        return self.state_terms(y)["pressure"]


#: names and units of the derived quantities of MaterialModel (``INFO_LAYOUT``)
INFO_UNITS = {s.name: s.unit for s in INFO_LAYOUT.slots}
