"""Confinement and crack friction (docs/model.md sections 4, 7.1, 9, v3; issue 13 items 1-3):
the pressure-dependent matrix strength, static then kinetic crack-face friction and the slip
rate with its c_dot term, and the sleeve-tablet clearance."""

import math

import numpy as np
import pytest

from pbxmat.dropweight.column import simulate_column
from pbxmat.dropweight.friction import shear_cap, wall_shear_bound
from pbxmat.material import gurson
from pbxmat.material.elastic import ElasticTablet
from pbxmat.material.tensors import NORMAL, deviator, von_mises
from pbxmat.parameters import load_parameters, shipped_file
from pbxmat.point.driver import run_point, run_test
from pbxmat.point.loading import LoadingPath, ready_made

#: a dense, crack-free, non-hardening matrix: its flow stress is Y_M + alpha_p <p> alone
FLOW_ONLY = ["plasticity.f0=1e-9", "plasticity.h=0", "crack.K0=1e8", "crack.c_init=1e-6"]

#: the v3 set: a strong matrix (sigma0 150 MPa) whose residual porosity never collapses in these
#: tests, a crack that slides at 60 MPa lateral stress (mu_s 0.35) and heats by slip at 4.5 m/s
V3 = shipped_file("pbx_hmx95_v3.toml")


def triaxial_flow(alpha_p, confinement, file=V3):
    """(von Mises, pressure) at the end of a triaxial test far past yield [Pa]."""
    params = load_parameters(file, overrides=FLOW_ONLY + [f"plasticity.alpha_p={alpha_p}"])
    h = run_test(params, "triaxial", 1e4, 0.15, confinement, hotspots=False, n_out=61).history
    assert h["plastic_strain [-]"].iloc[-1] > 0.05  # flowing
    return h["von_mises [Pa]"].iloc[-1], h["pressure [Pa]"].iloc[-1]


@pytest.mark.parametrize("alpha_p", [0.0, 0.35])
def test_the_flow_stress_rises_with_pressure_at_slope_alpha_p(alpha_p):
    """Triaxial tests at 0-400 MPa confinement: sigma_e at flow against p is a line of slope
    alpha_p (0 for the v2 matrix); the v3 matrix, whose 1e-9 porosity stays open."""
    points = [triaxial_flow(alpha_p, P) for P in (0.0, 1e8, 2e8, 4e8)]
    sigma_e, p = np.array(points).T
    slope, _ = np.polyfit(p, sigma_e, 1)
    assert slope == pytest.approx(alpha_p, abs=0.01)


def test_the_shipped_weak_matrix_flows_at_slope_alpha_p_under_confinement():
    """The weak matrix collapses the 1e-9 porosity onto its floor f_min = 1e-12 under 100-400
    MPa, at a finite rate that is zero there: the point integrator stops at that root and holds
    f_c on the floor (docs/model.md appendix A, "The porosity floor"), then the dense matrix
    flows at the slope alpha_p = 0."""
    points = [triaxial_flow(0.0, P, file=shipped_file("pbx_hmx95.toml"))
              for P in (0.0, 1e8, 2e8, 4e8)]
    sigma_e, p = np.array(points).T
    assert np.polyfit(p, sigma_e, 1)[0] == pytest.approx(0.0, abs=0.01)


def test_the_confinement_stage_of_the_triaxial_test_is_hydrostatic():
    # the v3 set: its matrix stays elastic up to 200 MPa, as the stage's axial strain -P / (3 K)
    # assumes (the shipped weak matrix compacts its pores from about 45 MPa)
    params = load_parameters(shipped_file("pbx_hmx95_v3.toml"))
    P = 2e8
    path = ready_made("triaxial", 1e3, 0.05, P, params.K_bulk)
    h = run_point(params, path, name="triaxial", hotspots=False, t_out=path.time).history
    assert h["pressure [Pa]"].iloc[1] == pytest.approx(P, rel=0.01)
    assert h["von_mises [Pa]"].iloc[1] < 0.02 * P
    np.testing.assert_allclose(h["stress_xx [Pa]"].iloc[1:], -P, rtol=1e-6)


