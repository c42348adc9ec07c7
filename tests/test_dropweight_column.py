"""The drop-weight column against its analytic checks (docs/model.md section 9) and its ledger
(section 10)."""

import math

import numpy as np
import pytest

from pbxmat.dropweight.apparatus import Apparatus, confined_modulus
from pbxmat.dropweight.column import simulate_column
from pbxmat.dropweight.tablet import TabletSetup, new_tablet, tablet_start, tablet_step
from pbxmat.errors import InputError
from pbxmat.kernel_status import NON_FINITE
from pbxmat.material.elastic import ElasticTablet
from pbxmat.material.model import MaterialModel
from pbxmat.material.state import STATE_LAYOUT
from pbxmat.material.update import make_material
from pbxmat.parameters import load_parameters, shipped_file

V = 4.5
MULTIRATE_TOL = 5e-3  # relative; set from the measured agreement (docs/dropweight.md)


@pytest.fixture(scope="module")
def frictionless():
    return load_parameters(overrides={"friction.mu_wall": 0.0, "friction.mu_face": 0.0})


@pytest.fixture(scope="module")
def params():
    return load_parameters()


@pytest.fixture(scope="module")
def params_v3():
    return load_parameters(shipped_file("pbx_hmx95_v3.toml"))


def _elastic(params, **kw):
    return simulate_column(params, V, ElasticTablet(params), **kw)


@pytest.fixture(scope="module")
def rigid_run(frictionless):
    """Elastic tablet between rigid, massless pillars: the spring-mass check of docs/model.md
    section 9."""
    return _elastic(frictionless, cells=40, duration=230e-6, rigid_pillars=True)


@pytest.fixture(scope="module")
def full_run(params):
    """Elastic tablet, elastic steel pillars, wall friction on, 40 cells, to past the peak."""
    return _elastic(params, cells=40, duration=130e-6)


def _spring(params):
    app = Apparatus.from_params(params)
    m = ElasticTablet(params)
    k_ax = app.tablet_stiffness(confined_modulus(m.lam, m.G, app.k_sleeve, app.R_tab))
    wave = math.sqrt(confined_modulus(m.lam, m.G, app.k_sleeve, app.R_tab) / m.rho0)
    return app, k_ax, wave


def test_contact_time_and_peak_force_of_the_spring_mass(rigid_run, frictionless):
    """pi sqrt(M/k_ax) and v sqrt(k_ax M) within 2 %.  The hammer force rings about the
    spring-mass curve by about sqrt(m_tablet / M) = 2.4 % (the tablet's own wave, period
    2 H / c): the peak is taken from the force averaged over that period."""
    app, k_ax, c = _spring(frictionless)
    M = app.M_hammer
    assert rigid_run.contact_time == pytest.approx(math.pi * math.sqrt(M / k_ax), rel=0.02)
    period = 2.0 * app.H_tab / c
    dt = np.diff(rigid_run.time).mean()
    k = int(round(period / dt))
    smooth = np.convolve(rigid_run.hammer["force"], np.ones(k) / k, mode="valid")
    assert smooth.max() == pytest.approx(V * math.sqrt(k_ax * M), rel=0.02)
    ring = math.sqrt(rigid_run.apparatus.area * app.H_tab * frictionless.elastic.rho0 / M)
    assert rigid_run.hammer["force"].max() <= V * math.sqrt(k_ax * M) * (1 + 1.5 * ring)
    assert np.all(rigid_run.hammer["force"] >= 0.0)  # compression-only contact
    assert rigid_run.hammer["velocity"][-1] == pytest.approx(-V, rel=0.01)  # elastic rebound


def test_elastic_energy_is_conserved(rigid_run, full_run):
    """Total energy within 1 % of EK; the ledger's E_el_tablet equals sigma:eps/2 directly."""
    for run in (rigid_run, full_run):
        e = run.energy
        assert np.max(np.abs(e["residual"])) < 0.01 * run.EK
        c = run.cells
        direct = 0.5 * (c["sigma_zz"] * c["eps_zz"] + 2 * c["sigma_rr"] * c["eps_rr"]).sum(1)
        V_cell = run.apparatus.area * run.apparatus.H_tab / run.z0_cells.size
        assert np.max(np.abs(direct * V_cell - e["E_el_tablet"])) < 1e-6 * run.EK
    assert rigid_run.energy["W_contact"][-1] < 1e-4 * rigid_run.EK
    assert full_run.energy["W_friction_wall"][-1] > 0.01 * full_run.EK  # friction is on


