"""Drop-weight apparatus: geometry, sleeve stiffness and confined tablet modulus (docs/model.md
section 9).

The guide sleeve is a thick elastic steel ring loaded by the tablet's lateral pressure; the tablet
confined by it has the axial modulus E_conf used by the analytic checks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pbxmat.errors import InputError
from pbxmat.parameters import Parameters


def sleeve_stiffness(E_st: float, nu_st: float, R_in: float, R_out: float) -> float:
    """Radial stiffness of a thick elastic ring under internal pressure (docs/model.md section 9).

    Parameters
    ----------
    E_st, nu_st : float
        Steel Young's modulus [Pa] and Poisson's ratio [-].
    R_in, R_out : float
        Inner (= tablet) and outer radius of the sleeve [m], R_out > R_in.

    Returns
    -------
    float
        k_sleeve = p_w / u_r(R_in) = E_st / (R_in ((R_out^2 + R_in^2)/(R_out^2 - R_in^2) + nu_st))
        [Pa/m] (Lame thick-cylinder solution, plane stress).
    """
    if not R_out > R_in > 0.0:
        raise InputError(f"apparatus.R_sleeve_out = {R_out!r}: must exceed apparatus.R_tab = "
                         f"{R_in!r} [m]")
    return E_st / (R_in * ((R_out**2 + R_in**2) / (R_out**2 - R_in**2) + nu_st))


def confined_modulus(lam: float, G: float, k_sleeve: float, R_tab: float) -> float:
    """Axial modulus of an isotropic elastic tablet in the elastic sleeve (docs/model.md section 9
    checks).

    Parameters
    ----------
    lam, G : float
        Lame constants of the tablet [Pa].
    k_sleeve : float
        Sleeve radial stiffness [Pa/m].
    R_tab : float
        Tablet radius [m].

    Returns
    -------
    float
        E_conf = lam + 2 G - 2 lam^2 / (2 lam + 2 G + k_sleeve R_tab) [Pa]: uniaxial axial strain
        with sigma_rr = sigma_tt = -k_sleeve R_tab eps_rr.
    """
    return lam + 2.0 * G - 2.0 * lam**2 / (2.0 * lam + 2.0 * G + k_sleeve * R_tab)


@dataclass(frozen=True)
class Apparatus:
    """Geometry and steel properties of the drop-weight test (docs/model.md section 9, paper
    section 3.1).

    Attributes
    ----------
    M_hammer : float
        Hammer mass [kg].
    R_tab, H_tab : float
        Tablet radius and height [m].
    H_pillar : float
        Height of each striking pillar [m] (same radius as the tablet).
    R_sleeve_out : float
        Guide-sleeve outer radius [m].
    H_sleeve : float
        Guide-sleeve height [m] (the r-z model's sleeve; the column's is a ring spring).
    rho_st, E_st, nu_st : float
        Steel density [kg/m^3], Young's modulus [Pa], Poisson's ratio [-].
    """

    M_hammer: float
    R_tab: float
    H_tab: float
    H_pillar: float
    R_sleeve_out: float
    H_sleeve: float
    rho_st: float
    E_st: float
    nu_st: float

    @classmethod
    def from_params(cls, params: Parameters) -> Apparatus:
        """Build from ``params.apparatus`` and ``params.steel`` (docs/model.md section 11)."""
        a, s = params.apparatus, params.steel
        app = cls(a.M_hammer, a.R_tab, a.H_tab, a.H_pillar, a.R_sleeve_out, a.H_sleeve, s.rho,
                  s.E, s.nu)
        sleeve_stiffness(app.E_st, app.nu_st, app.R_tab, app.R_sleeve_out)  # checks the radii
        return app

    @property
    def area(self) -> float:
        """Tablet (and pillar) cross-section pi R_tab^2 [m^2]."""
        return math.pi * self.R_tab**2

    @property
    def k_sleeve(self) -> float:
        """Sleeve radial stiffness [Pa/m] (about 1.02e13 with the defaults)."""
        return sleeve_stiffness(self.E_st, self.nu_st, self.R_tab, self.R_sleeve_out)

    @property
    def steel_bar_speed(self) -> float:
        """Longitudinal bar speed of the laterally free pillars sqrt(E_st / rho_st) [m/s]."""
        return math.sqrt(self.E_st / self.rho_st)

    def impact_energy(self, velocity: float) -> float:
        """EK = M v^2 / 2 [J] (docs/model.md section 10; 50.625 J at 4.5 m/s)."""
        return 0.5 * self.M_hammer * velocity**2

    def pillar_stiffness(self) -> float:
        """Axial stiffness of one pillar E_st A / H_pillar [N/m]."""
        return self.E_st * self.area / self.H_pillar

    def tablet_stiffness(self, E_conf: float) -> float:
        """Confined axial stiffness of the tablet k_ax = E_conf A / H_tab [N/m] (docs/model.md
        section 9)."""
        return E_conf * self.area / self.H_tab
