"""What each sensitivity quantity measures, on a stand-in drop-weight evaluator with known answers
(criteria/sensitivity/quantities.py, docs/sensitivity.md section 3)."""

import math
from dataclasses import dataclass

import numpy as np
import pytest

from criteria.critical_velocity import Evaluation
from criteria.executor import open_executor
from criteria.sensitivity import (
    ParameterRange,
    check_ranges,
    make_plan,
    parse_quantity,
    run_study,
)
from criteria.sensitivity.quantities import (
    CENSORED,
    OK,
    OUTSIDE_BRACKET,
    CriticalVelocity,
    IgnitionTime,
    PointPeak,
)
from pbxmat.errors import InputError
from pbxmat.parameters import load_parameters

PARAMS = load_parameters()
POINTS = "ABCDEFG"


@dataclass(frozen=True)
class StandIn:
    """The evaluator's interface with closed-form answers: the tablet ignites at and above
    v_c = 3 + 4 mu_s m/s, at t = 1e-4 v_c / v s, first at E; point i has peak pressure
    1e8 v (1 + i mod 3) Pa (largest at C, F: C first) and crack peak 300 + 10 v mu_wall + i K
    (largest at G)."""

    params: object
    cells: int
    duration_s: float

    @classmethod
    def from_parameters(cls, params, *, cells, duration_s):
        return cls(params, cells, duration_s)

    @property
    def v_c(self) -> float:
        return 3.0 + 4.0 * self.params.crack.mu_s

    def __call__(self, v: float) -> Evaluation:
        if self.cells < 4:
            raise InputError(f"cells = {self.cells}: allowed 4 <= cells <= 2000 (integer)")
        ignited = v >= self.v_c
        records = [{"point": p, "peak_pressure_Pa": 1e8 * v * (1 + i % 3),
                    "peak_T_crack_K": 300.0 + 10.0 * v * self.params.friction.mu_wall + i}
                   for i, p in enumerate(POINTS)]
        return Evaluation(v, ignited, 1e-4 * self.v_c / v if ignited else None,
                          "E" if ignited else None, "wall" if ignited else None,
                          {"points": records})


@pytest.fixture
def stand_in(monkeypatch):
    monkeypatch.setattr("criteria.sensitivity.quantities.DropWeightEvaluator", StandIn)
    monkeypatch.setattr("criteria.dropweight.DropWeightEvaluator", StandIn)  # in the searches


def test_point_peaks_are_the_largest_over_the_points_and_name_where(stand_in):
    params = PARAMS.with_values({"friction.mu_wall": 0.4, "crack.mu_s": 0.5})  # v_c = 5 m/s
    pressure = parse_quantity("peak-pressure@4.5", cells=8, duration_s=60e-6)
    assert pressure == PointPeak("peak-pressure", 4.5, 8, 60e-6)
    got = pressure(params)
    assert (got.value, got.status, got.detail["point"]) == (1e8 * 4.5 * 3, OK, "C")
    assert got.detail["evaluations"] == 1 and got.detail["ignited"] is False
    crack = parse_quantity("peak-T-crack@6.5", cells=8, duration_s=60e-6)(params)
    assert crack.value == pytest.approx(300.0 + 10.0 * 6.5 * 0.4 + 6)
    assert crack.detail["point"] == "G"
    assert crack.detail["ignited"] and crack.detail["first_ignition_point"] == "E"
    assert pressure.unit == "Pa" and parse_quantity("peak-T-crack@1").unit == "K"


def test_ignition_time_is_censored_at_the_duration_when_the_tablet_does_not_ignite(stand_in):
    q = parse_quantity("ignition-time@6", cells=8, duration_s=60e-6)
    assert q == IgnitionTime(6.0, 8, 60e-6) and q.name == "ignition-time@6"
    lit = q(PARAMS.with_values({"crack.mu_s": 0.5}))  # v_c = 5 m/s
    assert (lit.value, lit.status) == (pytest.approx(1e-4 * 5 / 6), OK)
    unlit = q(PARAMS.with_values({"crack.mu_s": 1.0}))  # v_c = 7 m/s
    assert (unlit.value, unlit.status, unlit.has_value) == (60e-6, CENSORED, True)
    assert "does not ignite within 6e-05 s" in unlit.message