def test_a_dense_matrix_never_yields_under_hydrostatic_loading():
    """f_star = 0: the Gurson surface at s = 0 is never reached, whatever alpha_p (the v3
    matrix: the shipped weak one collapses the 1e-15 round-off porosity of f_c near 400 MPa)."""
    params = load_parameters(V3, overrides=["plasticity.f0=0", "plasticity.alpha_p=0.5"])
    h = run_test(params, "hydrostatic", 1e3, 0.1, hotspots=False, n_out=41).history
    assert h["pressure [Pa]"].max() > 1e9
    assert h["plastic_strain [-]"].max() == 0.0 and h["plastic_work [J/m^3]"].max() == 0.0


def test_the_pressure_term_leaves_the_collapse_pressure_and_strengthens_shear_only():
    """At s = 0 the v3 surface is the v2 one (Carroll-Holt collapse unchanged); in shear the
    flow stress is lowered by alpha_p <p> (the matrix carries Y + alpha_p <p>)."""
    for f in (1e-3, 5e-3, 0.05):
        p = 3e8
        Y = gurson.flow_stress(0.0, p, f, 0.0, 1.0, 1.0, 1.0, 0.5)
        assert p == pytest.approx(2.0 * Y / 3.0 * math.log(1.0 / f), rel=1e-10)
    assert gurson.flow_stress(3e8, 2e8, 0.0, 0.0, 1.5, 1.0, 2.25, 0.4) \
        == pytest.approx(3e8 - 0.4 * 2e8)
    assert gurson.flow_stress(3e8, -2e8, 0.0, 0.0, 1.5, 1.0, 2.25, 0.4) == pytest.approx(3e8)


def test_the_flow_direction_is_associated_at_alpha_p_zero_and_dilatancy_free_above():
    """D_p against the numerical gradient of Phi: parallel for alpha_p = 0; for alpha_p > 0
    parallel to the gradient with the shear term's denominator held (no dilatancy)."""
    rng = np.random.default_rng(3)
    q1, q2, q3 = 1.5, 1.0, 2.25
    for alpha_p in (0.0, 0.3):
        for _ in range(20):
            s = deviator(rng.normal(0.0, 2e8, 6))
            p, f, eps_p = rng.uniform(0.0, 3e8), rng.uniform(1e-3, 0.02), 0.01
            sigma_e = von_mises(s)
            D_p = np.empty(6)
            rate, Y, power = gurson.plastic_flow(s, p, sigma_e, f, 0.0, eps_p, 5e7, 0.0, 0.5, 0.05,
                                                 10.0, q1, q2, q3, alpha_p, D_p)
            if rate == 0.0:
                continue
            sigma = s - p * NORMAL
            shear = Y + alpha_p * p  # held
            grad = np.empty(6)
            for k in range(6):
                h = 1e-3 * max(abs(sigma[k]), 1e6)
                up, dn = sigma.copy(), sigma.copy()
                up[k] += h
                dn[k] -= h
                phis = []
                for x in (up, dn):
                    px = -(x[0] + x[1] + x[2]) / 3.0
                    se = von_mises(deviator(x))
                    phis.append((se / shear) ** 2 + 2 * q1 * f * math.cosh(1.5 * q2 * px / Y))
                grad[k] = (phis[0] - phis[1]) / (2 * h) * (1.0 if k < 3 else 0.5)
            direction = D_p / np.linalg.norm(D_p)
            np.testing.assert_allclose(direction, grad / np.linalg.norm(grad), atol=1e-5)
            # the work equivalence with the matrix's shear strength
            work = (sigma[:3] * D_p[:3]).sum() + 2.0 * (sigma[3:] * D_p[3:]).sum()
            assert work == pytest.approx(power, rel=1e-9)
            assert power == pytest.approx((1.0 - f) * (Y + alpha_p * p) * rate, rel=1e-12)


def test_the_friction_caps_follow_the_confined_strength():
    assert shear_cap(1.5e8, 4e8, 0.35, 1.0) == pytest.approx((1.5e8 + 0.35 * 4e8) / math.sqrt(3))
    assert shear_cap(1.5e8, -4e8, 0.35, 0.8) == pytest.approx(0.8 * 1.5e8 / math.sqrt(3))
    assert wall_shear_bound(1e9, 1.5e8, 4e8, 0.35, 0.425, 1.0) == pytest.approx(
        (1.5e8 + 0.35 * 4e8) / math.sqrt(3))
    assert wall_shear_bound(1e8, 1.5e8, 4e8, 0.35, 0.425, 1.0) == pytest.approx(0.425e8)


