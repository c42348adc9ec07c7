"""Hot spots coupled into the material-point driver (docs/model.md sections 7, 10; issue 3 item
4)."""

import numpy as np
import pytest

from pbxmat.parameters import load_parameters, shipped_file
from pbxmat.point.driver import run_test


@pytest.fixture(scope="module")
def params():
    """The starting set (kappa_v = 1): its crack spot stays below runaway in the 1e3 1/s
    uniaxial test, so the fixed-Tc tests below decide where the event falls (with the shipped
    kappa_v = 20 that test ignites by itself)."""
    return load_parameters(shipped_file("pbx_hmx95_literature.toml"))


def test_hotspot_columns_and_bulk_baseline(params):
    res = run_test(params, "uniaxial-stress", rate=1e3, strain=0.05, n_out=201, hotspots=True)
    h = res.history
    for col in ("T_crack [K]", "melt_fraction [-]", "T_void [K]", "hotspot_reaction [-]"):
        assert col in h
    # friction adds heat on top of the bulk: the crack face is never below T_b (to the hot
    # spot's own tolerance: rtol 1e-5 of about 300 K)
    assert np.all(h["T_crack [K]"] >= h["T_bulk [K]"] - 3e-3)
    assert h["T_crack [K]"].max() > h["T_bulk [K]"].max() + 1.0  # type IV cracks slide here
    assert res.summary["peak_T_crack_K"] == pytest.approx(h["T_crack [K]"].max(), rel=1e-9)


def test_locked_cracks_do_not_heat(params):
    # hydrostatic compression: type V, no sliding, so the crack face stays at T_b exactly
    h = run_test(params, "hydrostatic", rate=1e3, strain=0.03, n_out=61, hotspots=True).history
    np.testing.assert_array_equal(h["T_crack [K]"], h["T_bulk [K]"])


def test_fixed_tc_option_gives_a_critical_event_with_burn_and_inert_reference(params):
    base = run_test(params, "uniaxial-stress", rate=1e3, strain=0.05, n_out=201, hotspots=True)
    T = base.history["T_crack [K]"].to_numpy()
    Tc = 0.5 * (params.thermal.T0 + T.max())
    p = params.with_values({"criteria.use_fixed_Tc": True, "criteria.Tc_fixed": float(Tc)})
    res = run_test(p, "uniaxial-stress", rate=1e3, strain=0.05, n_out=201, hotspots=True)
    ev = res.summary["hotspot_ignition"]
    assert ev is not None and ev["mechanism"] == "crack" and ev["T_K"] >= Tc
    t = base.history["time [s]"].to_numpy()
    assert ev["time_s"] == t[np.argmax(T >= Tc)]  # the first output time at or above Tc
    # the inert reference has no reaction (its rate is exactly 0: what is left is the BDF
    # corrector's round-off); the reactive history burns after the event
    assert res.inert is not None and np.abs(res.inert["reaction_fraction [-]"]).max() < 1e-18
    h = res.history
    before = h["time [s]"] < ev["time_s"]
    assert h.loc[before, "reaction_fraction [-]"].max() < 1e-12
    assert h["reaction_fraction [-]"].iloc[-1] > 1e3 * h.loc[before, "reaction_fraction [-]"].max()


def test_without_burn_the_event_is_the_same_and_nothing_is_rerun(params):
    base = run_test(params, "uniaxial-stress", rate=1e3, strain=0.05, n_out=201, hotspots=True)
    T = base.history["T_crack [K]"].to_numpy()
    p = params.with_values({"criteria.use_fixed_Tc": True,
                            "criteria.Tc_fixed": float(0.5 * (params.thermal.T0 + T.max()))})
    full = run_test(p, "uniaxial-stress", rate=1e3, strain=0.05, n_out=201, hotspots=True)
    lean = run_test(p, "uniaxial-stress", rate=1e3, strain=0.05, n_out=201, hotspots=True,
                    burn=False)
    assert lean.summary["hotspot_ignition"] == full.summary["hotspot_ignition"]
    assert lean.inert is None and "burn_run" not in lean.summary["stats"]
    # the history stays the unburnt one: the reactive run before the event, continued
    np.testing.assert_array_equal(lean.history["pressure [Pa]"], base.history["pressure [Pa]"])


def test_sliding_overshoot_keeps_the_friction_between_mu_d_and_mu_s():
    """A sensitivity sample whose point B unloads through type-IV switches (docs/model.md section
    7.1): BDF steps across the switches carry the sliding state far outside [0, 1] (33-80 on this
    grid).  The friction in force must stay between mu_d and mu_s and the face shear >= 0."""
    from pbxmat.dropweight.column import simulate_column
    from pbxmat.dropweight.points import extract_point_histories, loading_path
    from pbxmat.point.driver import run_points

    p = load_parameters().with_values({
        "crack.mu_s": 0.5, "crack.c_init": 8.7e-05, "crack.K0": 1.0e5, "crack.mu_d": 0.2,
        "hotspot.kappa_v": 1.0, "plasticity.sigma0": 3.0e8, "plasticity.alpha_p": 0.0,
        "friction.mu_wall": 0.433333, "friction.m_f": 0.5, "apparatus.M_hammer": 5.0,
        "apparatus.clearance": 3.3e-05})
    column = simulate_column(p, 7.09375, cells=40, duration=300e-6)
    path = loading_path(extract_point_histories(column, p)["B"])
    history = run_points(p, {"B": path}, t_out=np.arange(0, 3001) * 1e-7, rtol=1e-4,
                         hotspots=False)["B"].history
    friction = history["friction [-]"].to_numpy()
    assert friction.min() >= p.crack.mu_d - 1e-12 and friction.max() <= p.crack.mu_s + 1e-12
    assert history["face_shear [Pa]"].min() >= 0.0
    assert (friction < p.crack.mu_s - 1e-3).any()  # the crack did slide: the case is exercised
