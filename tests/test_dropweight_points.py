"""Monitored points A-G: their loading histories from the column (docs/model.md section 9)."""

import numpy as np
import pytest

from criteria.dropweight import DropWeightEvaluator, evaluation_of_run
from pbxmat.dropweight.column import simulate_column
from pbxmat.dropweight.friction import tau_face
from pbxmat.dropweight.points import (
    POINTS,
    extract_point_histories,
    integrate_points,
    point_input_table,
)
from pbxmat.dropweight.run import run_dropweight
from pbxmat.material.elastic import ElasticTablet
from pbxmat.parameters import load_parameters, shipped_file


@pytest.fixture(scope="module")
def params():
    return load_parameters()


@pytest.fixture(scope="module")
def column(params):
    return simulate_column(params, 4.5, ElasticTablet(params),
                           cells=40, duration=60e-6)


@pytest.fixture(scope="module")
def histories(column, params):
    return extract_point_histories(column, params)


def test_axis_points_carry_no_shear_and_boundary_points_do(histories):
    for name in "ABC":
        assert np.all(histories[name].tau == 0.0)
        assert np.all(histories[name].v_z == 0.0)
    for name in "DEFG":
        assert histories[name].tau.max() > 1e6
    for name in "EFG":
        assert histories[name].v_z.max() > 0.1


def test_point_cells_and_nodes(column, histories):
    c, n = column.cells, column.nodes
    np.testing.assert_array_equal(histories["A"].eps_zz, c["eps_zz"][:, 0])
    np.testing.assert_array_equal(histories["C"].eps_zz, c["eps_zz"][:, -1])
    mid = 0.5 * (c["eps_zz"][:, 19] + c["eps_zz"][:, 20])
    np.testing.assert_allclose(histories["B"].eps_zz, mid)
    np.testing.assert_allclose(histories["F"].v_z, np.abs(n["v"][:, 20]))
    np.testing.assert_allclose(histories["E"].tau_wall, np.abs(n["tau_wall"][:, 0]))
    np.testing.assert_allclose(histories["G"].p_w, c["p_w"][:, -1])
    # the boundary and axis points of one depth share the column's radially homogeneous state
    np.testing.assert_array_equal(histories["E"].pressure, histories["A"].pressure)


def test_point_shears_follow_model_section_9(column, histories, params):
    app, fr = column.apparatus, params.friction
    face_R = tau_face(column.cells["sigma_zz"][:, 0], app.R_tab, app.R_tab,
                      column.cells["Y_M"][:, 0], column.cells["pressure"][:, 0],
                      params.plasticity.alpha_p, fr.mu_face, fr.m_f)
    # elastic tablet: no cap, so tau_face grows linearly with r
    np.testing.assert_allclose(histories["D"].tau, 0.5 * face_R)
    np.testing.assert_allclose(histories["E"].tau, np.maximum(face_R, histories["E"].tau_wall))
    np.testing.assert_array_equal(histories["F"].tau, histories["F"].tau_wall)
    assert np.all(histories["E"].tau >= histories["E"].tau_wall)


def test_tidy_point_table(histories):
    table = point_input_table(histories)
    assert set(table["point"]) == set(POINTS)
    assert len(table) == 7 * histories["A"].time.size
    assert {"time [s]", "eps_zz [-]", "p_w [Pa]", "tau [Pa]", "v_z [m/s]"} <= set(table.columns)


@pytest.mark.slow
def test_driver_reproduces_the_column_on_the_axis(params):
    """At an axis point the driver, loaded with the column's eps_zz and p_w, gives back the
    column's stresses (same material, same mixed control)."""
    column = simulate_column(params, 4.5, cells=40, duration=60e-6)
    hist = extract_point_histories(column, params)
    res = integrate_points(params, hist, names=("B",), n_out=121)["B"].history
    t = res["time [s]"].to_numpy()
    for key, col in (("stress_zz [Pa]", hist["B"].sigma_zz), ("pressure [Pa]", hist["B"].pressure)):
        ref = np.interp(t, hist["B"].time, col)
        assert np.max(np.abs(res[key].to_numpy() - ref)) < 0.02 * np.max(np.abs(ref))


