"""Material responses of the full point model under the driver (docs/model.md sections 1-6, 8)."""

import numpy as np
import pytest

from pbxmat.material.tensors import COMPONENTS, to_matrix
from pbxmat.parameters import load_parameters, shipped_file
from pbxmat.point.driver import run_point, run_test
from pbxmat.point.loading import LoadingPath, PathBatch

# cracks that never grow and never soften, and a matrix that never yields
ELASTIC = {"crack.K0": 1e8, "crack.a_cr": 0.1, "plasticity.sigma0": 1e10}  # the schema maxima


@pytest.fixture(scope="module")
def params():
    return load_parameters()


@pytest.fixture(scope="module")
def params_v3():
    """The v3 set: a strong matrix (sigma0 150 MPa) under which cracks grow before it flows
    and the porosity compacts without reaching its floor within 5 % strain."""
    return load_parameters(shipped_file("pbx_hmx95_v3.toml"))


def maxwell_shear(params, t, rate_xz, t_hold=None):
    """Analytic s_xz of the Maxwell model for a constant tensor shear rate, optional hold."""
    G_n = np.array(params.viscoelastic.G_n)
    r_n = np.array(params.viscoelastic.r_n)
    t = np.asarray(t)[:, None]
    ramp_t = t if t_hold is None else np.minimum(t, t_hold)
    with np.errstate(divide="ignore", invalid="ignore"):
        up = np.where(r_n > 0, (1 - np.exp(-r_n * ramp_t)) / np.where(r_n > 0, r_n, 1), ramp_t)
    s = 2 * G_n * rate_xz * up
    if t_hold is not None:
        s = s * np.exp(-r_n * np.maximum(t - t_hold, 0.0))
    return s.sum(axis=1)


def test_unloaded_point_stays_at_rest(params):
    path = LoadingPath(np.array([0.0, 1e-3]), {c: ("strain", np.zeros(2)) for c in COMPONENTS})
    inert = run_point(params, path, n_out=11, reactive=False).history
    assert np.all(inert["pressure [Pa]"] == 0.0)
    assert np.all(inert["T_bulk [K]"] == params.thermal.T0)
    # with reaction the bulk Arrhenius term runs at Z exp(-T_a/T0) ~ 2e-20 1/s at 293 K:
    # its heat is real but below 1e-9 Pa and invisible in T
    h = run_point(params, path, n_out=11).history
    assert np.abs(h["pressure [Pa]"]).max() < 1e-9
    assert np.all(h["T_bulk [K]"] == params.thermal.T0)


def test_maxwell_constant_rate_matches_analytic(params):
    p = params.with_values(ELASTIC)
    rate = 500.0  # tensor shear rate D_xz [1/s]
    res = run_test(p, "shear", rate=2 * rate, strain=0.01, n_out=41, rtol=1e-8)
    h = res.history
    expected = maxwell_shear(p, h["time [s]"].to_numpy(), rate)
    np.testing.assert_allclose(h["stress_xz [Pa]"], expected, rtol=2e-5, atol=1e3)
    # isochoric: the only pressure is the Grueneisen term of the shear work, (1-f) Gamma rho_s0 e
    grun = (1 - h["porosity [-]"]) * p.eos.Gamma_s * p.rho_s0 * h["internal_energy [J/kg]"]
    np.testing.assert_allclose(h["pressure [Pa]"], grun, rtol=1e-6, atol=1e-3)


def test_maxwell_relaxation_matches_analytic(params):
    p = params.with_values(ELASTIC)
    t = np.array([0.0, 5e-6, 40e-6])
    gam = np.array([0.0, 2e-3, 2e-3])  # tensor eps_xz: ramp, then hold
    controls = {c: ("strain", np.zeros(3)) for c in ("xx", "yy", "zz", "yz", "xy")}
    controls["xz"] = ("strain", gam)
    h = run_point(p, LoadingPath(t, controls), n_out=81, rtol=1e-8).history
    expected = maxwell_shear(p, h["time [s]"].to_numpy(), 2e-3 / 5e-6, t_hold=5e-6)
    np.testing.assert_allclose(h["stress_xz [Pa]"], expected, rtol=5e-5, atol=2e3)
    # during the hold the stress relaxes monotonically, never below the equilibrium spring's
    hold = h[h["time [s]"] >= 5e-6]["stress_xz [Pa]"].to_numpy()
    assert np.all(np.diff(hold) < 0) and hold[-1] > 2 * p.viscoelastic.G_n[0] * 2e-3


