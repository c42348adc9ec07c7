"""Void-collapse hot spot (docs/model.md section 7.2): balance, compaction work, freeze,
refinement."""

import math

import numpy as np
import pytest

from pbxmat.hotspot import HotspotProperties, solve_void_hotspot
from pbxmat.hotspot.conduction import HeatSystem
from pbxmat.hotspot.forcing import PiecewiseForcing
from pbxmat.hotspot.sphere import void_mesh, void_source
from pbxmat.parameters import load_parameters


@pytest.fixture(scope="module")
def props():
    return HotspotProperties.from_parameters(load_parameters())


def collapse(props, tau=2e-6, t_end=20e-6, n=201, yield_Pa=400e6):
    t = np.linspace(0.0, t_end, n)
    f_min = 1e-3 * props.f0
    f = np.maximum(props.f0 * np.exp(-t / tau), f_min)
    fdot = np.where(f > f_min, -f / tau, 0.0)
    return t, f, fdot, np.full_like(t, yield_Pa)


def test_plastic_work_equals_gurson_compaction_work(props):
    """Shell integral of W(r) = (2/3) Y ln(1/f) |f_dot| / (1 - f) per unit cell volume."""
    mesh = void_mesh(props, props.f0)
    f, fdot, Y = 0.002, -300.0, 3e8
    forcing = PiecewiseForcing(np.array([0.0, 1.0]), {"f": [f, f], "fd": [fdot, fdot],
                                                     "Y": [Y, Y], "tb": [0.0, 0.0]},
                              signed=("fd",))
    full = props.with_values(chi=1.0)
    power, r_in3 = HeatSystem(full, mesh, void_source(full, mesh, forcing, 1e-6)).power(0.5)
    work = power  # no bulk heating: W(r) less its uniform compaction-work subtraction
    x_b = mesh.faces[-1]
    cell = 4.0 / 3.0 * math.pi * x_b / (1.0 - f)
    gurson = 2.0 / 3.0 * Y * math.log(1.0 / f) * abs(fdot) / (1.0 - f) * cell
    rf = mesh.face_radii(r_in3)
    a = x_b * abs(fdot) / (3.0 * (1.0 - f) ** 2)
    w_total = np.sum(8.0 * math.pi * Y * a * np.log(rf[1:] / rf[:-1]))
    assert w_total == pytest.approx(gurson, rel=1e-12)
    assert abs(work.sum()) < 1e-9 * gurson   # subtraction removes exactly the placed work
    assert work[0] > 0.0 > work[-1]          # heat moved toward the void
    assert r_in3 == pytest.approx(f * x_b / (1.0 - f))


def test_void_heats_balance_holds_and_freezes(props):
    inert = props.with_values(Z=0.0)
    t, f, fdot, Y = collapse(inert)
    tb = np.full_like(t, 1e5)
    res = solve_void_hotspot(inert, t, f, fdot, Y, tb)
    assert res.T_void.max() > res.T_far.max() + 5.0
    bulk = inert.rho * inert.c_v * void_mesh(inert, inert.f0).volumes.sum() * 1e5 * t
    np.testing.assert_allclose(res.heat_in, bulk, rtol=1e-6, atol=1e-12 * bulk[-1])
    assert np.max(np.abs(res.heat_stored - res.heat_in)) < 1e-8 * res.heat_stored[-1]
    # frozen at f_min: the void radius stops moving
    frozen = f <= 1e-3 * inert.f0
    assert np.ptp(res.r_in3[frozen]) == 0.0
    assert res.r_in3[0] == pytest.approx(inert.f0 * inert.b0**3)


def test_void_temperature_converges_with_mesh(props):
    inert = props.with_values(Z=0.0)
    t, f, fdot, Y = collapse(inert)
    tb = np.zeros_like(t)
    peaks = [solve_void_hotspot(inert, t, f, fdot, Y, tb, n_nodes=n, rtol=1e-7).T_void.max()
             for n in (20, 40, 80)]
    rise = peaks[2] - inert.T0
    assert abs(peaks[1] - peaks[2]) < 0.5 * abs(peaks[0] - peaks[2]) + 1e-3 * rise
    assert abs(peaks[1] - peaks[2]) < 0.02 * rise


def test_void_rhs_call_ceiling(props):
    t, f, fdot, Y = collapse(props)
    res = solve_void_hotspot(props, t, f, fdot, Y, np.zeros_like(t))
    assert res.nfev < 400 and res.njev < 15


def test_inner_radius_cubed_is_the_source_power_s(props):
    """The vectorised inner radius cubed equals, bit for bit, the one the compiled source
    returns at each time: inside the grid, on its points, before and after it, and where the
    porosity sits at its floor."""
    t, f, fdot, Y = collapse(props, n=41)
    f_min = 1e-3 * props.f0
    forcing = PiecewiseForcing(t, {"f": f, "fd": fdot, "Y": Y, "tb": np.zeros_like(t)},
                               signed=("fd", "tb"))
    mesh = void_mesh(props, props.f0)
    system = HeatSystem(props, mesh, void_source(props, mesh, forcing, f_min))
    times = np.concatenate([[-1e-6, 0.0], np.linspace(0.0, t[-1], 397)[1:-1], t[1:], [1.0]])
    expected = np.array([system.power(float(s))[1] for s in times])
    assert np.array_equal(system.inner_radius_cubed(times), expected)
    assert expected[-1] == pytest.approx(f_min * mesh.faces[-1] / (1.0 - f_min), rel=1e-12)


def test_a_point_whose_porosity_undershoots_zero_by_its_tolerance_gets_its_void_hot_spot():
    """The point driver lets f_c undershoot 0 by its absolute tolerance (range_violation); the
    point's void hot spot takes that f_c at 0 rather than refusing the forcing (a scattered
    campaign tablet at 7 m/s stopped with 'allowed porosity >= 0' before)."""
    import pandas as pd

    from pbxmat.point.hotspots import solve_point_hotspots

    params = load_parameters()
    props = HotspotProperties.from_parameters(params)
    t, f, fdot, Y = collapse(props, n=101)
    zeros = np.zeros_like(t)
    history = pd.DataFrame({"time [s]": t, "T_mech [K]": props.T0 + zeros,
                            "face_heat [J/m^2]": zeros, "face_shear [Pa]": zeros,
                            "porosity_rate [1/s]": fdot, "matrix_strength [Pa]": Y})
    undershoot = np.where(t > 15e-6, -6e-9, f)  # the f_c of the campaign's tablet after collapse
    clipped = solve_point_hotspots(params, history.assign(**{"porosity [-]": np.maximum(
        undershoot, 0.0)})).results["void"]
    given = solve_point_hotspots(params, history.assign(**{"porosity [-]": undershoot}))
    np.testing.assert_array_equal(given.results["void"].T_void, clipped.T_void)
    assert given.results["void"].T_void.max() > props.T0 + 1.0
