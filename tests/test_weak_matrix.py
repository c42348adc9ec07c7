"""A matrix inside the unconfined-strength bands (docs/model.md section 12, v4 ranges: sigma0
10-20 MPa, h 0-20 MPa, alpha_p 0-0.6): the point tests converge, and the column runs it with the
plastic flow backward Euler where forward Euler cannot follow it (docs/model.md, "Stiff plastic
flow in the explicit update")."""

import itertools

import numpy as np
import pytest

from pbxmat.dropweight.column import simulate_column
from pbxmat.dropweight.tablet import TabletSetup, new_tablet, tablet_start, tablet_step
from pbxmat.errors import SolverError
from pbxmat.material.model import MaterialModel
from pbxmat.material.update import IMPLICIT, MAX_SUBSTEPS, make_material
from pbxmat.parameters import load_parameters, shipped_file
from pbxmat.point.driver import run_test

#: the v4 cube of weak matrices (docs/model.md section 12.2.1) at the v3 set's K0 and c_init
WEAK_CUBE = list(itertools.product((10e6, 15e6, 20e6), (0.0, 10e6, 20e6), (0.0, 0.35, 0.6)))


def _weak(sigma0=15e6, h=0.0, alpha_p=None):
    over = {"plasticity.sigma0": sigma0, "plasticity.h": h}
    if alpha_p is not None:
        over["plasticity.alpha_p"] = alpha_p
    # the cube and the numbers below were measured with the v3 set's other levers
    return load_parameters(shipped_file("pbx_hmx95_v3.toml"), overrides=over)


@pytest.fixture(scope="module")
def weak():
    return _weak()


@pytest.fixture(scope="module")
def params_shipped():
    return load_parameters()


@pytest.fixture(scope="module")
def params_v3():
    return load_parameters(shipped_file("pbx_hmx95_v3.toml"))


def test_the_point_tests_of_every_weak_matrix_converge():
    """Each of the 27 weak matrices runs the unconfined (uniaxial-stress) and confined
    (uniaxial-strain) tests quasi-statically (1e-3 1/s) and at 1e3 1/s to 5 % strain (before:
    the quasi-static unconfined test failed at the onset of yield in 90 of 162 such sets); the
    unconfined peak rises with the rate and with sigma0, and confinement raises the peak."""
    peaks = {}
    for (sigma0, h, alpha_p), test, rate in itertools.product(
            WEAK_CUBE, ("uniaxial-stress", "uniaxial-strain"), (1e-3, 1e3)):
        history = run_test(_weak(sigma0, h, alpha_p), test, rate, 0.05, n_out=51).history
        peaks[sigma0, h, alpha_p, test, rate] = -history["stress_zz [Pa]"].min()
    for sigma0, h, alpha_p in WEAK_CUBE:
        unconfined = [peaks[sigma0, h, alpha_p, "uniaxial-stress", r] for r in (1e-3, 1e3)]
        assert unconfined[1] > unconfined[0]
        for rate in (1e-3, 1e3):
            assert peaks[sigma0, h, alpha_p, "uniaxial-strain", rate] \
                > 2.0 * peaks[sigma0, h, alpha_p, "uniaxial-stress", rate]
    for h, alpha_p in itertools.product((0.0, 10e6, 20e6), (0.0, 0.35, 0.6)):
        qs = [peaks[s, h, alpha_p, "uniaxial-stress", 1e-3] for s in (10e6, 15e6, 20e6)]
        assert qs[0] < qs[1] < qs[2]


#: sets of the 648-run grid (benchmarks/weak_matrix.py --grid, the v4 set's other levers) whose
#: quasi-static unconfined test failed CVODE's error test (sigma0, h, alpha_p, K0, c_init,
#: beta_p): the sliding state's switch chattering (four), the yield kink chattering (two), the
#: crack growing unstably past the peak to 5 mm (the last)
ERROR_TEST_FAILURES = [(10e6, 0.0, 0.6, 1e5, 20e-6, 0.0), (10e6, 10e6, 0.0, 2.8e5, 120e-6, 0.0),
                       (15e6, 10e6, 0.0, 2.8e5, 120e-6, 0.0), (15e6, 10e6, 0.35, 5e5, 20e-6, 0.0),
                       (15e6, 20e6, 0.35, 2.8e5, 20e-6, 0.0), (20e6, 20e6, 0.6, 1e5, 20e-6, 0.0),
                       (20e6, 0.0, 0.6, 1e5, 120e-6, 1.0)]


