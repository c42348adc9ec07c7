"""The target calibration's search (criteria/calibration/search.py): the staged evaluation
never leaves out a candidate that could beat the best set, the design and Nelder-Mead find a
known optimum (closed-form probes, and the material-point tension test whose peak is 3 p_spall),
and the candidates are the same on one worker and on a pool."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

from criteria.calibration.levers import Lever, check_levers
from criteria.calibration.quantities import (
    CHEAP,
    EXPENSIVE,
    MEDIUM,
    Measurement,
    Quantity,
    _record,
)
from criteria.calibration.search import (
    SearchSettings,
    calibrate_to_targets,
    design_points,
    initial_simplex,
)
from criteria.calibration.targets import Band, Target, TargetSet, load_targets
from criteria.executor import Outcome, open_executor
from pbxmat.errors import InputError
from pbxmat.parameters import load_parameters

PARAMS = load_parameters()


@dataclass(frozen=True)
class Probe:
    """A stand-in experiment: reads one parameter of the candidate set (a closed-form model)."""

    name: str

    def describe(self) -> str:
        return f"probe {self.name}"

    def __call__(self, params: Any) -> float:
        return float(params.get(self.name))


class ProbeQuantity(Quantity):
    """The value of one parameter, at a given tier."""

    kind, unit = "band", "1"
    settings: dict = {}

    def __init__(self, name: str, tier: str) -> None:
        self.name, self.tier, self.probe = f"probe-{name}", tier, Probe(name)

    def experiments(self, settings: Any) -> tuple[Probe, ...]:
        return (self.probe,)

    def reduce(self, settings: Any, results: dict[Any, Outcome], expect: Any) -> Measurement:
        value = _record(results, self.probe)
        return Measurement(value, f"{value:g}")


def probe_target(name: str, tier: str, at: float, scale: float) -> Target:
    return Target(name, ProbeQuantity(name, tier), {}, 1.0, "[D] probe", Band(at, at), scale)


def friction_box():
    return check_levers([Lever("crack.mu_s", 0.2, 0.7, "1"),
                         Lever("crack.mu_d", 0.1, "crack.mu_s", "1"),
                         Lever("friction.mu_wall", 0.3, 0.5, "1")], PARAMS)


# score = |mu_s - 0.45| / 0.1 + |mu_d - 0.2| / 0.1 (cheap and medium) + |mu_wall - 0.4| / 0.05
# (expensive): the optimum is (0.45, 0.2, 0.4), score 0
TARGETS = TargetSet((probe_target("crack.mu_s", CHEAP, 0.45, 0.1),
                     probe_target("crack.mu_d", MEDIUM, 0.2, 0.1),
                     probe_target("friction.mu_wall", EXPENSIVE, 0.4, 0.05)))


def calibrate(settings: SearchSettings, workers: int = 1, targets: TargetSet = TARGETS):
    with open_executor(None, workers) as executor:
        return calibrate_to_targets(targets, friction_box(), PARAMS, executor, settings)


def test_the_exact_stages_leave_out_only_candidates_that_cannot_beat_the_best():
    result = calibrate(SearchSettings(n_design=32, starts=0, full_budget=33, margin=math.inf))
    complete = [c for c in result.candidates if c.complete]
    partial = [c for c in result.candidates if not c.complete]
    assert partial and complete  # the stages saved expensive runs
    assert result.best.score == min(c.score for c in complete)
    # violations are >= 0: a stage-A score is a lower bound, and every candidate left at
    # stage A had one at or above the best complete score
    assert all(c.score >= result.best.score for c in partial)
    # brute force: every candidate's full score, from its lever values
    full = [abs(c.values["crack.mu_s"] - 0.45) / 0.1 + abs(c.values["crack.mu_d"] - 0.2) / 0.1
            + abs(c.values["friction.mu_wall"] - 0.4) / 0.05 for c in result.candidates]
    assert result.best.score == pytest.approx(min(full), rel=1e-12)
    assert all(c.values["crack.mu_d"] <= c.values["crack.mu_s"] for c in result.candidates)
    assert result.runs == 2 * len(result.candidates) + len(complete)


def test_the_design_budget_bounds_the_expensive_runs():
    result = calibrate(SearchSettings(n_design=32, starts=0, full_budget=2))
    assert sum(c.complete for c in result.candidates) <= 2


def test_nelder_mead_from_the_design_finds_the_known_optimum():
    result = calibrate(SearchSettings(n_design=8, starts=1, max_evals=150))
    best = result.best.values
    assert best["crack.mu_s"] == pytest.approx(0.45, abs=2e-3)
    assert best["crack.mu_d"] == pytest.approx(0.2, abs=2e-3)
    assert best["friction.mu_wall"] == pytest.approx(0.4, abs=1e-3)
    assert result.best.score < 0.05 and result.best.complete
    assert result.best.phase == "optimiser 1"
    assert [r.start for r in result.local_runs] == [min(
        (c for c in result.candidates[:8] if c.complete), key=lambda c: c.score).index]


def test_the_candidates_do_not_depend_on_the_workers():
    """Two local runs: one after the other on one worker, side by side on a pool of two."""
    settings = SearchSettings(n_design=8, starts=2, max_evals=20)
    one, two = calibrate(settings, 1), calibrate(settings, 2)
    assert [(c.index, c.phase, c.u, c.score, c.complete) for c in one.candidates] == \
        [(c.index, c.phase, c.u, c.score, c.complete) for c in two.candidates]
    assert [c.phase for c in one.candidates].count("optimiser 2") > 0
    assert one.best.index == two.best.index and one.local_runs == two.local_runs


def test_the_margin_completes_only_candidates_near_the_best_stage_a_score():
    # an expensive target that dominates the score: the exact bound alone prunes little
    heavy = TargetSet(TARGETS.targets[:2] + (probe_target("friction.mu_wall", EXPENSIVE, 0.4,
                                                          0.005),))
    exact = calibrate(SearchSettings(n_design=32, starts=0, full_budget=33, margin=math.inf),
                      targets=heavy)
    near = calibrate(SearchSettings(n_design=32, starts=0, full_budget=33, margin=0.5),
                     targets=heavy)
    best_a = min(c.stage_a for c in near.candidates)
    for c in near.candidates:
        if c.complete:
            assert c.stage_a <= best_a + 0.5
        else:  # could not win, or too far from the best stage-A score
            assert c.stage_a >= near.best.score or c.stage_a > best_a + 0.5
    assert sum(c.complete for c in near.candidates) < sum(c.complete for c in exact.candidates)
    # the heuristic may miss the best set, never report a better one than exists
    assert near.best.score >= exact.best.score


def test_the_starting_set_is_a_candidate_when_inside_the_box():
    result = calibrate(SearchSettings(n_design=4, starts=0))
    assert result.candidates[0].phase == "start"
    assert result.candidates[0].values["crack.mu_s"] == PARAMS.crack.mu_s
    outside = PARAMS.with_values({"crack.mu_s": 0.9})
    with open_executor(None, 1) as executor:
        result = calibrate_to_targets(TARGETS, friction_box(), outside, executor,
                                      SearchSettings(n_design=4, starts=0))
    assert [c.phase for c in result.candidates] == ["design"] * 4


def test_design_points_are_seeded_and_the_simplex_stays_in_the_cube():
    s = SearchSettings(n_design=16, seed=7)
    np.testing.assert_array_equal(design_points(s, 3), design_points(s, 3))
    assert not np.array_equal(design_points(s, 3), design_points(SearchSettings(16, seed=8), 3))
    lhs = design_points(SearchSettings("lhs", 10), 2)
    # a Latin hypercube: one point in each tenth of each coordinate
    assert all(sorted((lhs[:, j] * 10).astype(int)) == list(range(10)) for j in range(2))
    simplex = initial_simplex([0.95, 0.5], 0.1)
    np.testing.assert_allclose(simplex, [[0.95, 0.5], [0.85, 0.5], [0.95, 0.6]])


@pytest.mark.parametrize(("settings", "message"), [
    (SearchSettings(n_design=12), "--n-design = 12; allowed a power of two"),
    (SearchSettings(n_design=4, starts=5), "--starts = 5; allowed 0 <= starts <= --n-design"),
    (SearchSettings(design="grid"), "--design = 'grid'; allowed sobol, lhs"),
    (SearchSettings(margin=-1.0), "--margin = -1.0; allowed a number >= 0"),
])
def test_bad_search_settings_are_one_line(settings, message):
    with pytest.raises(InputError, match=message):
        settings.check()


def test_the_tension_test_calibrates_p_spall_to_its_closed_form():
    """The peak of the uniaxial-tension test is 3 p_spall when the cracks cannot grow
    (tests/test_point_tension.py): a target of 4.5 MPa (zero-width band, scale 1 MPa) has its
    optimum at p_spall = 1.5 MPa.  Brute force on a grid of the same target machinery finds it,
    and the design + Nelder-Mead land within 0.5 % of it."""
    import tempfile
    from pathlib import Path

    text = """
