"""Sensitivity studies on analytic functions with known indices, through the code path of the
model: ranges -> plan -> run_study (Parameters.with_values per sample, the shared executor) ->
SALib's estimates (criteria/sensitivity/, docs/sensitivity.md section 8)."""

import math
from dataclasses import dataclass

import numpy as np
import pytest

from criteria.executor import open_executor
from criteria.sensitivity import (
    ParameterRange,
    analyse,
    check_ranges,
    check_samples,
    make_plan,
    planned_samples,
    run_study,
)
from criteria.sensitivity.quantities import OUTSIDE_BRACKET, SOLVER_FAILURE, SampleValue
from criteria.sensitivity.report import indices_table, samples_table, study_summary
from pbxmat.errors import InputError, SolverError
from pbxmat.parameters import load_parameters

PARAMS = load_parameters()
#: four dimensionless parameters with wide validated ranges, the inputs of the test functions
BOX = (("crack.mu_s", 0.1, 1.9), ("friction.mu_wall", 0.2, 1.0), ("crack.mu_d", 0.0, 2.0),
       ("friction.mu_face", 0.5, 1.5))


def ranges(k: int):
    return check_ranges([ParameterRange(n, lo, hi, "1") for n, lo, hi in BOX[:k]], PARAMS)


def unit_inputs(params, k: int) -> list[float]:
    """The parameters of BOX mapped to [0, 1] (indices are invariant under such a map)."""
    return [(params.get(n) - lo) / (hi - lo) for n, lo, hi in BOX[:k]]


@dataclass(frozen=True)
class Ishigami:
    """sin x1 + a sin^2 x2 + b x3^4 sin x1 on [-pi, pi]^3."""

    a: float = 7.0
    b: float = 0.1
    name = "ishigami"
    unit = "1"
    definition = "Ishigami function"
    detail_columns = ()

    def __call__(self, params) -> SampleValue:
        x1, x2, x3 = (-math.pi + 2 * math.pi * u for u in unit_inputs(params, 3))
        return SampleValue(math.sin(x1) + self.a * math.sin(x2) ** 2
                           + self.b * x3 ** 4 * math.sin(x1))

    def exact(self):
        """S1, ST and S13 in closed form (Ishigami and Homma 1990; Sobol' and Levitan 1999)."""
        a, b, pi = self.a, self.b, math.pi
        v1 = 0.5 * (1 + b * pi ** 4 / 5) ** 2
        v2 = a ** 2 / 8
        v13 = b ** 2 * pi ** 8 * (1 / 18 - 1 / 50)
        v = v1 + v2 + v13
        return [v1 / v, v2 / v, 0.0], [(v1 + v13) / v, v2 / v, v13 / v], v13 / v


@dataclass(frozen=True)
class GFunction:
    """Sobol's g-function prod (|4 u_i - 2| + a_i) / (1 + a_i) on [0, 1]^k."""

    a: tuple[float, ...] = (0.0, 1.0, 4.5, 99.0)
    name = "g-function"
    unit = "1"
    definition = "Sobol' g-function"
    detail_columns = ()

    def __call__(self, params) -> SampleValue:
        u = unit_inputs(params, len(self.a))
        return SampleValue(math.prod((abs(4 * x - 2) + a) / (1 + a)
                                     for x, a in zip(u, self.a, strict=True)))

    def exact(self):
        vi = [1 / (3 * (1 + a) ** 2) for a in self.a]
        v = math.prod(1 + x for x in vi) - 1
        total = [x * math.prod(1 + y for j, y in enumerate(vi) if j != i) / v
                 for i, x in enumerate(vi)]
        return [x / v for x in vi], total


