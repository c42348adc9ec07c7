"""The r-z drop-weight model (docs/model.md section 9.1): element, contacts and the apparatus
against closed forms and against the column."""

import math

import numpy as np
import pytest

from pbxmat.dropweight.apparatus import Apparatus
from pbxmat.dropweight.column import simulate_column
from pbxmat.dropweight.rz.element import steel_forces, step_limit_factor
from pbxmat.dropweight.rz.mesh import (
    SLEEVE,
    TABLET,
    build_mesh,
    element_set,
    side_areas,
    structured_block,
)
from pbxmat.dropweight.rz.model import simulate_rz
from pbxmat.errors import InputError
from pbxmat.material.elastic import ElasticTablet
from pbxmat.parameters import load_parameters, shipped_file

V = 4.5


@pytest.fixture(scope="module")
def params():
    return load_parameters()


def _lame(E, nu):
    return E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))


def _stiffness(els, n_nodes, lam, mu, kappa=1.0):
    """The assembled stiffness (2 n, 2 n) of linear-elastic elements [N/m], column by column
    from the element forces (exact: they are linear in u)."""
    K = np.zeros((2 * n_nodes, 2 * n_nodes))
    u = np.zeros((n_nodes, 2))
    f = np.zeros((n_nodes, 2))
    for j in range(2 * n_nodes):
        u[:] = 0.0
        u.flat[j] = 1.0
        f[:] = 0.0
        steel_forces(els.conn, els.dr, els.dz, els.rc, els.vol, els.hg, els.body, lam, mu,
                     kappa, u, f, np.zeros(4))
        K[:, j] = -f.ravel()
    return K


def test_patch_test_on_a_graded_mesh():
    """Boundary nodes on the linear field u_r = a r, u_z = b z (uniform eps_rr = eps_tt = a,
    eps_zz = b: the uniform stress states that are in axisymmetric equilibrium; a uniform
    sigma_rz is not, d sigma_rz/dr + sigma_rz/r != 0): the free interior nodes of a graded
    mesh take it exactly, whatever the hourglass coefficient (docs/model.md, "The r-z
    model")."""
    X = []
    r = np.array([0.0, 0.4, 1.3, 1.8, 3.0, 3.5]) * 1e-3
    z = np.array([0.0, 0.7, 1.0, 2.2, 2.6]) * 1e-3
    b = structured_block(0, r, z, X, 0, 0)
    X = np.concatenate(X)
    els = element_set([b], X)
    lam, mu = _lame(14.6e9, 0.3)
    exact = np.column_stack([1e-3 * X[:, 0], -2e-3 * X[:, 1]])
    boundary = np.zeros(b.nodes.shape, bool)
    boundary[[0, -1], :] = boundary[:, [0, -1]] = True
    for kappa in (0.0, 1.0):
        K = _stiffness(els, X.shape[0], lam, mu, kappa)
        known = np.zeros((X.shape[0], 2), bool)
        known[b.nodes[boundary]] = True
        known[X[:, 0] == 0.0, 0] = True  # the axis
        k, free = known.ravel(), ~known.ravel()
        u = exact.ravel().copy()
        u[free] = np.linalg.solve(K[np.ix_(free, free)], -K[np.ix_(free, k)] @ u[k])
        assert np.max(np.abs(u - exact.ravel())) < 1e-12 * np.abs(exact).max()


