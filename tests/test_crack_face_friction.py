"""Crack-face friction heat, v4 (docs/model.md section 7.1) and the reaction heat in the bulk
temperature (section 8): the sliding speeds and face fluxes come from the state and its rates
inside the integration, each source is capped by the dissipation it draws on, the faces' heat
leaves the bulk heating, and all reaction heat enters T_b."""

import math

import numpy as np
import pytest

from pbxmat.dropweight import run_dropweight
from pbxmat.dropweight.points import extract_point_histories, loading_path
from pbxmat.material.model import MaterialModel
from pbxmat.parameters import load_parameters, shipped_file
from pbxmat.point.driver import run_points, run_test
from pbxmat.point.integrators import integrate
from pbxmat.point.loading import LoadingPath

#: a matrix that flows under the drop-weight load, cracks that slide with it
PLASTIC_SLIDING = {"hotspot.beta_p": 2.0, "hotspot.kappa_v": 1.0, "hotspot.a_p": 0.2}

#: the v3 set, whose wall cracks slide, heat and ignite at 4.5-6 m/s with PLASTIC_SLIDING (the
#: shipped v4 set does not ignite there)
V3 = shipped_file("pbx_hmx95_v3.toml")


def energy_margin(history):
    """(friction heat, crack work + plastic work) per volume [J/m^3] at every output."""
    heat = history["friction_heat [J/m^3]"].to_numpy()
    bound = (history["crack_work [J/m^3]"] + history["plastic_work [J/m^3]"]).to_numpy()
    return heat, bound


def assert_within_bound(history, label):
    heat, bound = energy_margin(history)
    # both sides are integrated by the same CVODE run; the slack is its tolerance (atol 1e-2
    # J/m^3 on each quadrature at rtol 1e-6, scaled by the driver's rtol)
    slack = 1e-3 * np.abs(bound) + 1.0
    worst = int(np.argmax(heat - bound))
    assert np.all(heat <= bound + slack), (label, worst, heat[worst], bound[worst])


@pytest.fixture(scope="module")
def dropweight_6():
    """6 m/s, 20 cells, plastic sliding on, the burn tail integrated after each ignition."""
    params = load_parameters(V3).with_values(PLASTIC_SLIDING)
    return params, run_dropweight(params, 6.0, cells=20, sample_interval=1e-6, burn=True)


def test_the_face_heat_stays_within_crack_work_plus_plastic_work_at_every_drop_weight_point(
        dropweight_6):
    """At every point A-G and every output time, before and after a point's ignition (the burn
    tail), the friction heat per volume stays below the crack work plus the plastic work (the
    v3 closure broke this at A-D on unloading and at E, G after ignition by 1.4-2.1 x)."""
    _, run = dropweight_6
    ignited = [n for n, e in run.summary["points"].items() if e["ignited"]]
    assert ignited, "the case must ignite somewhere to exercise the burn tail"
    for name, result in run.points.items():
        assert_within_bound(result.history, name)
    # the sources are exercised: plastic sliding heats at L2, both sources are capped
    for name in "EF":
        h = run.points[name].history
        assert h["face_flux_p [W/m^2]"].max() > 1e7
        assert h["friction_heat [J/m^3]"].iloc[-1] > 1e4


def test_the_face_heat_stays_within_the_bound_at_every_point_of_the_shipped_set():
    """The bound of the test above on the shipped set at 6 m/s (no point ignites there)."""
    run = run_dropweight(load_parameters(), 6.0, cells=20, sample_interval=1e-6, burn=True)
    for name, result in run.points.items():
        assert_within_bound(result.history, name)
    assert max(r.history["friction_heat [J/m^3]"].iloc[-1] for r in run.points.values()) > 0.0


def test_the_bulk_temperature_never_falls_below_T0_in_a_burning_drop_weight_run(dropweight_6):
    """v4: the burn heat enters T_b, so a burning point no longer cools below T0 (v3 measured
    283-285 K at E after ignition)."""
    params, run = dropweight_6
    T0 = params.thermal.T0
    for name, result in run.points.items():
        assert result.history["T_bulk [K]"].min() >= T0 - 1.0, name
    burning = [n for n, e in run.summary["points"].items() if e["ignited"]]
    for name in burning:
        h = run.points[name].history
        assert h["reaction_fraction [-]"].iloc[-1] > 1e-3  # the burn did run
        assert h["T_bulk [K]"].iloc[-1] > T0 + 0.5 * h["reaction_fraction [-]"].iloc[-1] \
            * params.reaction.Q_r / params.thermal.c_v