def test_lateral_stresses_vanish_in_uniaxial_stress(params):
    # imposed to the integrator's accuracy: at rtol 1e-8 below 1e-6 of the peak
    h = run_test(params, "uniaxial-stress", rate=1e3, strain=0.03, n_out=61, rtol=1e-8).history
    peak = np.abs(h["stress_zz [Pa]"]).max()
    for c in ("xx", "yy", "yz", "xz", "xy"):
        assert np.abs(h[f"stress_{c} [Pa]"]).max() < 1e-6 * peak


def test_damage_monotone_within_unit_interval_and_dissipation_positive(params):
    for test in ("uniaxial-stress", "shear", "uniaxial-strain"):
        h = run_test(params, test, rate=1e3, strain=0.05, n_out=101).history
        d = h["damage [-]"].to_numpy()
        # monotone to round-off (cracks never heal; CVODE's corrector moves c by ~1e-15 relative)
        assert np.all((d >= 0) & (d < 1)) and np.all(np.diff(d) >= -1e-12 * d[1:])
        for col in ("viscous_dissipation [J/m^3]", "plastic_work [J/m^3]",
                    "crack_dissipation [J/m^3]"):
            w = h[col].to_numpy()
            assert w[0] == 0.0 and np.all(np.diff(w) >= -1e-9 * max(w.max(), 1.0)), (test, col)


def test_no_crack_growth_when_self_locked(params):
    # hydrostatic compression: type V everywhere, the crack keeps its initial radius
    h = run_test(params, "hydrostatic", rate=1e3, strain=0.03, n_out=31).history
    assert set(h["crack_type [-]"].iloc[1:]) == {5}
    assert np.all(h["crack_radius [m]"] == params.crack.c_init)


def test_compressive_stress_rises_with_strain_rate(params):
    # flow stress at 3 % strain, before the quasi-static peak (the peaks: the slow study below)
    stress = []
    for rate in (1e-3, 1.0, 1e3):
        h = run_test(params, "uniaxial-stress", rate=rate, strain=0.03, n_out=31).history
        stress.append(-h["stress_zz [Pa]"].iloc[-1])
    assert stress[0] < stress[1] < stress[2]


@pytest.mark.slow
def test_peak_compressive_stress_rises_with_strain_rate(params_v3):
    """On the v3 set, whose cracks soften it into a peak inside the run; the shipped v4 matrix
    still hardens at 5 % strain (docs/validation.md, "The material responses"), so its
    strength rises with the rate at a fixed strain (the test above)."""
    peaks = []
    for rate, strain in ((1e-3, 0.05), (1.0, 0.06), (1e3, 0.05)):
        s = run_test(params_v3, "uniaxial-stress", rate=rate, strain=strain, n_out=121).summary
        assert abs(s["strain_at_peak"]) < strain * 0.98  # the peak lies inside the run
        peaks.append(-s["peak_stress_Pa"])
    assert peaks[0] < peaks[1] < peaks[2]


def test_compaction_under_pressure_reduces_porosity_and_heats(params, params_v3):
    # monotone compaction on the v3 set: the shipped weak matrix collapses the porosity onto its
    # floor f_min within 2 % strain, where the collapse rate drops to zero in one jump
    for p in (params_v3, params):
        h = run_test(p, "uniaxial-strain", rate=1e3, strain=0.05, n_out=51).history
        f = h["porosity [-]"].to_numpy()
        assert f[-1] < p.plasticity.f0
        assert h["T_bulk [K]"].iloc[-1] > p.thermal.T0
        assert h["plastic_strain [-]"].iloc[-1] > 0
        if p is params_v3:
            assert np.all(np.diff(f) <= 1e-15)


def rotation(axis_angle):
    ax = np.asarray(axis_angle[:3], float)
    ax = ax / np.linalg.norm(ax)
    a = axis_angle[3]
    K = np.array([[0, -ax[2], ax[1]], [ax[2], 0, -ax[0]], [-ax[1], ax[0], 0]])
    return np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K


def rotate(Q, rows):
    """Q a Q^T of each Voigt row (n, 6)."""
    out = []
    for row in rows:
        m = Q @ to_matrix(row) @ Q.T
        out.append([m[0, 0], m[1, 1], m[2, 2], m[1, 2], m[0, 2], m[0, 1]])
    return np.array(out)