[targets.tensile]
quantity = "tensile-strength"
settings = { rate = 1.0e4, strain = 0.01, n_out = 21 }
unit = "Pa"
band = { low = 4.5e6, high = 4.5e6 }
scale = 1.0e6
weight = 1.0
source = "[D] closed form 3 p_spall"
"""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "t.toml"
        path.write_text(text)
        targets = load_targets(path)
    params = PARAMS.with_values({"crack.K0": 1e8})
    box = check_levers([Lever("eos.p_spall", 0.5e6, 5.0e6, "Pa")], params)
    (target,) = targets.targets
    grid = np.linspace(0.5e6, 5.0e6, 46)  # 0.1 MPa steps
    scores = []
    for p_spall in grid:
        run = target.experiments[0]
        record = run(params.with_values({"eos.p_spall": float(p_spall)}))
        scores.append(target.assess({run: Outcome(record)}).violation)
    assert grid[int(np.argmin(scores))] == pytest.approx(1.5e6)
    with open_executor(None, 1) as executor:
        result = calibrate_to_targets(targets, box, params, executor,
                                      SearchSettings(n_design=4, starts=1, max_evals=30))
    assert result.best.values["eos.p_spall"] == pytest.approx(1.5e6, rel=5e-3)
    assert result.best.score < 0.03 < sorted(scores)[1]