@pytest.mark.parametrize("test, rate, strain, confinement", [
    ("uniaxial-stress", 1e3, 0.05, 0.0), ("triaxial", 1e3, 0.08, 200e6), ("shear", 1e3, 0.05, 0.0)])
def test_the_face_heat_stays_within_the_bound_in_the_ready_made_tests(test, rate, strain,
                                                                       confinement):
    params = load_parameters().with_values({**PLASTIC_SLIDING, "plasticity.sigma0": 40e6})
    history = run_test(params, test, rate, strain, confinement=confinement, n_out=201,
                       hotspots=False).history
    assert_within_bound(history, test)


@pytest.fixture(scope="module")
def wall_point_E():
    """Point E of a 4.5 m/s run (20 cells, kappa_v 3, plastic sliding on): its crack slides in
    shear friction while the matrix flows; the history of the mechanics alone."""
    params = load_parameters(V3).with_values({**PLASTIC_SLIDING, "hotspot.kappa_v": 3.0})
    run = run_dropweight(params, 4.5, cells=20, sample_interval=1e-6, with_points=False)
    path = loading_path(extract_point_histories(run.result, params)["E"])
    result = run_points(params, {"E": path}, t_out=path.time, rtol=1e-4, hotspots=False)["E"]
    return params, result


def test_the_sliding_speeds_are_the_closed_forms_of_the_state(wall_point_E):
    """v_c,el = kappa_v <d delta/dt> and v_c,p = beta_p 2 c sqrt(3) eps_p_dot on type-IV cracks
    (0 on any other type); the fluxes are the capped products of docs/model.md section 7.1 and
    the heat per volume their active shares."""
    params, result = wall_point_E
    h = result.history
    K = MaterialModel(params).constants
    typ = h["crack_type [-]"].to_numpy()
    c = h["crack_radius [m]"].to_numpy()
    tau_f = h["face_shear [Pa]"].to_numpy()
    eps_p_dot = h["plastic_strain_rate [1/s]"].to_numpy()
    rubbing = (typ == 4) & (tau_f > 0.0)
    assert rubbing.sum() > 20 and (~rubbing).any()
    assert (rubbing & (eps_p_dot > 10.0)).sum() > 10  # the matrix flows under a sliding crack
    v_el = h["sliding_speed_el [m/s]"].to_numpy()
    v_p = h["sliding_speed_p [m/s]"].to_numpy()
    np.testing.assert_array_equal(v_el[~rubbing], 0.0)
    np.testing.assert_array_equal(v_p[~rubbing], 0.0)
    np.testing.assert_allclose(v_el[rubbing],
                               3.0 * np.maximum(h["slip_rate [m/s]"].to_numpy(), 0.0)[rubbing],
                               rtol=1e-12)
    # (the table's crack radius is its running maximum: it differs from the state's by less
    # than the integration error, docs/model.md appendix A)
    np.testing.assert_allclose(v_p[rubbing], (2.0 * 2.0 * math.sqrt(3.0) * c * eps_p_dot)[rubbing],
                               rtol=1e-7)
    terms = MaterialModel(params).state_terms(result.solution.y[0])
    S_v = 2.0 * math.pi * terms["crack_radius"] ** 2 * K.N_c
    chi = params.thermal.chi
    q_el = h["face_flux_el [W/m^2]"].to_numpy()
    q_p = h["face_flux_p [W/m^2]"].to_numpy()
    assert np.all(q_el <= 0.5 * tau_f * v_el * (1 + 1e-12))
    assert np.all(q_p <= 0.5 * tau_f * v_p * (1 + 1e-12))
    # the caps: the faces' heat per volume within the dissipation each source draws on
    assert np.all(S_v * q_p * 0.2 <= chi * terms["W_p"] * (1 + 1e-12))
    assert np.all(S_v * q_el / 3.0 <= chi * terms["W_cr"] * (1 + 1e-12))
    assert (q_p > 0.0).any() and (q_el > 0.0).any()
    assert (q_p < 0.5 * tau_f * v_p * (1 - 1e-6)).any()  # the plastic cap binds somewhere
    power = S_v * (q_el / 3.0 + 0.2 * q_p)
    np.testing.assert_allclose(h["friction_power [W/m^3]"], power, rtol=1e-12, atol=1e-300)