def confined_shear(overrides=()):
    """Axial compression under 60 MPa lateral stress: the dominant crack in shear friction (the
    v3 set: the shipped weak matrix caps the shear and its mu_s 0.514 keeps the crack locked)."""
    params = load_parameters(V3, overrides=["crack.K0=1.5e5", *overrides])
    t = np.array([0.0, 40e-6])
    lateral = ("stress", np.array([0.0, -60e6]))
    path = LoadingPath(t, {"xx": lateral, "yy": lateral, "zz": ("strain", np.array([0, -0.02]))})
    return params, run_point(params, path, n_out=201, hotspots=False, rtol=1e-8).history


def test_the_slip_rate_with_its_growth_term_is_the_rate_of_the_slip():
    """d delta/dt = (k_s/G) [(1 + x) c d<drive>/dt + (1 + 4x) <drive> c_dot] against the
    central difference of the slip history, while the crack slides and grows."""
    _, h = confined_shear()
    t = h["time [s]"].to_numpy()
    fd = np.gradient(h["slip [m]"].to_numpy(), t)
    rate = h["slip_rate [m/s]"].to_numpy()
    inner = slice(10, 190)
    assert (h["crack_type [-]"].iloc[inner] == 4).all()
    assert h["crack_ratio [-]"].iloc[-1] > 1.2 * h["crack_ratio [-]"].iloc[0]  # c_dot matters
    np.testing.assert_allclose(rate[inner], fd[inner], rtol=0.02)


def test_friction_is_static_until_the_crack_slides_then_kinetic():
    params, h = confined_shear()
    sliding = h["sliding [-]"].to_numpy()
    assert sliding[0] == 0.0 and h["friction [-]"].iloc[0] == params.crack.mu_s
    assert sliding[-1] == pytest.approx(1.0, abs=1e-6)
    assert h["friction [-]"].iloc[-1] == pytest.approx(params.crack.mu_d, rel=1e-6)
    S = math.sqrt(1.0 + params.crack.mu_d**2)
    assert h["lock_threshold [-]"].iloc[-1] == pytest.approx(params.crack.mu_d / S, rel=1e-6)
    loaded = h["crack_type [-]"] == 4
    assert (h["lock_ratio [-]"][loaded] > h["lock_threshold [-]"][loaded]).all()


def test_a_crack_that_locks_sticks_again():
    """Confinement raised after the slide: the crack locks (type V) and its friction goes back to
    mu_s."""
    params = load_parameters(overrides=["crack.K0=1.5e5"])
    t = np.array([0.0, 20e-6, 40e-6])
    lateral = ("stress", np.array([0.0, -60e6, -900e6]))
    path = LoadingPath(t, {"xx": lateral, "yy": lateral,
                           "zz": ("strain", np.array([0.0, -0.01, -0.04]))})
    h = run_point(params, path, n_out=81, hotspots=False, rtol=1e-8).history
    assert h["sliding [-]"].max() > 0.99
    assert h["crack_type [-]"].iloc[-1] == 5
    assert h["sliding [-]"].iloc[-1] < 1e-6
    assert h["friction [-]"].iloc[-1] == pytest.approx(params.crack.mu_s, abs=1e-6)


def test_a_kinetic_friction_above_the_static_one_does_not_chatter():
    """mu_d > mu_s is read as mu_d = mu_s: the friction stays mu_s and the run does not stall."""
    params, h = confined_shear(["crack.mu_s=0.2", "crack.mu_d=0.3"])
    np.testing.assert_allclose(h["friction [-]"], 0.2)