def test_rotating_the_strain_path_rotates_the_stress(params_v3):
    # the v3 set: its cracks grow on this path (the shipped weak matrix flows first, c stays put)
    params = params_v3
    t = np.array([0.0, 30e-6])
    base = np.zeros((2, 6))
    base[1] = [0.012, 0.009, -0.03, 0.0, 0.004, 0.0]  # a path that grows cracks
    Q = rotation([1.0, 2.0, 0.5, 0.7])
    rot = rotate(Q, base)
    paths = {}
    for name, e in (("base", base), ("rotated", rot)):
        paths[name] = LoadingPath(t, {c: ("strain", e[:, k]) for k, c in enumerate(COMPONENTS)})
    h0 = run_point(params, paths["base"], n_out=31, rtol=1e-8).history
    h1 = run_point(params, paths["rotated"], n_out=31, rtol=1e-8).history
    s0 = h0[[f"stress_{c} [Pa]" for c in COMPONENTS]].to_numpy()
    s1 = h1[[f"stress_{c} [Pa]" for c in COMPONENTS]].to_numpy()
    s0_rot = rotate(Q, s0)
    assert h0["crack_radius [m]"].iloc[-1] > 1.5 * params.crack.c_init
    np.testing.assert_allclose(s1, s0_rot, atol=1e-5 * np.abs(s0).max())
    np.testing.assert_allclose(h1["damage [-]"], h0["damage [-]"], rtol=1e-5)


def test_cvode_converges_as_the_tolerance_shrinks(params):
    ref = run_test(params, "uniaxial-stress", rate=1e3, strain=0.04, n_out=41, rtol=1e-10)
    errs = []
    for rtol in (1e-4, 1e-6, 1e-8):
        h = run_test(params, "uniaxial-stress", rate=1e3, strain=0.04, n_out=41, rtol=rtol)
        errs.append(np.abs(h.history["stress_zz [Pa]"] - ref.history["stress_zz [Pa]"]).max())
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 1e-5 * abs(ref.summary["peak_stress_Pa"])


def test_explicit_reference_converges_at_second_order(params):
    strain, rate = 0.01, 1e3  # 10 us of uniaxial strain
    ref = run_test(params, "uniaxial-strain", rate=rate, strain=strain, n_out=11, rtol=1e-10)
    errs = []
    for dt in (20e-9, 10e-9):
        h = run_test(params, "uniaxial-strain", rate=rate, strain=strain, n_out=11,
                     method="explicit", dt=dt)
        errs.append(np.abs(h.history["stress_xx [Pa]"] - ref.history["stress_xx [Pa]"]).max())
    order = np.log2(errs[0] / errs[1])
    assert 1.6 < order < 2.6, errs


def test_rhs_call_ceiling(params):
    # a lost stiff behaviour (e.g. a broken tangent or tolerances) shows as many more calls
    # (269 right-hand sides and 5 Jacobians when written)
    res = run_test(params, "uniaxial-strain", rate=1e3, strain=0.05, n_out=51)
    assert res.summary["stats"]["nfev"] < 600 and res.summary["stats"]["njev"] < 20