def test_beta_p_zero_switches_the_plastic_sliding_off_exactly():
    """beta_p = 0 gives no plastic sliding at all: a_p then changes nothing, bit for bit."""
    base = load_parameters().with_values({"plasticity.sigma0": 40e6})
    runs = [run_test(base.with_values({"hotspot.a_p": a_p}), "triaxial", 1e3, 0.08,
                     confinement=200e6, n_out=101, hotspots=True).history for a_p in (0.05, 0.9)]
    assert (runs[0]["sliding_speed_p [m/s]"] == 0.0).all()
    assert (runs[0]["face_flux_p [W/m^2]"] == 0.0).all()
    for column in runs[0]:
        np.testing.assert_array_equal(runs[0][column], runs[1][column], err_msg=column)


def test_the_faces_heat_is_taken_out_of_the_bulk_heating_once(wall_point_E):
    """The bulk heating and the face heat together are the dissipation chi (W_p + W_ve + W_cr):
    the faces' share is counted once (docs/model.md section 7.1, v4)."""
    params, result = wall_point_E
    model = MaterialModel(params)
    y, D = result.solution.y[0], result.solution.D[0]
    _, info = model.rates(y, D)
    rho_cv = info["rho"] * params.thermal.c_v
    tr_D = D[:, :3].sum(axis=1)
    tr_Dp = info["D_p"][:, :3].sum(axis=1)
    thermoelastic = params.eos.Gamma_s * info["T_bulk"] * (tr_D - tr_Dp)
    bulk_heat = rho_cv * (info["T_mech_rate"] + thermoelastic)
    dissipation = params.thermal.chi * (info["W_p"] + info["W_ve"] + info["W_cr"])
    assert info["friction_power"].max() > 1e-3 * dissipation.max()  # the faces do take a share
    np.testing.assert_allclose(bulk_heat + info["friction_power"], dissipation,
                               rtol=1e-9, atol=1e-9 * dissipation.max())


def test_an_adiabatic_point_at_rest_heats_by_its_reaction_heat_alone():
    """A point held at rest (no strain) at 580 K reacts by the bulk Arrhenius term: T_b ends at
    T_start + lam Q_r / c_v (all reaction heat in T_b, v4), with no mechanical heating."""
    params = load_parameters()
    model = MaterialModel(params)
    t = np.array([0.0, 1e-3])
    zero = ("strain", np.zeros(2))
    path = LoadingPath(t, {c: zero for c in ("xx", "yy", "zz", "yz", "xz", "xy")})
    y0 = model.initial_state(1)
    y0[0, model.layout["T_b"]] = 580.0
    sol = integrate(model, [path], np.linspace(0.0, 1e-3, 11), y0=y0, rtol=1e-9)
    lam = model.layout.view(sol.y[0], "lam")
    T_b = model.layout.view(sol.y[0], "T_b")
    assert 1e-4 < lam[-1] < 0.05  # reacted, far from depletion
    np.testing.assert_allclose(T_b, 580.0 + lam * params.reaction.Q_r / params.thermal.c_v,
                               rtol=1e-9)
    np.testing.assert_allclose(model.layout.view(sol.y[0], "T_mech"), 0.0, atol=1e-9)


def test_the_output_interval_changes_no_verdict_and_the_crack_peak_below_one_percent():
    """The hot-spot forcing is the instantaneous flux of the state at the output times: halving
    or doubling the output interval of a drop-weight point changes neither its verdict nor its
    peak crack temperature by 1 % (the v3 difference quotient of the slip did: single-interval
    spikes ignited F at 2.82 m/s, 20 cells)."""
    params = load_parameters(V3).with_values(PLASTIC_SLIDING)
    run = run_dropweight(params, 4.5, cells=20, sample_interval=1e-6, with_points=False)
    histories = extract_point_histories(run.result, params)
    paths = {n: loading_path(histories[n]) for n in "EFG"}
    outcome = {}
    for dt in (0.5e-6, 1e-6, 2e-6):
        t_out = np.arange(0.0, 300e-6 + 0.5 * dt, dt)
        res = run_points(params, paths, t_out=t_out, rtol=1e-4, hotspots=True, burn=False)
        outcome[dt] = {n: (r.summary["hotspot_ignition"] is not None, r.summary["peak_T_crack_K"])
                       for n, r in res.items()}
    assert any(peak > 450.0 for _, peak in outcome[1e-6].values())  # the cracks do heat
    for dt in (0.5e-6, 2e-6):
        for n in "EFG":
            assert outcome[dt][n][0] == outcome[1e-6][n][0], (n, dt)
            assert outcome[dt][n][1] == pytest.approx(outcome[1e-6][n][1], rel=0.01), (n, dt)