@pytest.mark.parametrize("sigma0, h, alpha_p, K0, c_init, beta_p", ERROR_TEST_FAILURES)
def test_a_fresh_start_after_a_failed_error_test_follows_the_tighter_solution(
        sigma0, h, alpha_p, K0, c_init, beta_p):
    """The quasi-static unconfined tests that failed CVODE's error test at an unlocated switch
    of the model (docs/model.md appendix A, "Choice: a fresh start after a failed error test")
    run to 5 % strain, and their stress and crack agree with the run at a tenfold tighter
    tolerance (measured: peak stress within 2e-6, the final stress within 1 % and the crack
    within 0.8 % on the unstably grown 5 mm crack, within 3e-5 elsewhere)."""
    p = load_parameters(overrides={"plasticity.sigma0": sigma0, "plasticity.h": h,
                                   "plasticity.alpha_p": alpha_p, "crack.K0": K0,
                                   "crack.c_init": c_init, "hotspot.beta_p": beta_p})
    runs = [run_test(p, "uniaxial-stress", 1e-3, 0.05, n_out=51, rtol=rtol)
            for rtol in (1e-6, 1e-7)]
    stress = [-r.history["stress_zz [Pa]"].to_numpy() for r in runs]
    assert stress[0].max() == pytest.approx(stress[1].max(), rel=1e-5)
    assert stress[0][-1] == pytest.approx(stress[1][-1], rel=0.02)
    crack = [r.summary["final_crack_radius_m"] for r in runs]
    assert crack[0] == pytest.approx(crack[1], rel=0.02)


@pytest.mark.parametrize("rate, dt, implicit", [(1e3, 2e-8, False), (1e3, 1e-7, True),
                                                (1e4, 5e-9, True)])
def test_the_column_update_gives_the_drivers_unconfined_peak(weak, rate, dt, implicit):
    """The same law, two integrations: the column's cell update (one cell, the sleeve out of
    reach, the axial strain driven at the rate) and the point driver's CVODE integration give
    the unconfined peak of sigma0 15 MPa to 5 % strain within 1e-4.  Forward Euler follows the
    plastic flow at 1e3 1/s in 20 ns steps (3 G rate dt / (C_JC Y) = 0.45); in 0.1 us steps and
    at 1e4 1/s the update takes it backward Euler (measured agreement 3e-7 at 1e3 1/s in 20 ns
    steps, 3e-5 at 1e4 1/s)."""
    ref = -run_test(weak, "uniaxial-stress", rate, 0.05, n_out=201).history["stress_zz [Pa]"].min()
    setup = TabletSetup(make_material(weak), 1e11, 1.0, 1, True)  # gap 1 R_tab: never pressed
    tab = new_tablet(MaterialModel(weak).initial_state(1))
    tablet_start(setup, tab)
    work, diss = np.zeros(1), np.zeros((1, 3))
    peak = 0.0
    for k in range(int(round(0.05 / rate / dt))):
        tablet_step(setup, tab, np.array([-rate * (k + 1) * dt]), dt, k * dt, work, diss)
        assert tab.points.err[0] == 0
        peak = max(peak, -tab.points.sigma[0, 2])
    assert peak == pytest.approx(ref, rel=1e-4)
    assert abs(tab.points.sigma[0, 0]) < 1e-4 * ref  # the lateral faces stay free
    assert (tab.points.count[IMPLICIT] > 0) == implicit


@pytest.fixture(scope="module")
def weak_runs(weak):
    """sigma0 15 MPa at 4.5 m/s, 40 cells, 150 us (past the peak force), at cfl 0.8 / 0.4 /
    0.2 / 0.1."""
    return {cfl: simulate_column(weak, 4.5, cells=40, duration=150e-6, cfl=cfl)
            for cfl in (0.8, 0.4, 0.2, 0.1)}


def test_the_weak_column_closes_its_energy_ledger(weak_runs):
    """The ledger of the weak-matrix run closes as the shipped set's does (residual 2.4e-5 of EK
    at cfl 0.8; the shipped set: 1.7e-5); the plastic work stays a fraction of the impact
    energy; the column takes part of its steps' plastic flow backward Euler and no subcycles."""
    run = weak_runs[0.8]
    assert np.max(np.abs(run.energy["residual"])) < 1e-4 * run.EK
    assert 0.0 < run.energy["W_p"][-1] < 0.05 * run.EK
    assert run.implicit_steps > 0 and run.substeps == 0


def test_the_weak_column_converges_under_time_step_refinement(weak_runs):
    """Peak hammer force, peak pressure and plastic work at cfl 0.8, 0.4, 0.2 against cfl 0.1:
    the difference shrinks with the step and is below 2 % at cfl 0.8 (measured: peak force
    273.13 / 274.06 / 274.55 / 274.68 kN, plastic work 0.7077 / 0.7050 / 0.7018 / 0.7002 J, so
    1.1 % at the default cfl 0.8)."""
    ref = weak_runs[0.1]
    measures = (lambda r: r.hammer["force"].max(), lambda r: r.cells["pressure"].max(),
                lambda r: r.energy["W_p"][-1])
    for measure in measures:
        errors = [abs(measure(weak_runs[cfl]) / measure(ref) - 1.0) for cfl in (0.8, 0.4, 0.2)]
        assert errors[0] > errors[1] > errors[2]
        assert errors[0] < 2e-2