@pytest.mark.parametrize("which", [
    "v3",
    "shipped",
])
def test_batched_jacobian_is_the_block_diagonal_derivative(which, params, params_v3):
    """The one-call difference-quotient Jacobian against central differences taken one state
    variable and one point at a time, on two loaded points (plastic, porous, cracked)."""
    from pbxmat.material.model import MaterialModel

    params = params_v3 if which == "v3" else params
    from pbxmat.point.integrators import _BatchRHS, integrate
    from pbxmat.point.loading import ready_made

    model = MaterialModel(params)
    paths = [ready_made("uniaxial-strain", 1e3, 0.03), ready_made("uniaxial-stress", 1e3, 0.03)]
    t = np.linspace(0.0, 20e-6, 5)
    sol = integrate(model, paths, t)
    size = model.layout.size
    rhs = _BatchRHS(model, paths, np.zeros(2, dtype=bool), 1e-6,
                    typical=model.absolute_tolerance(scale=1e6), f_c_slack=1e-10,
                    names=["a", "b"])
    y = sol.y[:, -1].ravel()
    f0 = np.empty_like(y)
    rhs(t[-1], y, f0)
    J = np.empty((y.size, y.size))
    rhs.jacobian(t[-1], y, f0, J)
    assert np.all(J[:size, size:] == 0.0) and np.all(J[size:, :size] == 0.0)
    ref = np.zeros_like(J)
    f1, f2 = np.empty_like(y), np.empty_like(y)
    f_c = model.layout["f_c"].start
    for j in range(y.size):
        h = 1e-4 * max(abs(y[j]), rhs.typical[j % size])
        # a porosity held on its floor (the confined uniaxial-strain point of the shipped set)
        # is a corner of the rates: there the derivative is the held side's, below the floor
        corner = j % size == f_c and y[j] <= model.constants.f_min
        for sign, f in ((1.0, f1), (-1.0, f2)):
            yy = y.copy()
            yy[j] += sign * h if not corner else min(sign, 0.0) * h
            rhs(t[-1], yy, f)
        ref[:, j] = (f1 - f2) / (h if corner else 2.0 * h)
    scale = np.abs(ref).max(axis=1, keepdims=True) + 1e-300  # per row: each rate's own scale
    # the bulk reaction's rows (Arrhenius rates ~1e-20 1/s near 300 K) are left out: their
    # one-sided quotients are at round-off (a 1e-14 increment changes a 3.5e-20 rate by 3.5e-34)
    names = model.layout.names_of_index()
    rows = np.array([names[i % size] not in ("lam_a", "lam") for i in range(y.size)])
    assert np.max(np.abs(J - ref)[rows] / scale[rows]) < 1e-2
    assert np.median(np.abs(J - ref)[ref != 0] / np.abs(ref[ref != 0])) < 1e-4


@pytest.mark.parametrize("which", ["shipped", "v3"])
def test_no_rate_reads_the_slots_the_jacobian_skips(which, params, params_v3):
    """Every slot of UNREAD_SLOTS changes no rate of the batched right-hand side, bit for bit,
    however far it is moved (at loaded states: plastic, porous, cracked, rubbing), so their
    Jacobian columns are zero; the Jacobian leaves them zero and fills the others."""
    from pbxmat.material.model import MaterialModel
    from pbxmat.point.integrators import _UNREAD, UNREAD_SLOTS, _BatchRHS, integrate
    from pbxmat.point.loading import ready_made

    params = params_v3 if which == "v3" else params
    model = MaterialModel(params)
    paths = [ready_made("uniaxial-strain", 1e3, 0.03), ready_made("shear", 1e3, 0.03),
             ready_made("triaxial", 1e3, 0.03, 50e6, params.K_bulk)]
    t = np.linspace(0.0, 25e-6, 6)
    sol = integrate(model, paths, t)
    size = model.layout.size
    rhs = _BatchRHS(model, paths, np.zeros(3, dtype=bool), 1e-6,
                    typical=model.absolute_tolerance(scale=1e6), f_c_slack=1e-10,
                    names=["a", "b", "c"])
    unread = np.concatenate([np.arange(size)[model.layout[name]] for name in UNREAD_SLOTS])
    assert np.array_equal(np.nonzero(_UNREAD)[0], np.sort(unread))
    for k in range(1, t.size):
        y = sol.y[:, k].ravel()
        f0, f = np.empty_like(y), np.empty_like(y)
        rhs(t[k], y, f0)
        start = rhs.D.copy()  # every solve from the same strain rate, as the Jacobian's are
        rhs(t[k], y, f0)
        for j in unread:
            for point in range(3):
                for moved in (y[point * size + j] * 3.0 + 1.0, -1e3):
                    yy = y.copy()
                    yy[point * size + j] = moved
                    rhs.D[:] = start
                    rhs(t[k], yy, f)
                    assert np.array_equal(f, f0), (k, model.layout.names_of_index()[j])
        rhs.D[:] = start
    J = np.empty((y.size, y.size))
    rhs.jacobian(t[-1], y, f0, J)
    columns = np.tile(_UNREAD, 3)
    assert np.all(J[:, columns] == 0.0)
    for point in range(3):  # the coupled states' columns are filled (40 of them at these states)
        block = J[point * size:(point + 1) * size, point * size:(point + 1) * size]
        assert np.count_nonzero(np.any(block != 0.0, axis=0)) >= 30


