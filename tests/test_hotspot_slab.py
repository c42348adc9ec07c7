"""Crack and wall slab hot spots (docs/model.md sections 7.1, 7.3, 7.4): analytic solutions,
balances, meshes."""

import math
from pathlib import Path

import numpy as np
import pytest

from pbxmat.errors import InputError, SolverError
from pbxmat.hotspot import HotspotProperties, solve_crack_hotspot, solve_wall_hotspot
from pbxmat.hotspot.conduction import BANDWIDTH, CRACK, HeatSystem
from pbxmat.hotspot.forcing import PiecewiseForcing
from pbxmat.hotspot.kinetics import enthalpy
from pbxmat.hotspot.slab import slab_mesh, slab_source
from pbxmat.parameters import load_parameters


@pytest.fixture(scope="module")
def props():
    return HotspotProperties.from_parameters(load_parameters())


#: the kinetic friction of the forcing: the face friction stress is MU |sigma_n|
MU = 0.25


def ramp_forcing(t_end=300e-6, n=301):
    """The benchmark forcing: |sigma_n| = 500 MPa (face shear MU |sigma_n|), v_c ramping to
    0.5 m/s at 200 us; returns t, the face shear, the face flux MU |sigma_n| v_c / 2 and a zero
    bulk heating."""
    t = np.linspace(0.0, t_end, n)
    shear = np.full_like(t, MU * 500e6)
    return t, shear, 0.5 * shear * 0.5 * np.minimum(t / 200e-6, 1.0), np.zeros_like(t)


def test_constant_flux_surface_solution(props):
    inert = props.with_values(Z=0.0)
    t = np.linspace(0.0, 100e-6, 101)
    sigma, v = 100e6, 0.08
    q = MU * sigma * v / 2.0
    res = solve_crack_hotspot(inert, t, np.full_like(t, MU * sigma), np.full_like(t, q),
                              np.zeros_like(t), rtol=1e-7)
    exact = inert.T0 + 2.0 * q * np.sqrt(t / math.pi) / inert.effusivity
    late = t >= 2e-6
    assert res.T_crack.max() < inert.T_m  # no melting in this check
    np.testing.assert_allclose(res.T_crack[late] - inert.T0, exact[late] - inert.T0, rtol=5e-3)


def test_energy_balance_with_melting_and_reaction(props):
    t, s, q, _ = ramp_forcing()
    tb = np.full_like(t, 2e5)
    res = solve_crack_hotspot(props, t, s, q, tb)
    assert res.melt_onset_s is not None and res.runaway_s is not None
    assert res.heat_released[-1] > 0.0
    imbalance = res.heat_stored - res.heat_in - res.heat_released
    assert np.max(np.abs(imbalance)) < 1e-8 * res.heat_stored[-1]
    # heat in = friction on one face + bulk heating of the slab, integrated exactly
    tt = res.t
    friction = np.trapezoid(np.interp(tt, t, q), tt)
    bulk = props.rho * props.c_v * props.L_x * 2e5 * tt[-1]
    assert res.heat_in[-1] == pytest.approx(friction + bulk, rel=1e-3)


def test_melting_plateau_lasts_as_long_as_the_latent_heat(props):
    inert = props.with_values(Z=0.0, L_x=1e-6)
    rate = 1e6  # K/s of uniform bulk heating, no face flux
    t = np.linspace(0.0, 600e-6, 601)
    res = solve_crack_hotspot(inert, t, np.zeros_like(t), np.zeros_like(t),
                              np.full_like(t, rate))
    t_on = (inert.T_m - inert.T0) / rate
    t_off = t_on + inert.L_f / (inert.c_v * rate)
    assert res.melt_onset_s == pytest.approx(t_on, rel=2e-3)
    assert res.melt_complete_s == pytest.approx(t_off, rel=2e-3)
    plateau = (res.t > t_on + 10e-6) & (res.t < t_off - 10e-6)
    assert np.all(np.abs(res.T_crack[plateau] - inert.T_m) < 0.1)
    assert res.T_crack[-1] == pytest.approx(inert.T0 + rate * t[-1] - inert.latent_K, abs=0.1)