def test_lame_thick_cylinder(params):
    """The elastic sleeve ring under internal pressure p, plane strain, against Lame's solution
    (A = p a^2/(b^2 - a^2), B = p a^2 b^2/(b^2 - a^2)): the nodal u_r = (1 + nu)/E
    [(1 - 2 nu) A r + B / r] comes out exact (the one-point radial element is nodally exact
    for this equation), the hoop stress A + B / r^2 at the element centroids converges at
    second order with the element size."""
    app = Apparatus.from_params(params)
    lam, mu = _lame(app.E_st, app.nu_st)
    errors = []
    for h in (1e-3, 0.5e-3):
        mesh = build_mesh(app, h, 0.0, rigid_pillars=True)
        sl = mesh.blocks[SLEEVE]
        keep = mesh.steel.body == SLEEVE
        els = mesh.steel._replace(**{f: getattr(mesh.steel, f)[keep]
                                     for f in mesh.steel._fields})
        n = mesh.n_nodes
        K = _stiffness(els, n, lam, mu)
        p = 1e8
        f = np.zeros((n, 2))
        f[sl.nodes[:, 0], 0] = p * side_areas(sl.r[0], sl.z)
        free = np.zeros((n, 2), bool)
        free[sl.nodes.ravel(), 0] = True  # radial dofs of the ring; u_z = 0: plane strain
        fr = free.ravel()
        u = np.zeros(2 * n)
        u[fr] = np.linalg.solve(K[np.ix_(fr, fr)], f.ravel()[fr])
        a, b_ = sl.r[0], sl.r[-1]
        A, B = p * a**2 / (b_**2 - a**2), p * a**2 * b_**2 / (b_**2 - a**2)
        r = sl.r
        u_mid = u.reshape(n, 2)[sl.nodes[sl.nodes.shape[0] // 2], 0]
        lame = (1 + app.nu_st) / app.E_st * ((1 - 2 * app.nu_st) * A * r + B / r)
        assert np.abs(u_mid - lame).max() < 1e-9 * lame.max()
        rc = 0.5 * (r[1:] + r[:-1])
        e_rr, e_tt = np.diff(u_mid) / np.diff(r), 0.5 * (u_mid[1:] + u_mid[:-1]) / rc
        hoop = lam * (e_rr + e_tt) + 2 * mu * e_tt
        errors.append(np.abs(hoop - (A + B / rc**2)).max() / (A + B / a**2))
    assert errors[1] < 2e-3
    assert errors[0] / errors[1] == pytest.approx(4.0, rel=0.1)


def test_step_limit_bounds_the_highest_frequency(params):
    """The stable step factor (element.step_limit_factor) against the largest eigenfrequency
    of the assembled tablet mesh with its lumped masses: omega_max dt <= 2 at cfl 1, and the
    estimate is not more than a factor 2 conservative."""
    app = Apparatus.from_params(params)
    mesh = build_mesh(app, 1e-3, 0.0, rigid_pillars=True, rigid_sleeve=True)
    lam, mu = _lame(14.6e9, 0.3)
    rho = 1860.0
    K = _stiffness(mesh.tablet, mesh.n_nodes, lam, mu)
    m = np.repeat(mesh.masses(rho, 7850.0), 2)
    free = np.ones(m.size, bool)
    free[0::2][mesh.X[:, 0] == 0.0] = False
    Kf = K[np.ix_(free, free)] / np.sqrt(np.outer(m[free], m[free]))
    omega = math.sqrt(np.linalg.eigvalsh(Kf).max())
    c = math.sqrt((lam + 2 * mu) / rho)
    dt = step_limit_factor(mesh.tablet.dr, mesh.tablet.dz, mesh.tablet.rc).min() / c
    assert 1.0 < omega * dt <= 2.0


def _uniaxial_column(E_c, rho, A, H, n, M, v0, dt, steps):
    """The 1D lumped-mass column in uniaxial strain (modulus E_c) under the hammer, on the base,
    by the same velocity Verlet, while the hammer stays on it: sigma_zz (steps + 1, n)."""
    h = H / n
    m = np.full(n + 1, rho * A * h)
    m[[0, -1]] *= 0.5
    m[0] += M  # the hammer merged with the top node (momentum conserved)
    w = np.zeros(n + 1)
    v = np.zeros(n + 1)
    v[0] = M * v0 / m[0]

    def accel(w):
        s = E_c * np.diff(w) / h
        f = np.zeros(n + 1)
        f[:-1] += s * A
        f[1:] -= s * A
        a = f / m
        a[-1] = 0.0  # on the base
        return a, s

    a, s = accel(w)
    out = [s]
    for _ in range(steps):
        v += 0.5 * dt * a
        w += dt * v
        a, s = accel(w)
        v += 0.5 * dt * a
        out.append(s)
    return np.array(out)


def test_uniaxial_strain_reproduces_the_column(monkeypatch):
    """Frictionless, rigid pillars and sleeve, elastic tablet: every element column is the 1D
    column in uniaxial strain while the hammer is on it (after it leaves, the free tablet's
    side releases first in 2D): to round-off against the 1D lumped-mass column at the same
    time step, and to the column's own sleeve compliance against ``simulate_column`` with a
    sleeve of 1e14 Pa/m (about the stiffest its control matrices take; its confined modulus is
    0.7 % below the rigid-sleeve lambda + 2 G, which moves the contact time by 0.36 % and the
    ringing's phase by up to 4.5 % of the peak stress)."""
    # uniaxial strain from the start needs a sleeve without clearance (v3: 0; v4: 13.9 um)
    p = load_parameters(shipped_file("pbx_hmx95_v3.toml"),
                        overrides={"friction.mu_wall": 0.0, "friction.mu_face": 0.0})
    h = 0.5e-3
    t = ElasticTablet(p)
    rz = simulate_rz(p, V, t, element_size=h, duration=300e-6, rigid_pillars=True,
                     rigid_sleeve=True, sample_interval=0.1e-6)
    app = Apparatus.from_params(p)
    c = math.sqrt((t.lam + 2 * t.G) / t.rho0)
    dt = 0.8 * h / (math.sqrt(3.0) * c)  # the axis element's limit h / sqrt(3) / c at cfl 0.8
    loaded = rz.time < rz.contact_time
    steps = np.rint(rz.time[loaded] / dt).astype(int)
    assert np.allclose(steps * dt, rz.time[loaded], rtol=1e-9, atol=0.0)
    ref = _uniaxial_column(t.lam + 2 * t.G, t.rho0, app.area, app.H_tab, 10, app.M_hammer, V,
                           dt, steps[-1])[steps]
    scale = np.abs(ref).max()
    for ir in range(rz.rc.size):
        assert np.abs(rz.sigma[loaded, :, ir, 2] - ref).max() < 1e-9 * scale
    assert np.abs(rz.eps[loaded][..., 0]).max() < 1e-12
    monkeypatch.setattr(Apparatus, "k_sleeve", property(lambda self: 1e14))
    col = simulate_column(p, V, t, cells=10, duration=300e-6, rigid_pillars=True,
                          cfl=0.8 / math.sqrt(3), sample_interval=0.1e-6)
    assert np.allclose(rz.time, col.time, rtol=1e-12, atol=0.0)
    err = np.abs(rz.sigma[loaded, :, 0, 2] - col.cells["sigma_zz"][loaded]).max() / scale
    force = col.hammer["force"]
    err_f = np.abs(rz.hammer["force"] - force)[loaded].max() / force.max()
    assert err < 0.06 and err_f < 0.06  # 4.5 %: the ringing's phase drifts with the modulus
    assert rz.contact_time == pytest.approx(col.contact_time, rel=0.005)  # 0.36 % measured


def test_elastic_arrival_times(params):
    """First stress wave (half of the transmitted plane step 2 Z_t / (Z_st + Z_t) Z_st v,
    Z = rho c_L) at A, C and G after the pillar's and the tablet's dilatational transit
    times: within a quarter of a microsecond (the wave front spreads over a few elements)."""
    app = Apparatus.from_params(params)
    t = ElasticTablet(params)
    rz = simulate_rz(params, V, t, element_size=0.25e-3, duration=4e-6, sample_interval=0.02e-6)
    lam, mu = _lame(app.E_st, app.nu_st)
    c_st = math.sqrt((lam + 2 * mu) / app.rho_st)
    c_t = math.sqrt((t.lam + 2 * t.G) / t.rho0)
    Z_st, Z_t = app.rho_st * c_st, t.rho0 * c_t
    step = 2 * Z_t / (Z_st + Z_t) * Z_st * V
    for iz, ir in ((0, 0), (-1, 0), (-1, -1)):  # A, C, G
        sz = rz.sigma[:, iz, ir, 2]
        arrival = rz.time[np.flatnonzero(sz < -0.5 * step)[0]]
        expected = app.H_pillar / c_st + rz.zc[iz] / c_t
        assert arrival == pytest.approx(expected, abs=0.25e-6)


def test_ledger_closes(params):
    """The energy ledger (RZ_LEDGER_TERMS, face friction in the sum) closes within 1 % of EK
    over 300 us with the elastic tablet, steel pillars, the elastic sleeve and friction, and
    with the PBX model; the friction does work."""
    el = simulate_rz(params, V, ElasticTablet(params), element_size=0.5e-3, duration=300e-6)
    assert np.abs(el.energy["residual"]).max() < 1e-3 * el.EK
    assert el.energy["W_friction_wall"][-1] > 0.01 * el.EK
    assert el.contact_time is not None and el.hammer["velocity"][-1] < 0  # rebound
    pbx = simulate_rz(params, V, element_size=1e-3, duration=150e-6)
    assert np.abs(pbx.energy["residual"]).max() < 1e-2 * pbx.EK
    assert pbx.energy["W_p"][-1] > 0.0 and pbx.energy["E_el_tablet"].min() > -0.01 * pbx.EK


def test_bad_settings_are_one_line_errors(params):
    with pytest.raises(InputError, match="element_size"):
        simulate_rz(params, V, element_size=3e-3)
    with pytest.raises(InputError, match="kappa"):
        simulate_rz(params, V, kappa=-1.0)
    with pytest.raises(InputError, match="velocity"):
        simulate_rz(params, -1.0)


def test_tablet_block_is_the_first(params):
    """The tablet's elements are numbered row by row from the top face (iz, ir)."""
    mesh = build_mesh(Apparatus.from_params(params), 1e-3, 0.0)
    assert np.array_equal(mesh.blocks[TABLET].elements.ravel(), np.arange(50))
    assert mesh.tablet.zc[12] == pytest.approx(1.5e-3) and mesh.tablet.rc[12] == pytest.approx(
        2.5e-3)


@pytest.mark.slow
def test_peak_pressure_at_C_converges(params):
    """PBX model, 4.5 m/s, 300 us: the peak pressure at C changes by less than 1 % per halving
    of the element size over 1.0, 0.5, 0.25 mm (it rises by about 0.6 % each time: the point
    sits at the bottom element's centroid, h/2 above the face, and the pressure grows towards
    the face; docs/rz.md "Cost and convergence")."""
    from pbxmat.dropweight.points import POINTS

    peaks = []
    for h in (1e-3, 0.5e-3, 0.25e-3):
        r = simulate_rz(params, V, element_size=h, duration=300e-6, sample_interval=1e-6)
        peaks.append(r.point_history("C", POINTS["C"], params).pressure.max())
    assert abs(peaks[1] / peaks[0] - 1) < 0.01 and abs(peaks[2] / peaks[1] - 1) < 0.01


def test_a_failure_names_time_element_and_variable(params):
    """The loop's error codes become one SolverError line with the time, the element (and its
    position) and the variable."""
    from pbxmat.dropweight.rz.model import _raise_failure
    from pbxmat.dropweight.rz.solver import ERR, ERR_TIME, ERR_WHERE, new_state
    from pbxmat.errors import SolverError
    from pbxmat.kernel_status import FRICTION_FAILED, NON_FINITE, TOO_STIFF

    mesh = build_mesh(Apparatus.from_params(params), 1e-3, 0.0)
    st = new_state(mesh.n_nodes, 50, 6, 22, 2)
    for code, words in ((NON_FINITE, ("element 12", "r = 2.5 mm", "z = 1.5 mm", "stress")),
                        (TOO_STIFF, ("element 12", "stiffness_rate", "subcycles")),
                        (FRICTION_FAILED, ("friction", "node velocity"))):
        st.clock[ERR], st.clock[ERR_TIME], st.clock[ERR_WHERE] = code, 4.2e-5, 12
        with pytest.raises(SolverError) as info:
            _raise_failure(st, mesh)
        message = str(info.value)
        assert "4.2e-05 s" in message and "\n" not in message
        assert all(w in message for w in words), message