def test_crack_rate_lag_converges(params):
    # docs/model.md section 3, choice 1: the lag of the crack-speed rate is far below the loading
    # times
    peaks = []
    for tau in (1e-7, 1e-8):
        p = params.with_values({"crack.tau_rate": tau})
        peaks.append(run_test(p, "uniaxial-stress", rate=1e3, strain=0.04, n_out=81)
                     .summary["peak_stress_Pa"])
    assert peaks[0] == pytest.approx(peaks[1], rel=2e-3)


def test_traction_is_carried_in_proportion_to_the_intact_share(params):
    """A ``traction`` row imposes sigma = (1 - d_cr) tau: on a point cracked past a_cr the
    strain stays near tau / (2 G) instead of running away, and with no damage it is a stress."""
    from pbxmat.material.model import MaterialModel
    from pbxmat.point.integrators import integrate

    model = MaterialModel(params, reactive=False)
    t = np.linspace(0.0, 20e-6, 21)
    tau = 30e6 * t / t[-1]
    lateral = {c: ("stress", -200e6 * t / t[-1]) for c in ("xx", "yy", "zz")}
    y0 = model.initial_state(2)
    y0[1, model.layout["c"]] = 4.0 * params.crack.a_cr          # d_cr = 64/65
    paths = [LoadingPath(t, {**lateral, "xz": (kind, tau)}) for kind in ("stress", "traction")]
    xz = COMPONENTS.index("xz")
    sol = integrate(model, paths, t, y0=y0, rtol=1e-8)
    d = model.damage(sol.y[1])
    np.testing.assert_allclose(model.stress(sol.y[1])[:, xz], (1.0 - d) * tau, rtol=2e-3,
                               atol=1e3)
    intact, cracked = (abs(model.strain(sol.y[i])[-1, xz]) for i in range(2))
    assert cracked < 3.0 * intact  # intact: the same tau as a stress on the virgin point
    # the same cracked point under the plain stress cannot keep up: far larger strain
    plain = integrate(model, paths[:1], t, y0=y0[1:], rtol=1e-8).y[0]
    assert abs(model.strain(plain)[-1, xz]) > 20.0 * cracked


def test_burn_from_an_unextended_crack_cannot_make_a_pressure_jump(params):
    """docs/model.md section 10, "Choice 5": the burn term of docs/model.md section 8 spreads from
    the dominant crack's
    faces, S_v = 2 pi c^2 N_c.  For the initial 60 um crack at about 1 GPa it burns
    lam = S_v r_b(p) t (checked here) in 10 us, far too little for a 50 MPa P jump; so the shipped
    verdict takes Tc alone and reports the P jump beside it."""
    from scipy.integrate import cumulative_trapezoid

    from pbxmat.material.model import MaterialModel
    from pbxmat.point.integrators import integrate

    t = np.array([0.0, 1e-6, 11e-6])
    squeeze = {c: ("strain", np.array([0.0, -0.025, -0.025])) for c in ("xx", "yy", "zz")}
    path = LoadingPath(t, {**squeeze, **{c: ("strain", np.zeros(3)) for c in ("yz", "xz", "xy")}})
    model = MaterialModel(params)
    t_out = np.linspace(1e-6, 11e-6, 11)
    y1 = integrate(model, [path], np.array([0.0, 1e-6])).y[:, -1]
    runs = [integrate(model, [path], t_out, y0=y1, burning=np.array([b]), rtol=1e-8).y[0]
            for b in (False, True)]
    lam = [model.layout.view(y, "lam") for y in runs]
    p = model.pressure(runs[1])
    c = model.layout.view(runs[1], "c")
    S_v = 2.0 * np.pi * c**2 * model.N_c
    r_b = params.reaction.r0 * (p / 1e6) ** params.reaction.n_b
    expected = cumulative_trapezoid(S_v * r_b, t_out, initial=0.0)
    assert p.min() > 0.9e9
    np.testing.assert_allclose(lam[1] - lam[0], expected, rtol=0.02, atol=1e-12)
    dp = model.pressure(runs[1])[-1] - model.pressure(runs[0])[-1]
    assert 0.0 < dp < 0.05 * params.criteria.dP_jump