def test_surface_plateau_under_friction(props):
    """With friction kept through the melt the face rises much more slowly once it melts."""
    inert = props.with_values(Z=0.0)
    t, s, q, tb = ramp_forcing()
    res = solve_crack_hotspot(inert, t, s, q, tb)
    t_on = res.melt_onset_s
    rate = np.gradient(res.T_crack, res.t)
    before = np.interp(t_on - 10e-6, res.t, rate)
    after = np.interp(t_on + 10e-6, res.t, rate)
    assert after < 0.6 * before
    assert res.T_crack[-1] > inert.T_m + 20.0  # the second rise


@pytest.mark.parametrize("first_cell", [1e-8, 5e-8])
def test_independent_of_first_cell(props, first_cell):
    t, s, q, tb = ramp_forcing()
    ref = solve_crack_hotspot(props, t, s, q, tb, first_cell_m=2e-8)
    res = solve_crack_hotspot(props, t, s, q, tb, first_cell_m=first_cell)
    assert res.melt_onset_s == pytest.approx(ref.melt_onset_s, rel=3e-3)
    assert res.runaway_s == pytest.approx(ref.runaway_s, rel=3e-3)
    common = ref.t[ref.T_crack < 700.0]  # before the steep rise of the runaway itself
    diff = np.interp(common, res.t, res.T_crack) - np.interp(common, ref.t, ref.T_crack)
    # the residue is the melt-front resolution of 40 nodes (see the refinement test)
    assert np.max(np.abs(diff)) < 0.015 * (700.0 - props.T0)


def test_mesh_refinement_converges(props):
    inert = props.with_values(Z=0.0)
    t, s, q, tb = ramp_forcing()
    peaks = [solve_crack_hotspot(inert, t, s, q, tb, n_nodes=n, rtol=1e-7).T_crack
             for n in (20, 40, 80)]
    e1 = np.max(np.abs(peaks[0] - peaks[2]))
    e2 = np.max(np.abs(peaks[1] - peaks[2]))
    assert e2 < 0.5 * e1
    assert e2 < 0.01 * (peaks[2].max() - inert.T0)


def test_jacobian_is_banded(props):
    mesh = slab_mesh(props, 12, 1e-7)
    t = np.array([0.0, 1.0])
    forcing = PiecewiseForcing(t, {"s": [5e8, 5e8], "q": [7.5e7, 7.5e7], "tb": [1e5, 1e5]})
    source = slab_source(props, mesh, forcing, CRACK)
    system = HeatSystem(props, mesh, source)
    rng = np.random.default_rng(1)
    T = np.linspace(900.0, 400.0, mesh.n) + rng.uniform(-5, 5, mesh.n)
    state = system.initial_state(T, rng.uniform(0.0, 0.1, mesh.n))
    state[0:-1:2] = enthalpy(props, T) - 50.0 * (T > props.T_m)  # some nodes mid-melt
    f0 = system.derivative(0.5, state)
    jac = np.empty((state.size, state.size))
    for j in range(state.size):
        dy = np.zeros_like(state)
        dy[j] = 1e-6 * max(1.0, abs(state[j]))
        jac[:, j] = (system.derivative(0.5, state + dy) - f0) / dy[j]
    i, j = np.nonzero(jac)
    assert np.max(np.abs(i - j)) == BANDWIDTH
    offsets = {int(d) for d in (i - j)}
    assert {-2, -1, 0, 1, 2} <= offsets


def test_rhs_call_ceiling_and_dense_agrees(props):
    t, s, q, tb = ramp_forcing()
    band = solve_crack_hotspot(props, t, s, q, tb, integrator="band")
    dense = solve_crack_hotspot(props, t, s, q, tb, integrator="dense")
    assert band.nfev < 2500 and band.njev < 120 and 0 < band.steps < band.nfev
    assert band.rhs_calls < band.nfev + 6 * band.njev
    assert dense.runaway_s == pytest.approx(band.runaway_s, rel=1e-9)


