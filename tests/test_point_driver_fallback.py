"""Points integrated together, and one by one when the joint integration fails.

docs/dropweight.md, "Points integrated together": the points share one CVODE system; when that
shared step and Newton control fails, ``run_points`` integrates each point alone, and a point
that fails alone is the one the error names.
"""

from __future__ import annotations

import numpy as np
import pytest

import pbxmat.point.driver as driver
from pbxmat.errors import SolverError
from pbxmat.parameters import load_parameters
from pbxmat.point.loading import ready_made


@pytest.fixture(scope="module")
def params():
    return load_parameters()


@pytest.fixture(scope="module")
def paths():
    return {"A": ready_made("uniaxial-strain", 1.0e3, 0.01),
            "B": ready_made("uniaxial-stress", 1.0e3, 0.01)}


def _failing_when(predicate):
    """``integrate`` that raises a SolverError naming its points where ``predicate(names)``."""
    real = driver.integrate

    def integrate(model, paths, t_out, *, names, **options):
        if predicate(names):
            raise SolverError("convergence tests failed", time_s=1e-6, point=", ".join(names))
        return real(model, paths, t_out, names=names, **options)
    return integrate


def test_joint_integration_is_used_when_it_succeeds(params, paths):
    calls = []
    real = driver.integrate

    def counting(model, p, t_out, *, names, **options):
        calls.append(tuple(names))
        return real(model, p, t_out, names=names, **options)
    mp = pytest.MonkeyPatch()
    mp.setattr(driver, "integrate", counting)
    try:
        driver.run_points(params, paths, n_out=41)
    finally:
        mp.undo()
    assert calls == [("A", "B")]


def test_a_failed_joint_integration_falls_back_to_each_point_alone(params, paths, monkeypatch):
    t_out = np.linspace(0.0, 1.0e-5, 41)  # both tests last 1e-5 s
    alone = {name: driver.run_points(params, {name: path}, t_out=t_out)[name]
             for name, path in paths.items()}
    monkeypatch.setattr(driver, "integrate", _failing_when(lambda names: len(names) > 1))
    both = driver.run_points(params, paths, t_out=t_out)
    for name in paths:
        # the fallback is the point's own integration, bit for bit
        np.testing.assert_array_equal(both[name].history.to_numpy(),
                                      alone[name].history.to_numpy())


def test_the_error_names_the_point_that_fails_alone(params, paths, monkeypatch):
    monkeypatch.setattr(driver, "integrate", _failing_when(lambda names: "B" in names))
    with pytest.raises(SolverError) as info:
        driver.run_points(params, paths, n_out=41)
    assert info.value.point == "B"


def test_a_single_point_failure_is_raised_as_it_is(params, paths, monkeypatch):
    monkeypatch.setattr(driver, "integrate", _failing_when(lambda names: True))
    with pytest.raises(SolverError, match="convergence tests failed"):
        driver.run_points(params, {"A": paths["A"]}, n_out=41)


def test_a_collapsed_step_stops_with_a_solver_error_instead_of_spinning(params, paths):
    """CVODE's one-step loop has no step limit: the points' right-hand side passes its time
    through the collapsed-step guard (tests/test_stalled_step.py), whose SolverError names
    the time and every point of the joint integration."""
    from pbxmat.material.model import MaterialModel
    from pbxmat.point.integrators import _BatchRHS
    from pbxmat.stalled_step import STALL_CALLS

    model = MaterialModel(params)
    rhs = _BatchRHS(model, list(paths.values()), np.zeros(2, dtype=bool), 1e-6,
                    typical=model.absolute_tolerance(scale=1e6), f_c_slack=1e-10,
                    names=list(paths))
    y = model.initial_state(2).ravel()
    yp = np.empty_like(y)
    for _ in range(STALL_CALLS + 1):
        rhs(1e-6, y, yp)
    with pytest.raises(SolverError, match="step size has collapsed") as err:
        rhs(1e-6, y, yp)
    assert err.value.time_s == 1e-6 and "A, B" in str(err.value)


def test_a_scattered_campaign_tablet_whose_joint_step_collapsed_is_evaluated():
    """A shot of a Bruceton campaign on the v4 default (row 18 of the seed-1 scatter sample,
    h = 2.09 m, 6.40 m/s) had the joint point integration stall at 16.53 us, t + h == t for
    140 000 right-hand sides; now that stall fails over to the points one by one."""
    import math

    from criteria.campaign.run import ShotEvaluator, ShotInput, sample_rows
    from criteria.campaign.scatter import load_scatter

    params = load_parameters()
    rows = sample_rows(load_scatter(None, params), 1, 30, 1)[0]
    evaluation = ShotEvaluator(params)(ShotInput(math.log10(2.09), rows[18]))
    assert evaluation.velocity_m_s == pytest.approx(math.sqrt(2.0 * 9.80665 * 2.09))
    assert not evaluation.ignited