def test_sleeve_energy_at_peak_load():
    """E_sleeve = p_w^2 / (2 k_sleeve) per lateral area: about 2.3 J at the peak (docs/model.md
    section 10)."""
    # 2.3 J is the v3 sleeve's, in contact from the start (clearance 0; v4: 13.9 um)
    frictionless = load_parameters(shipped_file("pbx_hmx95_v3.toml"),
                                   overrides={"friction.mu_wall": 0.0, "friction.mu_face": 0.0})
    run = _elastic(frictionless, cells=40, duration=230e-6, rigid_pillars=True)
    assert run.energy["E_sleeve"].max() == pytest.approx(2.3, rel=0.05)


def test_first_wave_arrival_after_the_transit_times(params_v3):
    """The first stress reaches the tablet's bottom cell after the pillar and tablet transits."""
    # the confined wave speed holds for a tablet in contact with its sleeve from the start
    # (the v3 clearance 0; the v4 tablet's first wave runs laterally free, slower)
    params = params_v3
    run = _elastic(params, cells=80, duration=4e-6, sample_interval=0.01e-6)
    app, _, c_tab = _spring(params)
    c_st = app.steel_bar_speed
    Z_st, Z_tab = params.steel.rho * c_st, params.elastic.rho0 * c_tab
    transmitted = 2 * Z_tab / (Z_st + Z_tab) * Z_st * V
    h = app.H_tab / 80
    for cell, depth in ((0, h / 2), (-1, app.H_tab - h / 2)):
        s = -run.cells["sigma_zz"][:, cell]
        t_arr = run.time[np.argmax(s > 0.5 * transmitted)]
        expected = app.H_pillar / c_st + depth / c_tab
        assert t_arr == pytest.approx(expected, abs=3 * h / c_tab)


def test_wall_friction_unloads_the_bottom(full_run):
    """Friction carries part of the load into the sleeve: |sigma_zz| falls with depth."""
    i = np.argmax(full_run.hammer["force"])
    s = -full_run.cells["sigma_zz"][i]
    assert s[0] > 1.1 * s[-1]
    assert np.all(np.diff(s[2:-2]) < 0)


def test_peak_pressure_converges_with_cell_count(params, full_run):
    """Peak pressure (the top cell, whose centre approaches the face as h/2) at 10, 20, 40
    cells: the change halves with each doubling (measured 570.6, 583.0, 590.1 MPa)."""
    peaks = [_elastic(params, cells=n, duration=130e-6).cells["pressure"].max()
             for n in (10, 20)] + [full_run.cells["pressure"].max()]
    d1, d2 = abs(peaks[1] - peaks[0]), abs(peaks[2] - peaks[1])
    assert d2 < 0.7 * d1
    assert d2 < 0.015 * peaks[2]


@pytest.mark.slow
def test_peak_pressure_converges_with_the_pbx_model(params):
    """The same with the PBX material at 20, 40, 80 cells (about 2 minutes)."""
    peaks = [simulate_column(params, V, cells=n, duration=150e-6).cells["pressure"].max()
             for n in (20, 40, 80)]
    d1, d2 = abs(peaks[1] - peaks[0]), abs(peaks[2] - peaks[1])
    assert d2 < 0.7 * d1
    assert d2 < 0.015 * peaks[2]


def test_inelastic_ledger_closes(params):
    """With the PBX model (dissipation by viscosity, plasticity, cracks and friction) the ledger
    closes within 1 % of EK and the elastic remainder stays non-negative to that accuracy."""
    run = simulate_column(params, V, cells=12, duration=150e-6)
    e = run.energy
    assert np.max(np.abs(e["residual"])) < 0.01 * run.EK
    dissipated = e["W_ve"][-1] + e["W_p"][-1] + e["W_friction_wall"][-1]
    assert dissipated > 0.05 * run.EK
    assert e["E_el_tablet"].min() > -0.01 * run.EK


def test_multirate_update_is_exact_for_the_elastic_tablet(params):
    """Linear material: the predictor's stress rate is exact, so updating the material every
    fourth step changes nothing but round-off."""
    every = _elastic(params, cells=12, duration=60e-6, material_every=1)
    fourth = _elastic(params, cells=12, duration=60e-6, material_every=4)
    assert fourth.material_updates < 0.3 * every.material_updates
    # each cell starts on the free-sleeve branch (eps_rr = 0) and comes to press on the sleeve
    assert np.all(every.cells["eps_rr"][0] == 0.0) and np.all(every.cells["eps_rr"][-1] > 0.0)
    for key in ("sigma_zz", "sigma_rr", "eps_zz"):
        ref = every.cells[key]
        np.testing.assert_allclose(fourth.cells[key], ref, rtol=0.0,
                                   atol=1e-9 * np.abs(ref).max())