def test_explicit_reference_agrees(props):
    inert = props.with_values(Z=0.0)
    t = np.linspace(0.0, 20e-6, 21)
    s = np.full_like(t, MU * 500e6)
    q = 0.5 * s * 0.5
    kw = dict(n_nodes=20, first_cell_m=2e-7)
    ref = solve_crack_hotspot(inert, t, s, q, np.zeros_like(t), integrator="explicit", **kw)
    res = solve_crack_hotspot(inert, t, s, q, np.zeros_like(t), rtol=1e-7, **kw)
    assert np.max(np.abs(res.T_crack - ref.T_crack)) < 0.05
    assert ref.nfev == 4 * ref.steps


def test_melt_viscosity_layer_keeps_the_balance(props):
    viscous = props.with_values(Z=0.0, eta_melt=50.0)
    t = np.linspace(0.0, 200e-6, 201)
    s = np.full_like(t, MU * 300e6)
    res = solve_crack_hotspot(viscous, t, s, 0.5 * s * 0.5, np.zeros_like(t))  # v_c 0.5 m/s
    assert res.melt_complete_s is not None
    shear = max(MU * 300e6, viscous.eta_melt * 0.5 / viscous.l_melt)
    assert res.heat_in[-1] == pytest.approx(shear * 0.5 / 2.0 * t[-1], rel=1e-4)
    assert abs(res.heat_stored[-1] - res.heat_in[-1]) < 1e-8 * res.heat_in[-1]


def test_wall_share_and_wall_equals_crack_with_same_flux(props):
    assert 0.05 < props.wall_share < 0.07
    t = np.linspace(0.0, 50e-6, 51)
    tau, v = np.full_like(t, 50e6), np.full_like(t, 2.0)
    wall = solve_wall_hotspot(props, t, tau, v, np.zeros_like(t))
    crack = solve_crack_hotspot(props, t, np.zeros_like(t), props.wall_share * tau * v,
                                np.zeros_like(t))
    np.testing.assert_allclose(wall.T_wall, crack.T_crack, rtol=1e-6)
    with pytest.raises(AttributeError):
        _ = wall.T_crack


def test_bad_forcing_is_an_input_error(props):
    t = np.linspace(0.0, 1e-6, 3)
    with pytest.raises(InputError, match="face_shear_Pa"):
        solve_crack_hotspot(props, t, -np.ones(3), np.ones(3), np.zeros(3))
    with pytest.raises(InputError, match="increasing"):
        solve_crack_hotspot(props, t[::-1], np.ones(3), np.ones(3), np.zeros(3))


def test_restart_from_a_stored_state_continues_the_history(props):
    t, s, q, tb = ramp_forcing(t_end=250e-6, n=251)
    full = solve_crack_hotspot(props, t, s, q, tb, rtol=1e-7)
    k = 150
    rest = solve_crack_hotspot(props, t[k:], s[k:], q[k:], tb[k:], rtol=1e-7,
                               state0=full.states[k])
    n = min(rest.t.size, full.t.size - k) - 1  # both may stop at the runaway
    np.testing.assert_allclose(rest.T_crack[:n], full.T_crack[k:k + n], atol=0.05)
    assert rest.melt_onset_s is None  # the face had melted before the restart
    with pytest.raises(InputError, match="state0"):
        solve_crack_hotspot(props, t, s, q, tb, state0=full.states[k][:-1])


