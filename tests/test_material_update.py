"""The explicit material update of n points at given strain rates (pbxmat.material.update), the
layer a drop-weight model calls per element: against Hooke's law for the elastic material and
against the point driver's CVODE integration for the PBX model."""

import numpy as np
import pytest

from pbxmat.errors import SolverError
from pbxmat.kernel_status import NON_FINITE
from pbxmat.material.elastic import ElasticTablet
from pbxmat.material.model import MaterialModel
from pbxmat.material.state import STATE_LAYOUT, STATE_SIZE
from pbxmat.material.tensors import COMPONENTS
from pbxmat.material.update import (
    MACRO_OPEN,
    UPDATES,
    advance_points,
    make_material,
    new_points,
    raise_update_failure,
    start_points,
)
from pbxmat.parameters import load_parameters
from pbxmat.point.driver import run_point
from pbxmat.point.loading import LoadingPath

#: an axisymmetric element's strain rate: hoop and radial expansion, axial compression and rz
#: shear (xx = rr, yy = tt, xz = rz) [1/s]
D_RZ = np.array([200.0, 150.0, -1000.0, 0.0, 1500.0, 0.0])
DISSIPATION_COLUMNS = ("viscous_dissipation [J/m^3]", "plastic_work [J/m^3]",
                       "crack_dissipation [J/m^3]")


@pytest.fixture(scope="module")
def params():
    return load_parameters()


def _run(m, y0, D, dt, steps, every):
    """advance_points for ``steps`` steps at the constant strain rates D (n, 6); returns the
    points, the summed work (n,) and dissipation (n, 3), and the stress after every step
    (steps, n, 6)."""
    pts = new_points(y0)
    start_points(m, pts)
    work, diss = np.zeros(D.shape[0]), np.zeros((D.shape[0], 3))
    total, dissipated = np.zeros(D.shape[0]), np.zeros((D.shape[0], 3))
    sigma = np.empty((steps,) + D.shape)
    for k in range(steps):
        advance_points(m, pts, D, dt, k * dt, every, work, diss)
        assert pts.err[0] == 0
        total += work
        dissipated += diss
        sigma[k] = pts.sigma
    return pts, total, dissipated, sigma


@pytest.mark.parametrize("every", [1, 4])
def test_elastic_points_follow_hookes_law_and_their_work_is_the_stored_energy(params, every):
    """Elastic material, three points with full 6-component strain rates (shears included):
    after 200 steps the stress is C : eps with eps = D t, and the summed work density is the
    stored energy eps : C : eps / 2 (the trapezoidal work is exact on a linear path; shear
    components count twice in Voigt form), in both update modes."""
    elastic = ElasticTablet(params)
    m = make_material(params, elastic)
    rng = np.random.default_rng(7)
    D = rng.normal(scale=1e3, size=(3, 6))
    dt, steps = 2e-8, 200
    pts, work, _, _ = _run(m, np.zeros((3, STATE_SIZE)), D, dt, steps, every)
    eps = D * (dt * steps)
    np.testing.assert_allclose(pts.eps, eps, rtol=1e-12)
    sigma = eps @ elastic.C.T
    np.testing.assert_allclose(pts.sigma, sigma, rtol=1e-10, atol=1e-10 * np.abs(sigma).max())
    weights = np.array([1, 1, 1, 2, 2, 2.0])
    np.testing.assert_allclose(work, 0.5 * (sigma * eps * weights).sum(axis=1), rtol=1e-10)


def test_pbx_points_at_a_given_strain_rate_agree_with_the_point_driver():
    """The PBX model along a fully strain-controlled path with the rates of an axisymmetric
    element (D_RZ for 40 us: 4 % axial and 6 % rz shear strain) and a matrix of sigma0 50 MPa,
    so that the matrix flows (plastic strain 0.018) and the crack grows (60 um to 1.55 mm): the
    update's stress (5 ns steps) agrees with the point driver's CVODE integration (rtol 1e-6)
    to 1e-3 of the peak stress, every step and every fourth (multirate; measured 2.7e-5 and
    1.1e-4), and the dissipated energies (viscous, plastic, crack) to 5e-3 (measured below
    1e-3)."""
    params = load_parameters(overrides={"plasticity.sigma0": 50e6})
    duration = 40e-6
    t = np.array([0.0, duration])
    path = LoadingPath(t, {c: ("strain", np.array([0.0, D_RZ[k] * duration]))
                           for k, c in enumerate(COMPONENTS)})
    ref = run_point(params, path, n_out=41).history
    expected = ref[[f"stress_{c} [Pa]" for c in COMPONENTS]].to_numpy()[1:]
    assert ref["plastic_strain [-]"].iloc[-1] > 0.01 and ref["crack_radius [m]"].iloc[-1] > 1e-3
    m = make_material(params)
    y0 = MaterialModel(params).initial_state(1)
    dt = 5e-9
    steps = int(round(duration / dt))
    out = np.arange(1, 41) * (steps // 40) - 1
    for every in (1, 4):
        pts, _, diss, sigma = _run(m, y0, D_RZ[None, :], dt, steps, every)
        assert np.abs(sigma[out, 0] - expected).max() < 1e-3 * np.abs(expected).max()
        for q, name in enumerate(DISSIPATION_COLUMNS):
            assert diss[0, q] == pytest.approx(ref[name].iloc[-1], rel=5e-3)
        assert pts.count[UPDATES] <= steps // every + 1


def test_a_non_finite_state_stops_the_update_with_its_point_and_time(params):
    """A point whose state turns non-finite stops the update with NON_FINITE, its index and the
    time; raise_update_failure names the point."""
    m = make_material(params)
    pts = new_points(MaterialModel(params).initial_state(4))
    start_points(m, pts)
    pts.y[2, STATE_LAYOUT.start("rho")] = np.nan
    work, diss = np.zeros(4), np.zeros((4, 3))
    D = np.tile(D_RZ, (4, 1))
    for k in range(10):
        advance_points(m, pts, D, 1e-8, k * 1e-8, 1, work, diss)
        if pts.err[0]:
            break
    assert pts.err[0] == NON_FINITE and pts.err[1] == 2 and pts.count[MACRO_OPEN] == 0
    with pytest.raises(SolverError, match="non-finite") as info:
        raise_update_failure(pts.err, "element")
    assert info.value.point == "element 2" and info.value.time_s == pytest.approx(pts.err[2])