def test_a_clearance_keeps_the_tablet_in_uniaxial_stress_until_the_gap_closes():
    """Elastic tablet, g = 20 um: no sleeve pressure and eps_rr = -nu eps_zz (uniaxial stress)
    while R_tab eps_rr < g; the sleeve presses once the radial displacement reaches g."""
    params = load_parameters(overrides=["apparatus.clearance=20e-6", "friction.mu_wall=0",
                                        "friction.mu_face=0"])
    run = simulate_column(params, 4.5, ElasticTablet(params), cells=12, duration=80e-6)
    c, R, g = run.cells, params.apparatus.R_tab, params.apparatus.clearance
    nu = params.elastic.nu
    u_r = R * c["eps_rr"]
    open_ = u_r < g * (1 - 1e-9)
    assert open_.any() and (~open_).any()
    assert np.all(c["p_w"][open_] == 0.0)
    np.testing.assert_allclose(c["eps_rr"][open_], -nu * c["eps_zz"][open_], atol=1e-9)
    closed = u_r > g * 1.01
    np.testing.assert_allclose(c["p_w"][closed], run.apparatus.k_sleeve * (u_r - g)[closed],
                               rtol=1e-9)
    # the closure comes when the uniaxial-stress strain -nu eps_zz reaches g / R_tab
    first = np.argmax(~open_, axis=0)
    for j in range(12):
        k = first[j]
        assert -nu * c["eps_zz"][k - 1, j] <= g / R <= R * c["eps_rr"][k, j] / R + 1e-12
    assert np.max(np.abs(run.energy["residual"])) < 0.01 * run.EK


def test_a_drop_weight_run_reports_its_crack_friction_within_the_crack_work(tmp_path):
    """At 4.5 m/s (20 cells): the boundary points' cracks slide under load (a share of their
    loaded time in shear friction), their friction heat per volume stays below the crack work
    that bounds it (docs/model.md section 7.1; the axis points are the documented exception),
    and the crack-type shares add up to one."""
    from pbxmat.dropweight import run_dropweight

    # the v3 set: its wall cracks slide and heat by > 1e4 J/m^3 (the shipped set's by < 1e3)
    run = run_dropweight(load_parameters(V3), 4.5, cells=20, sample_interval=1e-6, burn=False)
    points = run.summary["points"]
    for name, entry in points.items():
        shares = entry["driver"]["crack_type_share_loaded"]
        assert sum(shares.values()) == pytest.approx(1.0)
        if name in "EFG":
            assert 0.0 <= entry["hotspot_friction_heat_J_m3"] <= entry["crack_work_J_m3"]
            assert shares["shear friction"] > 0.1
            assert entry["hotspot_friction_heat_J_m3"] > 1e4
        else:
            # the documented exception (docs/model.md section 7.1, "Energy bound"): on the axis
            # the slip that opens as the locked crack releases on unloading heats by about
            # 10 J/m^3, above the crack work of a crack that hardly grew; negligible beside L2
            heat = entry["hotspot_friction_heat_J_m3"]
            assert 0.0 <= heat < 1e-3 * min(points[p]["hotspot_friction_heat_J_m3"] for p in "EFG")


def test_a_porosity_that_falls_onto_its_floor_is_held_there():
    """Under 400 MPa the weak matrix squeezes its 1e-9 porosity out at a finite rate: the
    integrator stops at f_c = f_min and holds it there, a thousandth of f_c's tolerance (1e-13)
    below, never near the range's end -1e-10; a matrix that starts on its floor (f0 = 0) has no
    root and stays dense."""
    from pbxmat.material.model import MaterialModel

    params = load_parameters(shipped_file("pbx_hmx95.toml"),
                             overrides=FLOW_ONLY + ["plasticity.alpha_p=0"])
    f_min = MaterialModel(params).constants.f_min
    h = run_test(params, "triaxial", 1e4, 0.15, 4e8, hotspots=False, n_out=61).history
    f_c = h["porosity [-]"].to_numpy()
    assert f_c[0] == pytest.approx(1e-9)
    assert np.all(f_c >= f_min - 2e-13) and f_c[-1] == pytest.approx(f_min - 1e-13, abs=1e-15)
    assert h["plastic_strain [-]"].iloc[-1] > 0.05
    dense = load_parameters(V3, overrides=["plasticity.f0=0"])
    h = run_test(dense, "triaxial", 1e4, 0.05, 4e8, hotspots=False, n_out=21).history
    assert np.all(np.abs(h["porosity [-]"]) < 1e-15)