def test_a_point_that_cannot_carry_its_stress_stops_with_a_named_error(params):
    """A shear stress far above what a cracked-through point carries drives its strain past
    MAX_STRAIN: the run stops with a SolverError naming the time, the point and the strain."""
    from pbxmat.errors import SolverError
    from pbxmat.material.model import MaterialModel
    from pbxmat.point.integrators import MAX_STRAIN, integrate

    model = MaterialModel(params, reactive=False)
    t = np.linspace(0.0, 20e-6, 21)
    y0 = model.initial_state(1)
    y0[0, model.layout["c"]] = 10.0 * params.crack.a_cr          # G_eff = G / 1001
    path = LoadingPath(t, {"xz": ("stress", 100e6 * t / t[-1])})
    with pytest.raises(SolverError, match=f"exceeds {MAX_STRAIN:g}") as err:
        integrate(model, [path], t, y0=y0, names=["wall"])
    assert err.value.point == "wall" and err.value.variable == "strain"
    assert 0.0 < err.value.time_s < t[-1]


def test_stress_rate_is_affine_in_the_strain_rate_with_the_exact_tangent(params):
    """sigma_dot(D2) - sigma_dot(D1) = tangent : (D2 - D1) from one set of state terms, on a
    loaded (plastic, cracked, porous) state: what lets the control solve stop after one
    Newton step, and evaluate the state terms once."""
    from pbxmat.material.model import MaterialModel

    model = MaterialModel(params)
    y = run_test(params, "uniaxial-stress", rate=1e3, strain=0.04, n_out=21).solution.y[0, -1:]
    rng = np.random.default_rng(7)
    terms = model.state_terms(y)
    D1, D2 = rng.normal(scale=1e3, size=(2, 1, 6))
    _, info1 = model.rates_at(y, terms, D1)
    _, info2 = model.rates_at(y, terms, D2)
    predicted = np.einsum("nij,nj->ni", model.tangent(info1), D2 - D1)
    change = info2["stress_rate"] - info1["stress_rate"]
    np.testing.assert_allclose(change, predicted, rtol=1e-9, atol=1e-9 * np.abs(change).max())
    ydot, info = model.rates(y, D2)
    np.testing.assert_array_equal(ydot, model.rates_at(y, terms, D2)[0])
    # the stress rate alone, as the control solve's first residual takes it: bit for bit
    for D in (D1, D2):
        np.testing.assert_array_equal(model.stress_rate_at(y, terms, D),
                                      model.rates_at(y, terms, D)[1]["stress_rate"])
    np.testing.assert_array_equal(model.tangent(terms), model.tangent(info1))


def test_control_solve_takes_one_newton_step(params):
    """The stress rate is affine in D and the tangent exact, so the control solve converges in
    one Newton step from a poor guess on a loaded (plastic, cracked) state, and meets the imposed
    strain rate and the free lateral stresses there."""
    from pbxmat.material.model import MaterialModel
    from pbxmat.material.state import INFO_LAYOUT, INFO_SIZE
    from pbxmat.point.control import solve_point
    from pbxmat.point.loading import ready_made

    model = MaterialModel(params)
    y = run_test(params, "uniaxial-stress", rate=1e3, strain=0.04, n_out=21).solution.y[0, -1]
    a, b = ready_made("uniaxial-stress", 1e3, 0.04).coefficients()
    g_dot = np.where(a == 0.0, -1e3, 0.0)
    D = np.zeros(6)
    info = np.zeros(INFO_SIZE)
    ydot = np.empty_like(y)
    status, _, steps, _, _ = solve_point(y, D, a, b, g_dot, g_dot, -1.0, False,
                                         model.constants, info, ydot)
    stress_rate = INFO_LAYOUT.view(info, "stress_rate")
    assert status == 0 and steps == 1
    assert abs(D[2] + 1e3) < 1e-9 and np.abs(stress_rate[[0, 1, 3, 4, 5]]).max() \
        < 1e-6 * np.abs(stress_rate).max()


