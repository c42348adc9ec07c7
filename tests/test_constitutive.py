"""Closed forms of the constitutive pieces (docs/model.md sections 2-6) against brute force and
limits."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pbxmat.material import crack_growth, dominant_crack, eos, gurson, viscoelastic
from pbxmat.material.tensors import (
    deviator,
    principal_values,
    third_invariant,
    to_matrix,
    von_mises,
)
from pbxmat.parameters import load_parameters

ALPHA_P = 0.0  # the v2 surface; the pressure term has its own tests

NU, MU = 0.3, 0.35


def brute_force_plane(s1, s3, nu, mu, n=200_001):
    """Max of g over the angle theta of the normal in the sigma1-sigma3 plane."""
    theta = np.linspace(0.0, np.pi, n)
    R, pbar = 0.5 * (s1 - s3), 0.5 * (s1 + s3)
    sn = pbar + R * np.cos(2 * theta)
    tau = R * np.sin(2 * theta)
    g = dominant_crack.energy_release(sn, tau, nu, mu)
    return g.max()


def brute_force_sphere(sigma, nu, mu, n=40_000):
    """Max of g over normals on the unit sphere (Fibonacci lattice) for a full tensor."""
    k = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * k / n)
    th = np.pi * (1 + 5**0.5) * k
    normals = np.stack([np.cos(th) * np.sin(phi), np.sin(th) * np.sin(phi), np.cos(phi)], 1)
    m = to_matrix(sigma)
    t = normals @ m
    sn = np.sum(t * normals, axis=1)
    tau = np.linalg.norm(t - sn[:, None] * normals, axis=1)
    return dominant_crack.energy_release(sn, tau, nu, mu).max()


def random_states(seed, count):
    rng = np.random.default_rng(seed)
    # principal pairs spread over all five regions: angle on the circle of (s1, s3)
    ang = rng.uniform(-np.pi, np.pi, count)
    s1, s3 = np.cos(ang), np.sin(ang)
    s1, s3 = np.maximum(s1, s3), np.minimum(s1, s3)
    return s1 * 1e8, s3 * 1e8


def test_five_types_closed_form_equals_brute_force_over_angle():
    s1, s3 = random_states(1, 400)
    seen = set()
    for i in range(s1.size):
        kind, g, sigma_n, tau = dominant_crack.crack_types(s1[i], s3[i], NU, MU)
        brute = brute_force_plane(s1[i], s3[i], NU, MU)
        seen.add(kind)
        # the closed form is the true maximum: never below the grid's, and within the grid's
        # resolution of it (linear in the angle step where the maximum is the kink sigma_n = 0)
        assert brute <= g * (1 + 1e-12) + 1e3, (s1[i], s3[i])
        assert brute >= g * (1 - 2e-5) - 1e3, (s1[i], s3[i])
        # the reported plane carries the reported energy release rate
        g_plane = dominant_crack.energy_release(sigma_n, tau, NU, MU)
        if kind != 5:
            assert g_plane == pytest.approx(g, rel=1e-9, abs=1e4)
    assert seen == {1, 2, 3, 4, 5}


def test_closed_form_equals_brute_force_over_the_sphere_of_normals():
    rng = np.random.default_rng(7)
    for _ in range(40):
        sigma = rng.normal(0.0, 1e8, 6) - rng.uniform(0, 2e8) * np.array([1, 1, 1, 0, 0, 0])
        s1, _, s3 = principal_values(sigma)
        g = dominant_crack.crack_types(s1, s3, NU, MU)[1]
        brute = brute_force_sphere(sigma, NU, MU)
        assert brute <= g * (1 + 1e-9) + 1e3
        assert brute >= g * (1 - 5e-3) - 1e3


def test_principal_values_equal_lapack_eigenvalues():
    """The Jacobi principal values against LAPACK on random, nearly diagonal and repeated cases:
    a few ulps of the largest magnitude (exact for a diagonal tensor)."""
    rng = np.random.default_rng(11)
    for scale in (1.0, 1e-6, 0.0):
        for _ in range(300):
            sigma = rng.normal(0.0, 1e8, 6) * np.array([1, 1, 1, scale, scale, scale])
            expected = np.linalg.eigvalsh(to_matrix(sigma))[::-1]
            got = np.array(principal_values(sigma))
            assert np.all(np.diff(got) <= 0.0)
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-14 * np.abs(sigma).max())
    diagonal = np.array([-3e8, 1e7, -5e8, 0.0, 0.0, 0.0])
    assert principal_values(diagonal) == (1e7, -3e8, -5e8)


def test_type_regions_match_table_boundaries():
    S = np.sqrt(1 + MU**2)
    s1 = 1e8
    cases = {1: -0.5 * (1 - NU) * s1, 2: -0.9 * s1, 3: -1.5 * s1, 4: -1.1 * s1 * (S + MU) ** 2}
    for typ, s3 in cases.items():
        assert dominant_crack.crack_types(s1, s3, NU, MU)[0] == typ
    # type V: both compressive and nearly hydrostatic
    locked = dominant_crack.crack_types(-1e8, -1.2e8, NU, MU)
    assert locked[0] == 5 and locked[1] == 0.0
    # type IV plane: tan 2 theta = 1/mu
    kind, _, sigma_n, tau = dominant_crack.crack_types(-1e7, -3e8, NU, MU)
    R, pbar = 0.5 * (-1e7 + 3e8), 0.5 * (-1e7 - 3e8)
    assert kind == 4
    assert sigma_n == pytest.approx(pbar + R * MU / S)
    assert tau == pytest.approx(R / S)


def test_growth_law_is_continuous_with_its_slope_at_K_prime():
    K0, m, v = 2.45e5, 10.0, 50.0
    Kp = K0 * np.sqrt(1 + 2 / m)
    h = 1e-7 * Kp
    below, at, above = crack_growth.growth_rate(np.array([Kp - h, Kp, Kp + h]), K0, m, v)
    assert below == pytest.approx(at, rel=1e-6) and above == pytest.approx(at, rel=1e-6)
    slope_lo = (at - below) / h
    slope_hi = (above - at) / h
    assert slope_lo == pytest.approx(slope_hi, rel=1e-4)
    # large K: terminal speed; zero K: no growth
    assert crack_growth.growth_rate(np.array([1e12]), K0, m, v)[0] == pytest.approx(v, rel=1e-9)
    assert crack_growth.growth_rate(np.array([0.0]), K0, m, v)[0] == 0.0


def test_stress_intensity_is_the_penny_crack_K_in_tension():
    c, s = 1e-4, 3e6
    g = dominant_crack.crack_types(s, 0.0, NU, MU)[1]
    K = crack_growth.stress_intensity(c, g)
    assert K == pytest.approx(2 * s * np.sqrt(c / np.pi))


@settings(max_examples=50, deadline=None)
@given(st.integers(min_value=0, max_value=10_000))
def test_element_stress_rates_sum_to_the_total(seed):
    rng = np.random.default_rng(seed)
    G_n = rng.uniform(1e8, 2e9, 5)
    r_n = np.concatenate([[0.0], rng.uniform(1e3, 1e6, 4)])
    s_n = np.array([deviator(row) for row in rng.normal(0, 1e7, (5, 6))])
    e_star = deviator(rng.normal(0, 1e3, 6))
    s_n_dot, s_dot = np.empty((5, 6)), np.empty(6)
    viscoelastic.maxwell_rates(s_n, e_star, rng.uniform(1e-5, 2e-3), rng.uniform(0, 100), G_n,
                               r_n, 1e-3, s_n_dot, s_dot)
    np.testing.assert_allclose(s_n_dot.sum(axis=0), s_dot, rtol=1e-10, atol=1e-6)


def test_heating_terms_are_never_negative():
    rng = np.random.default_rng(3)
    G_n = np.full(5, 1e9)
    r_n = np.array([0, 1e3, 1e4, 1e5, 1e6])
    for _ in range(50):
        s_n = rng.normal(0, 1e7, (5, 6))
        assert viscoelastic.viscous_heating(s_n, G_n, r_n) >= 0
        c = rng.uniform(1e-5, 1e-3)
        assert viscoelastic.crack_dissipation(s_n.sum(axis=0), c, rng.uniform(0, 10), 5e9,
                                              1e-3) >= 0


def test_gurson_hydrostatic_limit_is_carroll_holt():
    for f in (1e-3, 5e-3, 0.05, 0.2):
        p = 3e8
        Y = gurson.flow_stress(0.0, p, f, 0.0, 1.0, 1.0, 1.0, ALPHA_P)
        assert p == pytest.approx(2.0 * Y / 3.0 * np.log(1.0 / f), rel=1e-10)
        # the v3 pressure term leaves the hydrostatic limit (s = 0) as it is
        assert gurson.flow_stress(0.0, p, f, 0.0, 1.0, 1.0, 1.0, 0.5) == Y


def test_gurson_flow_stress_solves_the_yield_function_and_compacts():
    rng = np.random.default_rng(5)
    se = rng.uniform(0, 3e8, 100)
    p = rng.uniform(-5e7, 1e9, 100)
    f = rng.uniform(1e-5, 0.05, 100)
    for alpha_p in (0.0, 0.3):
        Y = gurson.flow_stress(se, p, f, 0.0, 1.5, 1.0, 2.25, alpha_p)
        phi = gurson.yield_function(se, p, Y, f, 0.0, 1.5, 1.0, 2.25, alpha_p)
        np.testing.assert_allclose(phi, 0.0, atol=1e-10)
        # dense matrix (f = 0): the flow stress is the von Mises stress less alpha_p <p> (none
        # where that is not positive)
        np.testing.assert_allclose(gurson.flow_stress(se, p, 0 * f, 0.0, 1.5, 1.0, 2.25, alpha_p),
                                   np.maximum(se - alpha_p * np.maximum(p, 0.0), 0.0),
                                   rtol=1e-12, atol=1e-3)


def test_shear_damage_and_the_porosity_floor_carry_no_pressure_yield():
    """The Gurson surface's pressure term sees only the porosity that can collapse: with the
    collapsible porosity at zero (f_c at its floor f_min) a matrix of 15 MPa holds any pressure
    up to 2 GPa, with or without shear damage, while 1e-3 of collapsible porosity yields at the
    Carroll-Holt pressure; at p = 0 the shear damage softens the surface as a porosity f_star
    does (docs/model.md, "Deviation: the pressure term of the Gurson surface")."""
    Y = 15e6
    p = np.linspace(0.0, 2e9, 201)
    for f_sh in (0.0, 1e-21, 1e-3):
        assert np.all(gurson.yield_function(0.0, p, Y, 0.0, f_sh, 1.5, 1.0, 2.25, 0.35) < 0.0)
        assert np.all(gurson.flow_stress(0.0, p, 0.0, f_sh, 1.5, 1.0, 2.25, 0.35) == 0.0)
    p_ch = 2.0 * Y / 3.0 * np.log(1.0 / 1e-3)
    assert gurson.yield_function(0.0, 1.01 * p_ch, Y, 1e-3, 0.0, 1.0, 1.0, 1.0, 0.0) > 0.0
    se = np.linspace(0.0, 2e7, 21)
    for f, f_sh in ((1e-3, 2e-3), (0.0, 3e-3)):
        np.testing.assert_allclose(
            gurson.yield_function(se, 0.0, Y, f, f_sh, 1.5, 1.0, 2.25, 0.35),
            gurson.yield_function(se, 0.0, Y, f + f_sh, 0.0, 1.5, 1.0, 2.25, 0.35), rtol=1e-14)


def test_a_compacted_weak_matrix_under_pressure_flows_at_a_bounded_rate():
    """A matrix of sigma0 15 MPa whose porosity has collapsed to its floor, at about 700 MPa
    with a deviator at 0.99 of its pressure-raised strength, does not flow; at 1.01 of it, it
    flows at the overstress law's rate for that 2.6 MPa beyond Y_s = 15 MPa, 10-1000 1/s (before,
    the pressure term alone held such a point beyond the surface at any deviator, at the capped
    rate 2.4e18 1/s)."""
    from pbxmat.material.model import MaterialModel
    from pbxmat.material.state import STATE_LAYOUT

    weak = load_parameters(overrides={"plasticity.sigma0": 15e6, "plasticity.h": 0.0})
    model = MaterialModel(weak)
    K = model.constants
    y = model.initial_state(2)
    STATE_LAYOUT.view(y, "f_c")[:] = K.f_min
    STATE_LAYOUT.view(y, "rho")[:] = weak.elastic.rho0 * (1.0 + 700e6 / weak.K_bulk)
    p = model.state_terms(y)["pressure"]
    assert np.all(p > 600e6)
    s_n = STATE_LAYOUT.view(y, "s_n").reshape(2, 5, 6)
    for i, factor in enumerate((0.99, 1.01)):
        a = factor * (15e6 + weak.plasticity.alpha_p * p[i]) / 3.0  # von Mises of the row: 3 a
        s_n[i, 0] = a * np.array([-1.0, -1.0, 2.0, 0.0, 0.0, 0.0])
    eps_p_dot = model.state_terms(y)["eps_p_dot"]
    assert eps_p_dot[0] == 0.0
    assert 10.0 < eps_p_dot[1] < 1e3


def test_overstress_law_inverts_the_johnson_cook_strength():
    Ys = 1.5e8
    for rate in (1.0, 1e2, 1e4):
        Y = gurson.johnson_cook_strength(Ys, rate, 0.05, 10.0)
        back = gurson.plastic_strain_rate(Y, Ys, 0.05, 10.0)
        assert back == pytest.approx(rate, rel=1e-9)
    # the smoothed law differs from the max(r, 1) form of docs/model.md section 4 by < 0.2 % above
    # r = 100
    r = 1e3
    exact = 1 + 0.05 * np.log(max(r / 10.0, 1.0))
    ours = gurson.johnson_cook_strength(1.0, r, 0.05, 10.0)
    assert abs(ours / exact - 1) < 2e-3


def test_eos_is_mie_gruneisen_at_zero_porosity_and_scales_with_solid_fraction():
    rho_s0, cB, sH, G = 1869.3, 2558.0, 1.507, 1.1
    rho_s = np.linspace(0.97, 1.2, 9) * rho_s0
    e = np.linspace(0, 5e4, 9)
    eta = 1 - rho_s0 / rho_s
    hug = np.where(eta > 0, rho_s0 * cB**2 * eta * (1 - G * eta / 2) / (1 - sH * eta) ** 2,
                   rho_s0 * cB**2 * eta)
    expected = hug + G * rho_s0 * e

    def pressure(rho, f, energy):
        return np.array([eos.porous_pressure(r, f, x, rho_s0, cB, sH, G, 1e12)[0]
                         for r, x in zip(rho, energy, strict=True)])

    np.testing.assert_allclose(pressure(rho_s, 0.0, e), expected, rtol=1e-12)
    for f in (0.01, 0.1):
        np.testing.assert_allclose(pressure(rho_s * (1 - f), f, e), (1 - f) * expected,
                                   rtol=1e-12)


def test_eos_derivatives_match_finite_differences():
    rho_s0, cB, sH, G = 1869.3, 2558.0, 1.507, 1.1
    state = [1900.0, 0.004, 2e4]
    _, dp_drho, dp_de, dp_df = eos.porous_pressure(*state, rho_s0, cB, sH, G, 1e7)
    for derivative, arg, h in ((dp_drho, 0, 1e-3), (dp_df, 1, 1e-8), (dp_de, 2, 1e-2)):
        args = list(state)
        args[arg] += h
        up = eos.porous_pressure(*args, rho_s0, cB, sH, G, 1e7)[0]
        args[arg] -= 2 * h
        dn = eos.porous_pressure(*args, rho_s0, cB, sH, G, 1e7)[0]
        assert derivative == pytest.approx((up - dn) / (2 * h), rel=1e-6)


def test_eos_consistent_with_elastic_constants_and_zero_at_rest():
    params = load_parameters()
    p, dp_drho, _, _ = eos.porous_pressure(params.elastic.rho0, params.plasticity.f0, 0.0,
                                           params.rho_s0, params.c_B, 1.5, 1.1, 1e7)
    assert p == 0.0
    assert params.elastic.rho0 * dp_drho == pytest.approx(params.K_bulk, rel=1e-12)


def test_invariants():
    s = deviator(np.array([1.0, -2.0, 3.0, 0.5, -0.2, 0.1]))
    m = to_matrix(s)
    assert third_invariant(s) == pytest.approx(np.linalg.det(m))
    assert von_mises(s) == pytest.approx(np.sqrt(1.5 * np.sum(m * m)))


def test_the_lode_factor_is_that_of_the_deviator_and_smooth_at_axisymmetric_states():
    """omega = 1 - 27 J3^2 / (4 J2^3) of dev(s): a hydrostatic shift changes nothing, an
    increment of one normal component of an axisymmetric deviator (a difference quotient of
    the point Jacobian) leaves omega at its minimum 0 on both sides, pure shear gives 1, and
    turning the Lode angle raises omega quadratically on both sides (a smooth minimum)."""
    from pbxmat.material import porosity

    axi = np.array([-1.0, -1.0, 2.0, 0.0, 0.0, 0.0]) * 1e7
    for h in (1e3, -1e3, 1e5, -1e5):
        bumped = axi.copy()
        bumped[2] += h
        assert porosity.lode_factor(bumped) == pytest.approx(0.0, abs=1e-12)
    shifted = axi + np.array([5e6, 5e6, 5e6, 0.0, 0.0, 0.0])
    assert porosity.lode_factor(shifted) == pytest.approx(porosity.lode_factor(axi), abs=1e-12)
    shear = np.array([0.0, 0.0, 0.0, 0.0, 1e7, 0.0])
    assert porosity.lode_factor(shear) == pytest.approx(1.0, rel=1e-12)
    w = [porosity.lode_factor(axi + np.array([e, -e, 0, 0, 0, 0])) for e in (1e4, 2e4, -2e4)]
    assert w[1] / w[0] == pytest.approx(4.0, rel=1e-3) and w[2] == pytest.approx(w[1], rel=1e-6)
    rng = np.random.default_rng(5)
    assert all(0.0 <= porosity.lode_factor(rng.normal(0.0, 1e7, 6)) <= 1.0 for _ in range(200))
