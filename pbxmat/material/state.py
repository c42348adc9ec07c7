"""Layouts of the material-point state vector and of its derived quantities (docs/model.md section
1).

The mechanical-thermal state of one material point is a flat vector; ``STATE_LAYOUT`` names its
slots.  Quadratures (cumulative work and heat) are part of the state so that energy totals come
from the integrator itself, not from a post-hoc sum.  The hot-spot sub-models (docs/model.md
section 7) keep
their own node states in ``pbxmat.hotspot``; they are driven one-way by this state's history
(docs/model.md section 7, "Coupling of the hot spots").

``INFO_LAYOUT`` names the derived quantities of a state and its strain rate (stress, pressure,
crack type, dissipation rates, ...): the compiled kernels of ``pbxmat.material.model`` write
them into one row per point, and ``StateLayout.view`` / ``MaterialModel.info`` read them back by
name with their units.  The integer constants ``S_*`` (state) and ``I_*`` (info) are the first
index of each slot, for the kernels.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Slot:
    name: str
    size: int
    unit: str
    doc: str


SLOTS = (
    Slot("strain", 6, "-", "small total strain, Voigt tensor components"),
    Slot("s_n", 30, "Pa", "Maxwell element deviatoric stresses, 5 x 6"),
    Slot("c", 1, "m", "dominant (mean) crack radius"),
    Slot("f_c", 1, "-", "true porosity (void collapse)"),
    Slot("f_sh", 1, "-", "shear-damage part of the porosity (void distortion)"),
    Slot("eps_p", 1, "-", "matrix equivalent plastic strain"),
    Slot("plastic_strain", 6, "-", "plastic strain tensor (integral of D_p)"),
    Slot("rho", 1, "kg/m^3", "density"),
    Slot("e_int", 1, "J/kg", "specific internal energy from the reference state"),
    Slot("T_b", 1, "K", "bulk temperature"),
    Slot("lam_a", 1, "-", "bulk reaction fraction from the Arrhenius term"),
    Slot("lam", 1, "-", "bulk reaction fraction (Arrhenius + burn)"),
    Slot("T_mech", 1, "K", "integral of the mechanical bulk heating rate (dT_b/dt)_mech"),
    Slot("W_work", 1, "J/m^3", "integral of the stress power sigma : D"),
    Slot("W_ve", 1, "J/m^3", "viscous (Maxwell) dissipation"),
    Slot("W_p", 1, "J/m^3", "plastic work sigma : D_p"),
    Slot("W_cr", 1, "J/m^3", "crack-growth dissipation"),
    Slot("W_cr_work", 1, "J/m^3", "crack work integral of s : de_cr/dt (bound on friction heat)"),
    Slot("rate_seen", 1, "1/s", "effective strain rate seen by the crack-speed law (lagged)"),
    Slot("sliding", 1, "-", "friction state of the dominant crack: 0 static (mu_s), 1 sliding "
         "(mu_d)"),
    Slot("W_fric", 1, "J/m^3", "crack-face friction heat per volume, both terms (integral of "
         "friction_power)"),
    Slot("face_heat", 1, "J/m^2", "friction heat into one face of a hot-spot forming crack "
         "(integral of face_flux)"),
)

INFO_SLOTS = (
    # terms of the state alone (``state_terms``)
    Slot("stress", 6, "Pa", "Cauchy stress, tension positive"),
    Slot("deviator", 6, "Pa", "deviatoric stress s = sum of the Maxwell element stresses"),
    Slot("D_p", 6, "1/s", "plastic strain rate (Gurson flow)"),
    Slot("pressure", 1, "Pa", "pressure p = -tr(sigma)/3 (porous EOS)"),
    Slot("dp_drho", 1, "Pa m^3/kg", "EOS dp/drho at fixed e and f_c"),
    Slot("dp_de", 1, "Pa kg/J", "EOS dp/de at fixed rho and f_c"),
    Slot("dp_df", 1, "Pa", "EOS dp/df_c at fixed rho and e"),
    Slot("von_mises", 1, "Pa", "von Mises stress sqrt(3/2 s:s)"),
    Slot("Y_M", 1, "Pa", "matrix strength (flow stress while flowing)"),
    Slot("f_star", 1, "-", "porosity of the yield function f_c + f_sh (capped)"),
    Slot("damage", 1, "-", "microcrack damage c^3 / (a_cr^3 + c^3)"),
    Slot("crack_radius", 1, "m", "dominant crack radius"),
    Slot("crack_rate", 1, "m/s", "crack growth rate"),
    Slot("crack_type", 1, "-", "growth type of the dominant crack, 1..5"),
    Slot("K", 1, "Pa m^0.5", "effective stress intensity"),
    Slot("sigma_n", 1, "Pa", "normal traction on the dominant plane"),
    Slot("tau", 1, "Pa", "shear traction on the dominant plane"),
    Slot("contact_stress", 1, "Pa", "crack-face contact pressure of a closed shear crack"),
    Slot("slip", 1, "m", "mean slip of the dominant closed crack"),
    Slot("W_ve", 1, "W/m^3", "viscous heating rate"),
    Slot("W_p", 1, "W/m^3", "plastic power sigma : D_p"),
    Slot("W_cr", 1, "W/m^3", "crack dissipation rate"),
    Slot("eps_p_dot", 1, "1/s", "matrix equivalent plastic strain rate"),
    Slot("porosity_rate", 1, "1/s", "df_c/dt"),
    Slot("f_sh_rate", 1, "1/s", "df_sh/dt"),
    Slot("lam_a_dot", 1, "1/s", "bulk Arrhenius reaction rate"),
    Slot("lam_dot", 1, "1/s", "bulk reaction rate with the burn term"),
    Slot("T_bulk", 1, "K", "bulk temperature"),
    Slot("A", 1, "Pa", "deviatoric stiffness 2 G / (1 + (c/a_cr)^3)"),
    Slot("K_t", 1, "Pa", "tangent bulk modulus rho dp/drho"),
    Slot("rho", 1, "kg/m^3", "density"),
    Slot("wave_modulus", 1, "Pa", "longitudinal modulus K_t + 4 G_eff / 3"),
    Slot("stiffness_rate", 1, "1/s", "step-size rate: forward-Euler steps with stiffness_rate dt "
         "<= 0.5 are stable (relaxation, plastic and lag rates)"),
    Slot("rate_seen", 1, "1/s", "lagged effective strain rate of the crack-speed law"),
    Slot("friction", 1, "-", "crack-face friction in force mu_s + (mu_d - mu_s) sliding"),
    Slot("lock_ratio", 1, "-", "R_m / (-pbar) of the principal stresses (0 unless pbar < 0)"),
    Slot("lock_threshold", 1, "-", "mu / sqrt(1 + mu^2): a closed crack locks below it"),
    Slot("tau_eff", 1, "Pa", "slip drive <tau - mu |sigma_n|> = <R_m S + mu pbar> of the friction "
         "plane"),
    Slot("n1", 3, "-", "direction of the largest principal stress"),
    Slot("n3", 3, "-", "direction of the smallest principal stress"),
    # terms of the strain rate (``rates_at``)
    Slot("stress_rate", 6, "Pa/s", "stress rate at the strain rate D"),
    Slot("T_mech_rate", 1, "K/s", "mechanical bulk heating rate (dT_b/dt)_mech"),
    Slot("eps_dot_eff", 1, "1/s", "effective strain rate sqrt(3/2 D':D')"),
    Slot("slip_rate", 1, "m/s", "rate of the mean slip d delta/dt of the dominant crack"),
    Slot("sliding_speed_el", 1, "m/s", "face sliding speed of the elastic slip v_c,el = kappa_v "
         "<d delta/dt> (closed shear crack, type IV)"),
    Slot("sliding_speed_p", 1, "m/s", "face sliding speed from the matrix's plastic shear v_c,p = "
         "beta_p 2 c sqrt(3) eps_p_dot (type IV)"),
    Slot("face_flux_el", 1, "W/m^2", "friction flux into one face from the elastic slip, capped "
         "by the crack dissipation"),
    Slot("face_flux_p", 1, "W/m^2", "friction flux into one face from the plastic shear, capped "
         "by the plastic heating"),
    Slot("friction_power", 1, "W/m^3", "crack-face friction heat per volume S_v q_el / kappa_v + "
         "a_p S_v q_p, taken out of the bulk heating"),
)


@dataclass(frozen=True)
class StateLayout:
    """Index map of a flat vector of slots: ``layout["c"]`` is a slice, ``layout.size`` its
    length, ``layout.start("c")`` the first index."""

    slots: tuple[Slot, ...] = SLOTS
    _slices: dict[str, slice] = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        start = 0
        for slot in self.slots:
            self._slices[slot.name] = slice(start, start + slot.size)
            start += slot.size

    def __getitem__(self, name: str) -> slice:
        return self._slices[name]

    def __contains__(self, name: str) -> bool:
        return name in self._slices

    def start(self, name: str) -> int:
        return self._slices[name].start

    def unit(self, name: str) -> str:
        return next(s.unit for s in self.slots if s.name == name)

    @property
    def size(self) -> int:
        return sum(s.size for s in self.slots)

    def names_of_index(self) -> list[str]:
        """Name of the slot each index of the vector belongs to (for error messages)."""
        out: list[str] = []
        for slot in self.slots:
            out += [slot.name if slot.size == 1 else f"{slot.name}[{k}]" for k in range(slot.size)]
        return out

    def view(self, y: np.ndarray, name: str) -> np.ndarray:
        """Slot of an array (..., size); scalar slots come back without their last axis."""
        sl = self._slices[name]
        part = y[..., sl]
        return part[..., 0] if sl.stop - sl.start == 1 else part


STATE_LAYOUT = StateLayout()
INFO_LAYOUT = StateLayout(INFO_SLOTS)

#: first index of each state slot (compile-time constants of the kernels)
S_STRAIN, S_SN, S_C, S_FC, S_FSH, S_EPSP, S_PSTRAIN, S_RHO, S_E, S_TB, S_LAMA, S_LAM, \
    S_TMECH, S_WWORK, S_WVE, S_WP, S_WCR, S_WCRWORK, S_RATE, S_SLIDE, S_WFRIC, S_FACEHEAT = (
        STATE_LAYOUT.start(s.name) for s in SLOTS)
STATE_SIZE = STATE_LAYOUT.size

#: first index of each info slot
I_STRESS, I_DEV, I_DP, I_P, I_DPDRHO, I_DPDE, I_DPDF, I_SIGE, I_YM, I_FSTAR, I_DAMAGE, I_C, \
    I_CDOT, I_TYPE, I_K, I_SIGN, I_TAU, I_CONTACT, I_SLIP, I_WVE, I_WP, I_WCR, I_EPDOT, \
    I_FCDOT, I_FSHDOT, I_LAMADOT, I_LAMDOT, I_TB, I_A, I_KT, I_RHO, I_WAVE, I_STIFF, I_RATE, \
    I_MU, I_LOCK, I_LOCKTH, I_TAUEFF, I_N1, I_N3, I_SIGDOT, I_TMECHDOT, I_EPSDOTEFF, \
    I_SLIPRATE, I_VEL, I_VP, I_QEL, I_QP, I_WFRIC = (INFO_LAYOUT.start(s.name) for s in INFO_SLOTS)
INFO_SIZE = INFO_LAYOUT.size
