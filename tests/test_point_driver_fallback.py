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