def test_multirate_update_converges_to_the_per_step_update(params_v3):
    """PBX tablet, 32 cells, 100 us at 4.5 m/s: the material updated every 1, 2 and 4 steps
    (at 32 cells 4 steps are 147 ns, inside the lags' 1.5 tau_rate).  The peak pressure, the
    peak hammer force and the plastic work agree to MULTIRATE_TOL (measured on the v3 set:
    within 5.2e-4, 7.9e-4 and 4.2e-3), and the ledger still closes."""
    # the v3 matrix does not flow stiffly; the v4 matrix's flowing cells close every macro step
    # after one step (docs/model.md, "Stiff plastic flow in the explicit update")
    runs = {k: simulate_column(params_v3, V, cells=32, duration=100e-6, material_every=k)
            for k in (1, 2, 4)}
    ref = runs[1]
    assert ref.material_updates == ref.steps
    for k in (2, 4):
        run = runs[k]
        assert run.material_updates < 1.1 * run.steps / k + 10
        for value in (lambda r: r.cells["pressure"].max(), lambda r: r.hammer["force"].max(),
                      lambda r: r.energy["W_p"][-1]):
            assert value(run) == pytest.approx(value(ref), rel=MULTIRATE_TOL)
        assert np.max(np.abs(run.energy["residual"])) < 0.01 * run.EK


@pytest.mark.parametrize("kw, field", [({"velocity": -1.0}, "velocity"),
                                       ({"cells": 2}, "cells"),
                                       ({"duration": 0.0}, "duration"),
                                       ({"material_every": 0}, "material_every")])
def test_bad_settings_raise_input_error(params, kw, field):
    args = {"velocity": V, "cells": 40, "duration": 1e-6} | kw
    with pytest.raises(InputError, match=field):
        simulate_column(params, args.pop("velocity"), ElasticTablet(params), **args)


@pytest.mark.parametrize("every", [1, 4])
def test_a_non_finite_material_state_stops_with_its_cell_and_time(params, every):
    """The tablet update reports the first cell whose state turns non-finite, and when, in both
    update modes (the column turns the report into a SolverError naming cell and time)."""
    setup = TabletSetup(make_material(params), 1e11, 0.0, every, True)
    tab = new_tablet(MaterialModel(params).initial_state(6))
    tablet_start(setup, tab)
    err = tab.points.err
    tab.points.y[3, STATE_LAYOUT.start("rho")] = np.nan
    work, diss = np.zeros(6), np.zeros((6, 3))
    for k in range(8):
        tablet_step(setup, tab, np.full(6, -1e-5 * (k + 1)), 1e-8, k * 1e-8, work, diss)
        if err[0]:
            break
    assert err[0] == NON_FINITE and err[1] == 3 and err[2] >= 0.0


def test_the_lagged_states_stay_bounded_on_a_coarse_column(params, monkeypatch):
    """At 20 cells a multirate macro step of 4 x 61 ns is 2.4 tau_rate: forward Euler on the
    lagged crack-speed rate and on the sliding state diverged (|rate_seen| 1e22 1/s after 30 us,
    1e141 after 250 us).  The lags enter the stiffness rate (LAG_STIFFNESS / tau_rate), so the
    column's steps stay below 1.5 tau_rate and both lags stay bounded (docs/model.md, "runaway
    guards")."""
    import pbxmat.dropweight.column as column_module
    from pbxmat.material.state import S_RATE, S_SLIDE

    seen = {}
    report = column_module._raise_failure

    def keep_the_tablet(state, tablet):
        seen["y"] = tablet.points.y.copy()
        return report(state, tablet)

    monkeypatch.setattr(column_module, "_raise_failure", keep_the_tablet)
    simulate_column(params, 4.5, cells=20, duration=60e-6)
    y = seen["y"]
    assert np.all(np.isfinite(y))
    assert np.max(np.abs(y[:, S_RATE])) < 1e5  # the strain rates of a 4.5 m/s impact: ~1e3-1e4
    assert np.all((y[:, S_SLIDE] > -1.0) & (y[:, S_SLIDE] < 2.0))