@pytest.mark.slow
def test_point_tolerance_is_converged(params):
    """POINT_RTOL = 1e-4 against 1e-6 on the seven points of a full 300 us run at 4.5 m/s:
    peak pressure, peak von Mises, final damage and peak hot-spot temperatures (when written:
    pressure 1.6e-5, von Mises 2.8e-5, hot spots 7.6e-4 (0.3 K), damage 1.3e-4 at E and 4e-5
    absolute at D (0.0034) apart; 2 633 against 9 257 right-hand sides)."""
    from pbxmat.dropweight.points import POINT_RTOL

    column = simulate_column(params, 4.5, cells=20, duration=300e-6)
    hist = extract_point_histories(column, params)
    runs = [integrate_points(params, hist, rtol=r) for r in (POINT_RTOL, 1e-6)]
    for name in POINTS:
        a, b = (r[name].history for r in runs)
        for key, rel in (("pressure [Pa]", 5e-5), ("von_mises [Pa]", 1e-4),
                         ("T_crack [K]", 1e-3), ("T_void [K]", 1e-3), ("T_wall [K]", 1e-3)):
            if key in a:
                assert a[key].max() == pytest.approx(b[key].max(), rel=rel), (name, key)
        # damage: relative where it is large (E, F, G: 0.83-0.86), absolute where it is small
        assert a["damage [-]"].iloc[-1] == pytest.approx(b["damage [-]"].iloc[-1], rel=1e-3,
                                                          abs=1e-4)
    assert runs[0]["A"].summary["stats"]["nfev"] < 0.5 * runs[1]["A"].summary["stats"]["nfev"]


def test_search_samples_the_column_at_the_point_interval_with_the_same_results(params):
    """The critical-velocity evaluator samples the column every 1 us (not every 0.05 us): the
    points read the first sample at or after each microsecond either way, so their histories,
    hot spots and verdict are the same, bit for bit."""
    evaluator = DropWeightEvaluator.from_parameters(params, cells=12, duration_s=40e-6)
    coarse = evaluator.run(8.0)
    fine = run_dropweight(params, 8.0, cells=12, duration=40e-6, burn=False)
    assert coarse.result.time.size == 41 and fine.result.time.size > 400  # every step here
    for name, point in fine.points.items():
        assert point.history.equals(coarse.points[name].history)
    ev_coarse, ev_fine = evaluator(8.0), evaluation_of_run(8.0, fine, params)
    assert ev_coarse == ev_fine and ev_coarse.payload == ev_fine.payload


def test_the_batched_points_give_the_results_of_separate_runs():
    """The seven points share one block-diagonal CVODE integration (issue 14 item 2; about 0.9 of
    the cost of seven separate ones).  Its error control sees all of them, so each point's
    history equals its own run within the integration tolerance of POINT_RTOL (the size of the
    tolerance study above), not bit for bit.  Measured at 4.5 m/s (20 cells, 300 us, after the
    column's lag fix): peak pressure 1.8e-5, von Mises 3.1e-4, hot spots 3.8e-4 (the void at G),
    final damage 9.6e-5 absolute, the crack ignition times of E and G 4e-5 and 3.3e-4 relative
    (the CVODE tolerance rtol = 1e-4 of each integration, amplified by the runaway)."""
    # the v3 set: points of it ignite at 4.5 m/s (the shipped v4 set's do not)
    params = load_parameters(shipped_file("pbx_hmx95_v3.toml"))
    column = simulate_column(params, 4.5, cells=20, duration=300e-6)
    hist = extract_point_histories(column, params)
    batched = integrate_points(params, hist, burn=False)
    ignited = 0
    for name in POINTS:
        alone = integrate_points(params, hist, names=(name,), burn=False)[name]
        a, b = batched[name].history, alone.history
        for key, rel in (("pressure [Pa]", 5e-5), ("von_mises [Pa]", 6e-4),
                         ("T_crack [K]", 2e-3), ("T_void [K]", 2e-3), ("T_wall [K]", 2e-3)):
            if key in a:
                assert a[key].max() == pytest.approx(b[key].max(), rel=rel), (name, key)
        assert a["damage [-]"].iloc[-1] == pytest.approx(b["damage [-]"].iloc[-1], abs=2e-4)
        ev_a = batched[name].summary["hotspot_ignition"]
        ev_b = alone.summary["hotspot_ignition"]
        assert (ev_a is None) == (ev_b is None), name
        if ev_a is not None:
            ignited += 1
            assert ev_a["mechanism"] == ev_b["mechanism"]
            assert ev_a["time_s"] == pytest.approx(ev_b["time_s"], rel=1e-3)
    assert ignited >= 1  # the comparison covers an ignition