@pytest.mark.parametrize("smooth", [False, True])
def test_path_targets_are_the_interpolant_and_its_slope(smooth):
    """LoadingPath.target against scipy's PCHIP (smooth) or np.interp (linear), brute force."""
    from scipy.interpolate import PchipInterpolator

    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.5e-6, 2e-6, 40))
    values = {"zz": rng.normal(size=t.size) * 1e-3, "xz": rng.normal(size=t.size) * 1e7}
    path = LoadingPath(t, {"zz": ("strain", values["zz"]), "xz": ("stress", values["xz"])},
                       smooth=smooth)
    for s in rng.uniform(t[0], t[-1], 200):
        g, g_dot = path.target(s)
        for comp, v in values.items():
            k = COMPONENTS.index(comp)
            if smooth:
                f = PchipInterpolator(t, v)
                want, slope = f(s), f.derivative()(s)
            else:
                i = np.searchsorted(t, s, side="right") - 1
                want, slope = np.interp(s, t, v), (v[i + 1] - v[i]) / (t[i + 1] - t[i])
            assert g[k] == pytest.approx(want, rel=1e-12, abs=1e-12 * np.abs(v).max())
            assert g_dot[k] == pytest.approx(slope, rel=1e-9, abs=1e-9 * np.abs(v).max() / 1e-6)
        assert np.all(g[[0, 1, 3, 5]] == 0.0) and np.all(g_dot[[0, 1, 3, 5]] == 0.0)


def test_path_batch_rows_are_the_paths_targets_bit_for_bit():
    """PathBatch: one Horner evaluation per grid, row i equal to paths[i].target exactly; two
    smooth paths on one grid, one on another grid and a linear one make three groups."""
    rng = np.random.default_rng(5)
    t = np.cumsum(rng.uniform(0.5e-6, 2e-6, 30))
    t2 = np.cumsum(rng.uniform(0.5e-6, 2e-6, 30))
    paths = [LoadingPath(t, {"zz": ("strain", rng.normal(size=t.size) * 1e-3),
                             "xx": ("stress", rng.normal(size=t.size) * 1e8)}, smooth=True),
             LoadingPath(t2, {"xz": ("traction", rng.normal(size=t.size) * 1e7)}, smooth=True),
             LoadingPath(t, {"zz": ("strain", rng.normal(size=t.size) * 1e-3)}, smooth=True),
             LoadingPath(t, {"yy": ("stress", rng.normal(size=t.size) * 1e8)})]
    batch = PathBatch(paths)
    assert batch.groups == 3
    one_grid = PathBatch([paths[0], paths[2]])  # the drop-weight case: one grid, one evaluation
    assert one_grid.groups == 1
    for s in rng.uniform(t[0], t[-1], 50):
        g, g_dot = one_grid.target(s)
        for i, path in enumerate((paths[0], paths[2])):
            want, want_dot = path.target(s)
            assert np.array_equal(g[i], want) and np.array_equal(g_dot[i], want_dot)
    for s in np.append(rng.uniform(min(t[0], t2[0]), max(t[-1], t2[-1]), 100), [t[0], t[5]]):
        g, g_dot = batch.target(s)
        for i, path in enumerate(paths):
            want, want_dot = path.target(s)
            assert np.array_equal(g[i], want) and np.array_equal(g_dot[i], want_dot)


def test_a_step_that_ends_on_a_node_takes_the_rate_before_it():
    """Linear path: at a node the rate is the next interval's, but with the span's ``stop`` at
    that node it is the previous interval's (the step ending there belongs to it)."""
    path = LoadingPath(np.array([0.0, 1e-5, 2e-5]), {"zz": ("strain", np.array([0.0, -0.01,
                                                                                 -0.005]))})
    batch = PathBatch([path])
    k = COMPONENTS.index("zz")
    assert batch.target(1e-5)[1][0, k] == pytest.approx(500.0)
    assert batch.target(1e-5, stop=1e-5)[1][0, k] == pytest.approx(-1000.0)
    assert batch.target(0.5e-5, stop=1e-5)[1][0, k] == pytest.approx(-1000.0)
    assert batch.target(1e-5, stop=1e-5)[0][0, k] == pytest.approx(-0.01, rel=1e-14)


@pytest.mark.parametrize("n_out", [41, 40])
def test_imposed_strain_follows_a_linear_path_through_its_nodes(params, n_out):
    """Three linear segments (the rate jumps at 10 and 20 us): each span between nodes is
    integrated from a fresh start, its last step with its own rate, so the imposed strain holds
    to round-off at every output, on the nodes (41 outputs) or between them (40)."""
    t = np.array([0.0, 1e-5, 2e-5, 3e-5])
    eps = np.array([0.0, -0.01, -0.005, -0.02])
    h = run_point(params, LoadingPath(t, {"zz": ("strain", eps)}), n_out=n_out).history
    want = np.interp(h["time [s]"], t, eps)
    assert np.abs(h["strain_zz [-]"] - want).max() < 1e-12