@dataclass(frozen=True)
class Linear:
    """sum c_i v_i + d v_3 v_4 on the parameters' own values; fails (SolverError) or has no
    value where v_1 > ``fail_above``."""

    c: tuple[float, ...] = (2.0, -5.0, 0.5, 0.0)
    d: float = 0.0
    fail_above: float = math.inf
    no_value_status: str = SOLVER_FAILURE
    name = "linear"
    unit = "1"
    definition = "linear function"
    detail_columns = ("double",)

    def __call__(self, params) -> SampleValue:
        v = [params.get(n) for n, _, _ in BOX]
        if v[0] > self.fail_above:
            if self.no_value_status == SOLVER_FAILURE:
                raise SolverError("test: diverged", point="A", time_s=1e-6)
            return SampleValue(None, self.no_value_status, "test: bracket")
        y = sum(c * x for c, x in zip(self.c, v, strict=True)) + self.d * v[2] * v[3]
        return SampleValue(y, detail={"double": 2 * y})


@dataclass(frozen=True)
class Flaky(Ishigami):
    """Ishigami with a solver failure at about 1 % of the samples, picked by digits of x1 that
    do not depend on where the sample lies."""

    def __call__(self, params) -> SampleValue:
        if int(params.get("crack.mu_s") * 1e9) % 97 == 0:
            raise SolverError("test: flaky")
        return super().__call__(params)


def study(plan, quantity, workers=1):
    check_samples(plan, PARAMS)
    with open_executor(None, workers) as executor:
        return run_study(plan, quantity, PARAMS, executor)


def within(estimate, conf, exact):
    return abs(estimate - exact) <= conf


def test_sobol_indices_of_the_ishigami_function_agree_within_their_intervals():
    f = Ishigami()
    s1, st, s13 = f.exact()
    assert s1 == pytest.approx([0.3139, 0.4424, 0.0], abs=1e-4)  # the literature's values
    assert st == pytest.approx([0.5576, 0.4424, 0.2437], abs=1e-4)
    plan = make_plan(ranges(3), "sobol", 512, seed=1)
    assert len(plan.X) == planned_samples("sobol", 3, 512) == 512 * 8
    r = study(plan, f)
    table = r.indices.table
    first = table[table["parameter_2"].isna()].set_index("parameter")
    for (name, _, _), e1, et in zip(BOX, s1, st, strict=False):
        row = first.loc[name]
        assert within(row.S1, row.S1_conf, e1), (name, row.S1, row.S1_conf, e1)
        assert within(row.ST, row.ST_conf, et), (name, row.ST, row.ST_conf, et)
        assert row.S1_conf < 0.1 and row.ST_conf < 0.11  # intervals that can miss
    pairs = {frozenset((p, q)): (s, c) for p, q, s, c in
             table[table["parameter_2"].notna()][["parameter", "parameter_2", "S2", "S2_conf"]]
             .itertuples(index=False)}
    exact_s2 = {frozenset((BOX[0][0], BOX[2][0])): s13, frozenset((BOX[0][0], BOX[1][0])): 0.0,
                frozenset((BOX[1][0], BOX[2][0])): 0.0}
    for pair, e in exact_s2.items():
        assert within(*pairs[pair], e), (pair, pairs[pair], e)
    assert list(first.index) == ["crack.mu_s", "friction.mu_wall", "crack.mu_d"]  # by ST
    assert r.indices.units_used == 512 and r.indices.samples_used == 4096


def test_sobol_first_and_total_indices_of_the_g_function_without_second_order():
    f = GFunction()
    s1, st = f.exact()
    plan = make_plan(ranges(4), "sobol", 512, seed=3, second_order=False)
    assert len(plan.X) == planned_samples("sobol", 4, 512, second_order=False) == 512 * 6
    table = study(plan, f).indices.table.set_index("parameter")
    assert "S2" not in table
    for (name, _, _), e1, et in zip(BOX, s1, st, strict=True):
        row = table.loc[name]
        assert within(row.S1, row.S1_conf, e1), (name, row.S1, row.S1_conf, e1)
        assert within(row.ST, row.ST_conf, et), (name, row.ST, row.ST_conf, et)
    assert list(table.index[:2]) == ["crack.mu_s", "friction.mu_wall"]  # a = 0, then 1