@pytest.mark.parametrize("sigma0, h", [(10e6, 0.0), (20e6, 20e6)])
def test_the_column_runs_the_ends_of_the_weak_range_at_160_cells(sigma0, h):
    """sigma0 10 MPa (h 0) and 20 MPa (h 20 MPa) at 160 cells, 300 us at 4.5 m/s: the runs finish
    with the ledger closed to 1e-5 of EK and without subcycles (before: sigma0 15 MPa stopped at
    1.1 us on the subcycle limit at 40 cells)."""
    run = simulate_column(_weak(sigma0, h), 4.5, cells=160)
    assert run.time[-1] >= 300e-6 - 1e-9
    assert np.max(np.abs(run.energy["residual"])) < 1e-5 * run.EK
    assert run.substeps == 0 and run.implicit_steps > 0


def test_a_strong_matrix_takes_no_implicit_plastic_step_and_the_shipped_weak_one_does(
        params_v3, params_shipped):
    """The v3 matrix (sigma0 150 MPa) never needs the backward-Euler plastic step at 4.5 m/s:
    its column is the forward-Euler update of before, bit for bit; the shipped weak matrix
    (sigma0 12.7 MPa) does need it there."""
    run = simulate_column(params_v3, 4.5, cells=40)
    assert run.implicit_steps == 0 and run.substeps == 0
    assert simulate_column(params_shipped, 4.5, cells=40).implicit_steps > 0


def test_the_subcycle_limit_stays_a_guard(params_shipped):
    """An explicit material rate beyond what MAX_SUBSTEPS subcycles can follow (a lag of 1 ps:
    3.3e11 1/s) stops the column with a SolverError naming cell, time and variable instead of
    subcycling without end."""
    fast = load_parameters(overrides={"crack.tau_rate": 1e-12})
    with pytest.raises(SolverError, match=f"more than {MAX_SUBSTEPS} subcycles") as info:
        simulate_column(fast, 4.5, cells=20, duration=1e-6)
    assert info.value.point == "column cell 0" and info.value.variable == "stiffness_rate"
    assert info.value.time_s == 0.0


def test_the_crushed_tablet_at_50_m_s_runs_with_its_ledger_closed(params_shipped):
    """At the column's top velocity the first cell is crushed to 8.7 GPa within 60 us: the
    forward-Euler update of its plastic flow asked for 3e11 1/s and stopped on the subcycle
    limit within 1.2 us; with that flow backward Euler the run goes on and the ledger closes."""
    run = simulate_column(params_shipped, 50.0, cells=20, duration=60e-6)
    assert run.cells["pressure"].max() > 5e9
    assert np.max(np.abs(run.energy["residual"])) < 1e-4 * run.EK
    assert run.implicit_steps > 0


@pytest.mark.parametrize("velocity, cells", [(11.0, 40), (9.25, 8)])
def test_the_shipped_set_runs_the_column_past_its_first_plastic_collapse(params_shipped,
                                                                          velocity, cells):
    """The shipped (v4) matrix at 11 m/s (40 cells) and 9.25 m/s (8 cells), 15 us: the top cell
    yields under the first wave with its porosity at the floor (before: at 10.7 us the
    backward-Euler step stopped at the floor and left a flow rate of 2.8e8 1/s, the next step's
    control took it explicitly, eps_rr jumped to 0.37 and the control matrix went singular; at
    9.25 m/s the stress turned non-finite at 11.1 us).  The ledger closes, the radial strain
    stays that of a tablet in its sleeve (from 0 to the clearance plus the sleeve's compliance
    at the largest radial stress; before: 0.37 and -0.31) and the pressure below 3 GPa."""
    run = simulate_column(params_shipped, velocity, cells=cells, duration=15e-6)
    assert run.time[-1] >= 15e-6 - 1e-9
    assert np.max(np.abs(run.energy["residual"])) < 1e-4 * run.EK
    app = run.apparatus
    gap = params_shipped.apparatus.clearance / app.R_tab
    eps_rr = run.cells["eps_rr"]
    compliance = np.abs(run.cells["sigma_rr"]).max() / (app.k_sleeve * app.R_tab)
    assert 0.0 <= eps_rr.min() and eps_rr.max() < gap + 1.5 * compliance
    assert run.cells["pressure"].max() < 3e9
    assert run.implicit_steps > 0