def test_rate_seen_tolerance_follows_the_loading_strain_rate(params):
    """The lagged rate's absolute tolerance is rtol x max(1 1/s, the path's peak imposed strain
    rate); every other slot's is the same for any loading."""
    from pbxmat.material.model import MaterialModel
    from pbxmat.point.loading import ready_made

    model = MaterialModel(params)
    path = ready_made("uniaxial-strain", 3e3, 0.03)
    assert path.strain_rate_scale() == pytest.approx(3e3)
    base = model.absolute_tolerance(scale=100.0)
    fast = model.absolute_tolerance(scale=100.0, strain_rate=path.strain_rate_scale())
    slot = model.layout["rate_seen"]
    assert fast[slot] == pytest.approx(1e-4 * 3e3) and base[slot] == pytest.approx(1e-4)
    others = np.ones(base.size, dtype=bool)
    others[slot] = False
    assert np.array_equal(fast[others], base[others])
    assert np.array_equal(model.absolute_tolerance(strain_rate=0.5), model.absolute_tolerance())


def test_the_control_convergence_test_accepts_an_exactly_satisfied_system():
    """A zero residual converges whatever the state: also where the deviatoric stiffness
    A = 2 G_eff has turned negative (a trial state beyond the model's range, c < -a_cr, which
    CVODE may ask for), where a scale built on A itself turned negative and refused it
    ("did not converge (residual 0, relative 0)"); a residual above the tolerance does not."""
    from pbxmat.point.control import CONTROL_RTOL, _converged

    a = np.array([1.0, 1.0, 0.0, 1.0, 1.0, 1.0])
    b = 1.0 - a
    D = np.array([1.0, 1.0, -1e-3, 0.0, 0.0, 0.0])
    stress_rate = np.array([0.0, 0.0, -2.0e6, 0.0, 0.0, 0.0])
    g_dot = np.where(a == 0.0, -1e-3, 0.0)
    scale = np.empty(6)
    for A in (1.1e10, -1.3e6):
        assert _converged(np.zeros(6), a, b, D, stress_rate, g_dot, A, CONTROL_RTOL, scale)
        assert np.all(scale > 0.0)
        res = np.zeros(6)
        res[0] = 10.0 * CONTROL_RTOL * scale[0]
        assert not _converged(res, a, b, D, stress_rate, g_dot, A, CONTROL_RTOL, scale)


def test_the_lagged_rate_row_of_the_jacobian_holds_at_a_quasi_static_flowing_state(params):
    """At 1e-3 1/s an increment of the density or of a stress moves the strain rate D by more
    than D itself (the imposed stress's Baumgarte relaxation), so a forward quotient of
    |D'| was wrong there (the wrong sign in the density column; 8 where the shear-stress columns
    are 0).  The row of rate_seen, by the chain rule through the strain rows, against central
    differences of increments small enough for |D'| to be linear (1e-4 of each tolerance)."""
    from pbxmat.material.model import MaterialModel
    from pbxmat.point.integrators import _BatchRHS, integrate
    from pbxmat.point.loading import ready_made

    model = MaterialModel(params)
    path = ready_made("uniaxial-tension", 1e-3, 0.03)
    t = np.linspace(0.0, 10.0, 11)
    y = integrate(model, [path], t).y[0, -1].copy()
    assert model.state_terms(y[None, :])["eps_p_dot"][0] > 1e-4  # flowing
    rhs = _BatchRHS(model, [path], np.zeros(1, dtype=bool), 1e-6,
                    typical=model.absolute_tolerance(scale=1e6), f_c_slack=1e-10)
    f0 = np.empty_like(y)
    rhs(t[-1], y, f0)
    J = np.empty((y.size, y.size))
    rhs.jacobian(t[-1], y, f0, J)
    row = model.layout["rate_seen"].start
    atol = model.absolute_tolerance(strain_rate=path.strain_rate_scale())
    ref = np.empty(y.size)
    f1, f2 = np.empty_like(y), np.empty_like(y)
    for j in range(y.size):
        h = 1e-4 * atol[j]
        for sign, f in ((1.0, f1), (-1.0, f2)):
            yy = y.copy()
            yy[j] += sign * h
            rhs(t[-1], yy, f)
        ref[j] = (f1[row] - f2[row]) / (2.0 * h)
    weight = np.abs(ref * atol)  # each column's effect at its own tolerance
    assert np.max(np.abs(J[row] - ref) * atol) < 1e-2 * weight.max()