def test_critical_velocity_per_sample_is_a_full_search_and_a_missed_bracket_is_recorded(
        stand_in):
    q = parse_quantity("critical-velocity", cells=8, duration_s=60e-6, tol=0.01)
    assert q == CriticalVelocity(1.0, 12.0, 0.01, 8, 60e-6)
    got = q(PARAMS.with_values({"crack.mu_s": 0.3}))  # v_c = 4.2 m/s
    assert abs(got.value - 4.2) <= 0.005 and got.detail["mechanism"] == "wall"
    assert got.detail["bracket_low [m/s]"] < 4.2 <= got.detail["bracket_high [m/s]"]
    # the midpoints alone: their verdicts stand in for both ends
    searches = math.ceil(math.log2(11.0 / 0.01))
    assert got.detail["evaluations"] == searches == 11
    missed = q(PARAMS.with_values({"crack.mu_s": 2.0}))  # v_c = 11 m/s > high = 10.5
    low = parse_quantity("critical-velocity", high=10.5)(PARAMS.with_values({"crack.mu_s": 2.0}))
    assert missed.status == OK and low.status == OUTSIDE_BRACKET and low.value is None
    assert "high = 10.5 m/s does not ignite" in low.message


def test_a_bad_model_setting_is_an_input_error_not_a_missed_bracket(stand_in):
    with pytest.raises(InputError, match="cells = 2"):
        parse_quantity("critical-velocity", cells=2)(PARAMS)


def test_morris_on_the_critical_velocity_recovers_its_slope_within_the_search_tolerance(
        stand_in):
    ranges = check_ranges([ParameterRange("crack.mu_s", 0.2, 0.5, "1"),
                           ParameterRange("friction.mu_wall", 0.3, 0.5, "1")], PARAMS)
    plan = make_plan(ranges, "morris", 4, seed=3)
    q = parse_quantity("critical-velocity", cells=8, duration_s=60e-6, tol=0.01)
    with open_executor(None, 1) as executor:
        r = run_study(plan, q, PARAMS, executor)
    v = r.values
    assert np.all(np.abs(v - (3.0 + 4.0 * plan.X[:, 0])) <= 0.005)
    mu_star = r.indices.table.set_index("parameter")["mu_star"]
    delta = 4 / (2 * 3)  # the grid jump of 4 levels, as a share of the range
    assert abs(mu_star["crack.mu_s"] - 4.0 * 0.3) <= 0.01 / delta
    assert mu_star["friction.mu_wall"] <= 0.01 / delta
    assert r.model_evaluations == 11 * len(plan.X)


@pytest.mark.parametrize("text, extra, match", [
    ("peak-T@4.5", {}, "unknown; allowed critical-velocity, peak-T-crack@V"),
    ("peak-pressure", {}, "unknown"),
    ("peak-pressure@fast", {}, "V = 'fast'; allowed 0 < V <= 50"),
    ("ignition-time@0", {}, "allowed 0 < V <= 50"),
    ("peak-T-crack@51", {}, "allowed 0 < V <= 50"),
    ("peak-pressure@4.5", {"low": 2.0}, "--low/--high/--tol: only with --quantity "
                                        "critical-velocity"),
    ("critical-velocity", {"low": 5.0, "high": 4.0}, "allowed 0 < low < high <= 50"),
    ("critical-velocity", {"tol": 0.0}, "--tol = 0.0 m/s: allowed 0 < --tol < inf"),
])
def test_unknown_quantities_and_bad_velocities_are_refused(text, extra, match):
    with pytest.raises(InputError, match=match):
        parse_quantity(text, **extra)