def test_morris_of_a_linear_function_gives_coefficient_times_range_and_no_spread():
    f = Linear(c=(2.0, -5.0, 0.5, 0.0))
    plan = make_plan(ranges(4), "morris", 6, seed=2, levels=4)
    assert len(plan.X) == planned_samples("morris", 4, 6) == 6 * 5
    r = study(plan, f)
    table = r.indices.table.set_index("parameter")
    for (name, lo, hi), c in zip(BOX, f.c, strict=True):
        assert table.loc[name, "mu_star"] == pytest.approx(abs(c) * (hi - lo), abs=1e-12)
        assert table.loc[name, "mu"] == pytest.approx(c * (hi - lo), abs=1e-12)
        assert table.loc[name, "sigma"] == pytest.approx(0.0, abs=1e-12)
    assert list(table.index) == ["friction.mu_wall", "crack.mu_s", "crack.mu_d",
                                 "friction.mu_face"]  # 4.0, 3.6, 1.0, 0 per range


def test_morris_sigma_reveals_an_interaction_and_only_there():
    f = Linear(c=(2.0, -5.0, 0.5, 0.0), d=3.0)
    table = study(make_plan(ranges(4), "morris", 8, seed=4), f).indices.table
    sigma = table.set_index("parameter")["sigma"]
    assert sigma["crack.mu_s"] < 1e-12 and sigma["friction.mu_wall"] < 1e-12
    assert sigma["crack.mu_d"] > 0.1 and sigma["friction.mu_face"] > 0.1


def test_plan_is_deterministic_for_a_seed_and_changes_with_it():
    for method, n in (("morris", 4), ("sobol", 8)):
        a = make_plan(ranges(3), method, n, seed=7)
        b = make_plan(ranges(3), method, n, seed=7)
        c = make_plan(ranges(3), method, n, seed=8)
        assert np.array_equal(a.X, b.X) and not np.array_equal(a.X, c.X)
        for (name, lo, hi), column in zip(BOX, a.X.T, strict=False):
            assert lo <= column.min() and column.max() <= hi, name


def test_morris_trajectories_step_one_parameter_by_the_grid_jump():
    plan = make_plan(ranges(3), "morris", 5, seed=1, levels=4)
    width = np.array([hi - lo for _, lo, hi in BOX[:3]])
    for t in range(5):
        steps = np.diff(plan.X[t * 4:(t + 1) * 4], axis=0) / width
        assert np.array_equal(np.count_nonzero(np.abs(steps) > 1e-12, axis=1), [1, 1, 1])
        assert np.allclose(np.abs(steps).sum(axis=1), 4 / (2 * 3))  # p / (2 (p - 1))
        assert sorted(np.flatnonzero(np.abs(steps) > 1e-12) % 3) == [0, 1, 2]


def test_failed_samples_are_recorded_counted_and_their_trajectories_left_out():
    f = Linear(fail_above=1.5)
    plan = make_plan(ranges(4), "morris", 10, seed=5)
    r = study(plan, f)
    failing = plan.X[:, 0] > 1.5
    assert 0 < failing.sum() < len(failing)  # the test needs both kinds
    assert r.count(SOLVER_FAILURE) == r.failed == failing.sum()
    table = samples_table(r)
    assert (table.loc[failing, "status"] == SOLVER_FAILURE).all()
    assert table.loc[failing, "message"].str.contains("point A, t = 1e-06 s").all()
    assert table.loc[failing, "linear [1]"].isna().all()
    assert (table.loc[~failing, "double"] == 2 * table.loc[~failing, "linear [1]"]).all()
    whole = ~failing.reshape(10, 5).any(axis=1)
    assert 2 <= whole.sum() < 10  # some trajectories are left out, enough remain
    ix = r.indices
    assert (ix.units_planned, ix.units_used, ix.samples_used) == (10, whole.sum(), 5 * whole.sum())
    assert (indices_table(r)["samples_used"] == 5 * whole.sum()).all()
    # the complete trajectories still give the exact elementary effects of a linear function
    mu_star = ix.table.set_index("parameter")["mu_star"]
    for (name, lo, hi), c in zip(BOX, f.c, strict=True):
        assert mu_star[name] == pytest.approx(abs(c) * (hi - lo), abs=1e-12)
    summary = study_summary(r, {})
    assert summary["samples"]["solver_failure"] == failing.sum()
    assert [w["sample"] for w in summary["without_value"]] == list(np.flatnonzero(failing))