def test_a_root_followed_by_a_second_one_near_it_does_not_stop_cvode():
    """A recorded G-crack forcing (2.83 m/s, 20 cells, alpha_p = 0.35, kappa_v = 20, K0 =
    2.8e5) whose melt-completion root CVODE once refused to step past ("root found at and very
    near t", CV_ILL_INPUT, reported at t = 5e-324 s): the integration restarts from every
    root (the face melts, freezes and melts again here), completes, records the first melt
    events in order, and agrees with a tighter tolerance."""
    data = np.load(Path(__file__).parent / "data" / "tangent_melt_root_forcing.npz")
    props = HotspotProperties.from_parameters(load_parameters(
        overrides=["plasticity.alpha_p=0.35", "hotspot.kappa_v=20", "crack.K0=2.8e5"]))
    args = (props, data["t"], data["shear"], 0.5 * data["shear"] * data["sliding"],
            data["heating"])
    res = solve_crack_hotspot(*args)
    fine = solve_crack_hotspot(*args, rtol=1e-7)
    assert 0.0 < res.melt_onset_s < res.melt_complete_s < data["t"][-1]
    assert res.melt_complete_s == pytest.approx(fine.melt_complete_s, rel=1e-3)
    # the peak over the integrator's steps; it moves by about 1e-4 between rtol 1e-5 and 1e-8
    # (620.25, 620.31, 620.30, 620.32 K at 1e-5 ... 1e-8)
    assert res.T_peak == pytest.approx(fine.T_peak, rel=2e-4)
    assert res.T_peak > props.T_m  # the face melted through and heated on


def test_temperature_below_the_melting_range_is_the_full_formula_bit_for_bit():
    """temperature_of returns u without the logarithms far below T_m; there the full formula
    rounds to u as well, bit for bit (widths up to 10 K, u from 1 K to 2000 K, z from -1e6 to
    just below the cut), and near the cut and above it the formula is evaluated."""
    import math

    from numba import njit

    from pbxmat.hotspot.kinetics import COLD_Z, _logaddexp0, temperature_of

    @njit
    def full(u, T_m, latent_K, width):
        z = (u - T_m) / width
        return u - width * (_logaddexp0(z) - _logaddexp0(z - latent_K / width))

    rng = np.random.default_rng(7)
    for width in (1e-3, 0.05, 0.5, 2.0, 10.0):
        for latent_K in (0.0, 105.0, 1e4):
            T_m = 520.0
            z = np.concatenate([-np.logspace(6, math.log10(-COLD_Z), 400),
                                COLD_Z - rng.uniform(0.0, 1.0, 400) * 1e-3 * np.arange(400),
                                COLD_Z + np.linspace(0.0, 60.0, 100)])
            u = T_m + z * width
            u = u[(u >= 1.0) & (u <= 2000.0)]
            got = temperature_of(u, T_m, latent_K, width)
            ref = np.array([full(x, T_m, latent_K, width) for x in u])
            assert np.array_equal(got, ref), (width, latent_K)
            cold = (u - T_m) / width < COLD_Z
            assert np.array_equal(got[cold], u[cold])


def test_a_collapsed_hot_spot_step_stops_with_a_solver_error(props):
    """The hot spots' CVODE runs the same compiled one-step loop as the points' mechanics, which
    has no step limit: their right-hand side passes its time through the collapsed-step guard
    (tests/test_stalled_step.py), whose SolverError names the time, the hot spot and T."""
    from pbxmat.hotspot.conduction import _cvode_rhs
    from pbxmat.stalled_step import STALL_CALLS, StalledStep

    mesh = slab_mesh(props, 12, 1e-7)
    forcing = PiecewiseForcing(np.array([0.0, 1.0]),
                               {"s": [5e8, 5e8], "q": [7.5e7, 7.5e7], "tb": [1e5, 1e5]})
    system = HeatSystem(props, mesh, slab_source(props, mesh, forcing, CRACK))
    rhs = _cvode_rhs(system, StalledStep("E (crack)", variable="T"))
    state = system.initial_state(np.full(mesh.n, 300.0), np.zeros(mesh.n))
    state.setflags(write=False)  # as CVODE passes it
    out = np.empty(state.size)
    for _ in range(STALL_CALLS + 1):
        rhs(1e-6, state, out)
    with pytest.raises(SolverError, match="step size has collapsed") as err:
        rhs(1e-6, state, out)
    assert (err.value.time_s, err.value.point, err.value.variable) == (1e-6, "E (crack)", "T")
