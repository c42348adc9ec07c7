"""Apparatus of the drop-weight model: sleeve stiffness and confined modulus (docs/model.md section
9)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_bvp

from pbxmat.dropweight.apparatus import Apparatus, confined_modulus, sleeve_stiffness
from pbxmat.errors import InputError
from pbxmat.material.elastic import ElasticTablet
from pbxmat.parameters import load_parameters


@pytest.fixture(scope="module")
def params():
    return load_parameters()


def test_sleeve_stiffness_matches_a_numerical_thick_ring(params):
    """Plane-stress Lame ring under internal pressure, solved as a BVP, against the closed form."""
    app = Apparatus.from_params(params)
    E, nu, a, b, p = app.E_st, app.nu_st, app.R_tab, app.R_sleeve_out, 1.0e8

    def rhs(x, y):  # x = r / a; y = (u E / (p a), sigma_rr / p); plane stress
        u, s_rr = y
        du = (1.0 - nu**2) * s_rr - nu * u / x
        s_tt = (u / x + nu * du) / (1.0 - nu**2)
        return np.vstack([du, (s_tt - s_rr) / x])

    x = np.linspace(1.0, b / a, 50)
    sol = solve_bvp(rhs, lambda ya, yb: np.array([ya[1] + 1.0, yb[1]]), x,
                    np.vstack([np.ones_like(x), -(b / a - x) / (b / a - 1.0)]), tol=1e-8)
    assert sol.success
    k_numeric = p / (sol.sol(1.0)[0] * p * a / E)
    assert app.k_sleeve == pytest.approx(k_numeric, rel=1e-6)
    assert app.k_sleeve == pytest.approx(1.02e13, rel=0.01)  # docs/model.md section 9


def test_confined_modulus_from_the_mixed_control(params):
    """E_conf = sigma_zz / eps_zz under sigma_rr = sigma_tt = -k_sleeve R eps_rr (~18.6 GPa)."""
    m = ElasticTablet(params)
    app = Apparatus.from_params(params)
    kR = app.k_sleeve * app.R_tab
    a = np.array([1.0, 1.0, 0.0, 1.0, 1.0, 1.0])
    b = np.array([kR, kR, 1.0, 0.0, 0.0, 0.0])
    g_dot = np.array([0.0, 0.0, -1.0, 0.0, 0.0, 0.0])
    D, stress_rate = m.solve(a, b, g_dot)
    E_conf = confined_modulus(m.lam, m.G, app.k_sleeve, app.R_tab)
    assert -stress_rate[2] == pytest.approx(E_conf, rel=1e-12)
    assert E_conf == pytest.approx(18.6e9, rel=0.005)
    assert stress_rate[0] == pytest.approx(-kR * D[0], rel=1e-12)
    # limits: a rigid sleeve gives lam + 2 G, no sleeve gives the uniaxial-strain-free E
    assert confined_modulus(m.lam, m.G, 1e30, app.R_tab) == pytest.approx(m.lam + 2 * m.G)
    assert confined_modulus(m.lam, m.G, 0.0, app.R_tab) == pytest.approx(m.E, rel=1e-12)


def test_impact_energy_and_stiffnesses(params):
    app = Apparatus.from_params(params)
    assert app.impact_energy(4.5) == pytest.approx(50.625)
    assert app.pillar_stiffness() == pytest.approx(app.E_st * math.pi * 1e-4 / 5e-3)


def test_sleeve_radii_are_checked():
    with pytest.raises(InputError, match="R_sleeve_out"):
        sleeve_stiffness(200e9, 0.29, 0.01, 0.01)