def test_sobol_on_blocks_without_failures_when_failures_do_not_depend_on_the_inputs():
    f = Flaky()
    plan = make_plan(ranges(3), "sobol", 512, seed=1)
    r = study(plan, f)
    bad = np.array([int(x * 1e9) % 97 == 0 for x in plan.X[:, 0]])
    whole = ~bad.reshape(512, 8).any(axis=1)
    assert r.failed == bad.sum() > 0 and r.indices.units_used == whole.sum() < 512
    s1, st, _ = f.exact()
    first = r.indices.table[r.indices.table["parameter_2"].isna()].set_index("parameter")
    for (name, _, _), e1, et in zip(BOX, s1, st, strict=False):
        row = first.loc[name]
        assert within(row.S1, row.S1_conf, e1) and within(row.ST, row.ST_conf, et), name


def test_too_few_complete_units_give_no_indices_and_say_why():
    r = study(make_plan(ranges(4), "morris", 3, seed=5),
              Linear(fail_above=0.15, no_value_status=OUTSIDE_BRACKET))
    assert r.count(OUTSIDE_BRACKET) == r.failed > 0
    assert r.indices.table is None and "needs at least 2" in r.indices.reason
    assert indices_table(r).empty
    constant = analyse(make_plan(ranges(2), "sobol", 4), np.ones(4 * 6))
    assert constant.table is None and "variance is zero" in constant.reason


def test_results_are_identical_on_one_and_two_workers():
    plan = make_plan(ranges(4), "morris", 10, seed=9)
    f = Linear(d=3.0, fail_above=1.5)
    one, two = study(plan, f, workers=1), study(plan, f, workers=2)
    assert one.samples == two.samples
    assert samples_table(one).equals(samples_table(two))
    assert indices_table(one).equals(indices_table(two))
    s1, s2 = study_summary(one, {}), study_summary(two, {})
    s1.pop("cost"), s2.pop("cost")
    assert s1 == s2


@pytest.mark.parametrize("method, n, extra, match", [
    ("morris", 1, {}, "--n = 1: allowed an integer >= 2"),
    ("sobol", 2, {}, "--n = 2: allowed an integer >= 4"),
    ("sobol", 6, {}, "power of two"),
    ("morris", 4, {"levels": 3}, "--levels = 3: allowed an even integer"),
    ("morris", 4, {"seed": -1}, "--seed"),
    ("fast", 4, {}, "--method 'fast'"),
])
def test_plans_too_small_or_malformed_are_refused(method, n, extra, match):
    with pytest.raises(InputError, match=match):
        make_plan(ranges(2), method, n, **extra)


def test_a_combination_that_breaks_a_cross_check_is_refused_before_any_evaluation():
    # each end is valid beside the other parameter's base value (101.5 um, 1 mm) ...
    both = check_ranges([ParameterRange("crack.c_init", 30e-6, 120e-6, "m"),
                         ParameterRange("crack.a_cr", 110e-6, 1e-3, "m")], PARAMS)
    plan = make_plan(both, "morris", 20, seed=1, levels=4)
    assert (plan.X[:, 0] >= plan.X[:, 1]).any()  # ... but some samples cross
    with pytest.raises(InputError, match=r"sample \d+ .*crack.c_init must be below crack.a_cr"):
        check_samples(plan, PARAMS)
