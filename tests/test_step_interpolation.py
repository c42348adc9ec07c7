"""The outputs read off the internal steps (pbxmat.step_interpolation; docs/model.md section
7.1, Choice 3): exactness, order, and that the outputs neither shape the steps nor lose the
integration's accuracy."""

import numpy as np
import pytest

from pbxmat.hotspot import HotspotProperties, solve_crack_hotspot
from pbxmat.material.model import MaterialModel
from pbxmat.parameters import load_parameters
from pbxmat.point.integrators import integrate
from pbxmat.point.loading import ready_made
from pbxmat.step_interpolation import between_steps


@pytest.fixture(scope="module")
def params():
    return load_parameters()


def test_cubics_are_exact_and_constants_stay_constant():
    t_steps = np.sort(np.random.default_rng(1).uniform(0.0, 1.0, 12))
    t = np.linspace(t_steps[0], t_steps[-1], 57)
    cubic = lambda x: 1.0 + 2.0 * x - x**2 + 0.5 * x**3  # noqa: E731
    y = np.stack([cubic(t_steps), np.full_like(t_steps, 300.0)], axis=1)
    got = between_steps(t_steps, y, t)
    np.testing.assert_allclose(got[:, 0], cubic(t), rtol=0.0, atol=1e-13)
    assert np.all(got[:, 1] == 300.0)
    assert np.all(between_steps(t_steps, y, t_steps) == y)


def test_fourth_order_in_the_step():
    t = np.linspace(0.0, 1.0, 333)
    errors = [np.abs(between_steps(s, np.sin(3.0 * s)[:, None], t)[:, 0] - np.sin(3.0 * t)).max()
              for s in (np.linspace(0.0, 1.0, n) for n in (20, 40, 80))]
    assert errors[0] / errors[1] > 12.0 and errors[1] / errors[2] > 12.0


def ramp(t_end=300e-6, n=301):
    t = np.linspace(0.0, t_end, n)
    shear = np.full_like(t, 0.25 * 500e6)
    return t, shear, 0.5 * shear * 0.5 * np.minimum(t / 200e-6, 1.0), np.zeros_like(t)


def test_hotspot_outputs_do_not_shape_the_steps_and_keep_the_accuracy(params):
    props = HotspotProperties.from_parameters(params).with_values(Z=0.0)
    t, s, q, tb = ramp()
    t_fine = np.linspace(0.0, t[-1], 1201)
    coarse = solve_crack_hotspot(props, t, s, q, tb, t_out=t_fine[::40])
    fine = solve_crack_hotspot(props, t, s, q, tb, t_out=t_fine)
    assert coarse.T_peak == fine.T_peak and coarse.t_peak == fine.t_peak
    np.testing.assert_array_equal(coarse.T_crack, fine.T_crack[::40])
    # against a run 100 times tighter: the outputs between the steps are as accurate as the
    # steps (the face's absolute tolerance is 1e-3 K at rtol 1e-5); the largest error, at the
    # melt onset (T_m, smoothed over 0.5 K), is the integration's: CVODE's own interpolation
    # inside the steps was 0.13 K off there, the steps read off here 0.16 K
    tight = solve_crack_hotspot(props, t, s, q, tb, t_out=t_fine, rtol=1e-7, atol_T=1e-5)
    error = np.abs(fine.T_crack - tight.T_crack)
    assert fine.T_crack.max() > props.T_m + 100.0
    assert np.median(error) < 5e-3 and error.max() < 0.25
    assert abs(fine.T_peak - tight.T_peak) < 5e-3


def test_point_outputs_do_not_shape_the_steps_and_keep_the_accuracy(params):
    model = MaterialModel(params)
    paths = [ready_made("uniaxial-strain", 1e3, 0.03), ready_made("shear", 1e3, 0.03)]
    t_end = 30e-6
    t_fine = np.linspace(0.0, t_end, 31)
    coarse = integrate(model, paths, t_fine[::10], record_steps=True)
    fine = integrate(model, paths, t_fine, record_steps=True)
    np.testing.assert_array_equal(coarse.t_steps, fine.t_steps)
    np.testing.assert_array_equal(coarse.y, fine.y[:, ::10])
    assert fine.t_steps.size > 31  # outputs fall between the steps
    tight = integrate(model, paths, t_fine, rtol=1e-9)
    scale = np.abs(tight.y).max(axis=1, keepdims=True) + model.absolute_tolerance()
    assert np.max(np.abs(fine.y - tight.y) / scale) < 1e-4
