"""Calibration targets (criteria/calibration/targets.py, quantities.py): the file format and
its one-line errors, each target's violation against hand-computed values, the reductions of
the quantities on known records, and the shipped targets file (every row of docs/model.md
section 12, v4)."""

from __future__ import annotations

from pathlib import Path

import pytest

from criteria.calibration.quantities import (
    CENSORED,
    MISSING,
    PointRecord,
    PointTest,
    Shot,
)
from criteria.calibration.targets import MISSING_VIOLATION, load_targets, score
from criteria.critical_velocity import Evaluation
from criteria.dropweight import DropWeightSearch, SearchRecord
from criteria.executor import Outcome
from pbxmat.errors import InputError
from pbxmat.parameters import load_parameters

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "data" / "calibration" / "targets_pbx_hmx95.toml"

BASE = """
[targets.vc]
quantity = "critical-velocity"
unit = "m/s"
band = { low = 4.0, high = 4.5 }
weight = 2.0
source = "[P] paper"

[targets.ucs]
quantity = "unconfined-strength"
settings = { rate = 1.0e3, strain = 0.05 }
unit = "Pa"
band = { high = 20.0e6 }
scale = 5.0e6
weight = 1.0
source = "[L] lit"

[targets.tensile]
quantity = "tensile-strength"
settings = { rate = 1.0e-3, strain = 0.03 }
unit = "Pa"
band = { low = 2.0e6, high = 8.0e6 }
weight = 0.5
source = "[L] lit"

[targets.noign]
quantity = "point-ignition"
settings = { test = "uniaxial-stress", rate = 3.0e3, strain = 0.05 }
expect = "no-ignition"
weight = 0.5
source = "[L] lit"

[targets.spread]
quantity = "threshold-spread"
settings = { cells = [40, 80] }
unit = "m/s"
band = { high = 0.3 }
scale = 0.3
weight = 1.0
source = "[D] numerical"
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "t.toml"
    path.write_text(text)
    return path


def ev(v: float, points: dict[str, float] | None = None) -> Evaluation:
    """An evaluation at v [m/s] whose points ignite at the given Tc times [s] (none: no
    ignition); the first is the earliest, by the crack."""
    points = points or {}
    records = [{"point": p, "ignited": p in points, "ignition_time_s": points.get(p)}
               for p in "ABCDEFG"]
    if not points:
        return Evaluation(v, False, payload={"points": records})
    first = min(points, key=points.get)
    return Evaluation(v, True, points[first], first, "crack", {"points": records})


def search_record(evaluations, status="ok", bracket=(4.1, 4.2)):
    critical = None if status != "ok" else 0.5 * sum(bracket)
    return SearchRecord(status, critical, bracket, tuple(evaluations))


def test_violations_and_score_match_the_hand_computed_values(tmp_path):
    targets = {t.name: t for t in load_targets(write(tmp_path, BASE), cells=40).targets}
    search40 = DropWeightSearch(40, 300e-6, 1.0, 12.0, 0.05)
    ucs = PointTest("uniaxial-stress", 1e3, 0.05, n_out=201)
    tensile = PointTest("uniaxial-tension", 1e-3, 0.03, n_out=201)
    noign = PointTest("uniaxial-stress", 3e3, 0.05, hotspots=True, n_out=201)
    search80 = DropWeightSearch(80, 300e-6, 1.0, 12.0, 0.05)
    assert targets["vc"].experiments == (search40,)
    assert targets["spread"].experiments == (search40, search80)
    results = {
        search40: Outcome(search_record([ev(4.0), ev(4.2, {"G": 4e-5})], bracket=(4.6, 4.7))),
        search80: Outcome(search_record([], bracket=(4.0, 4.1))),
        ucs: Outcome(PointRecord(26.0e6, 0.0, None)),
        tensile: Outcome(PointRecord(0.0, 1.5e6, None)),
        noign: Outcome(PointRecord(30e6, 0.0, {"time_s": 4e-5, "mechanism": "crack"})),
    }
    a = {name: t.assess(results) for name, t in targets.items()}
    # critical velocity 4.65 against 4.0-4.5: (4.65 - 4.5) / 0.5 = 0.3, weight 2
    assert a["vc"].value == pytest.approx(4.65)
    assert a["vc"].violation == pytest.approx(0.3) and a["vc"].contribution == pytest.approx(0.6)
    assert a["vc"].miss == pytest.approx(0.15)
    # 26 MPa above the open band <= 20 MPa, scale 5 MPa: 1.2
    assert a["ucs"].violation == pytest.approx(1.2) and a["ucs"].miss == pytest.approx(6e6)
    # 1.5 MPa below 2-8 MPa: 0.5 / 6, weight 0.5
    assert a["tensile"].violation == pytest.approx(0.5 / 6.0)
    assert a["tensile"].miss == pytest.approx(-0.5e6)
    # an ignition where none is expected: penalty 1
    assert a["noign"].violation == 1.0 and not a["noign"].holds
    # 4.65 and 4.05: spread 0.6 against <= 0.3, scale 0.3: 1.0
    assert a["spread"].value == pytest.approx(0.6) and a["spread"].violation == pytest.approx(1.0)
    assert score(a.values()) == pytest.approx(0.6 + 1.2 + 0.5 / 12.0 + 0.5 + 1.0)
    # inside the bands everything holds
    results[search40] = Outcome(search_record([ev(4.2, {"G": 4e-5})], bracket=(4.2, 4.3)))
    results[ucs] = Outcome(PointRecord(20.0e6, 0.0, None))
    assert targets["vc"].assess(results).holds and targets["ucs"].assess(results).holds


def test_a_search_outside_its_bracket_is_censored_and_a_failed_run_missing(tmp_path):
    targets = {t.name: t for t in load_targets(write(tmp_path, BASE)).targets}
    search40 = DropWeightSearch(40, 300e-6, 1.0, 12.0, 0.05)
    above = search_record([ev(12.0)], "high does not ignite", (1.0, 12.0))
    a = targets["vc"].assess({search40: Outcome(above)})
    # the critical velocity lies above 12 m/s: the violation is at least (12 - 4.5) / 0.5
    assert a.status == CENSORED and a.value == 12.0 and a.violation == pytest.approx(15.0)
    below = search_record([ev(1.0, {"E": 1e-4})], "low ignites", (1.0, 12.0))
    a = targets["vc"].assess({search40: Outcome(below)})
    assert a.status == CENSORED and a.value == 1.0 and a.violation == pytest.approx(6.0)
    failed = targets["vc"].assess({search40: Outcome(None, "solver failed at t = 1e-5 s")})
    assert failed.status == MISSING and failed.violation == MISSING_VIOLATION
    assert "solver failed" in failed.text and not failed.holds


class ThresholdAt:
    """A stand-in for the drop-weight evaluator: the tablet ignites at and above
    ``threshold`` m/s, first at G by the crack, 40 us after impact."""

    threshold = 4.2

    @classmethod
    def from_parameters(cls, params, *, cells, duration_s):
        return cls()

    def __call__(self, v: float) -> Evaluation:
        return ev(v, {"G": 4e-5} if v >= self.threshold else None)


@pytest.mark.parametrize(("threshold", "status", "value", "violation"), [
    (4.2, "ok", 4.2, 0.0),       # inside the bracket: the bisection's midpoint, to tol
    (0.5, "low ignites", 1.0, 6.0),        # censored at low = 1: at least (4 - 1) / 0.5
    (20.0, "high does not ignite", 12.0, 15.0),  # censored at high = 12
])
def test_a_search_is_measured_through_its_record(tmp_path, monkeypatch, threshold, status,
                                                 value, violation):
    monkeypatch.setattr("criteria.dropweight.DropWeightEvaluator", ThresholdAt)
    monkeypatch.setattr(ThresholdAt, "threshold", threshold)
    (vc,) = load_targets(write(tmp_path, BASE), cells=8).targets[:1]
    (search,) = vc.experiments
    record = search(load_parameters())
    assert record.status == status
    a = vc.assess({search: Outcome(record)})
    assert a.value == pytest.approx(value, abs=0.025) and a.violation == pytest.approx(
        violation, abs=0.05)
    if status != "ok":
        assert record.message.startswith(("low = 1 m/s ignites", "high = 12 m/s does not"))
        assert a.status == CENSORED


def first_ignition_target(tmp_path, expect):
    text = f"""
[targets.first]
quantity = "first-ignition"
expect = {expect}
weight = 1.0
source = "[P] paper"
"""
    return load_targets(write(tmp_path, text), cells=40).targets[0]


@pytest.mark.parametrize(("evaluations", "penalty", "text"), [
    # G by the crack at the lowest igniting velocity, the axis never: every clause holds
    ([ev(4.0), ev(4.2, {"G": 4e-5}), ev(8.0, {"E": 1.3e-5, "G": 1.5e-5})], 0.0, "axis never"),
    # the axis later than the boundary at 8 m/s: still holds
    ([ev(4.2, {"G": 4e-5}), ev(8.0, {"E": 1.3e-5, "C": 2e-5})], 0.0, "axis later at 8 m/s (C)"),
    # the axis first at 8 m/s: the axis clause is missed (one of three)
    ([ev(4.2, {"G": 4e-5}), ev(8.0, {"E": 1.3e-5, "C": 1.0e-5})], 1 / 3,
     "axis first at 8 m/s (C)"),
    # first ignition on the axis at the lowest igniting velocity: line and axis missed
    ([ev(4.2, {"B": 4e-5, "F": 5e-5})], 2 / 3, "B crack"),
    # nothing ignites: every clause missed
    ([ev(4.0), ev(12.0)], 1.0, "no velocity"),
])
def test_first_ignition_clauses_each_count_a_third(tmp_path, evaluations, penalty, text):
    target = first_ignition_target(tmp_path, '{ line = "L2", mechanism = "crack", axis = '
                                             '"later-or-never" }')
    a = target.assess({target.experiments[0]: Outcome(search_record(evaluations))})
    assert a.violation == pytest.approx(penalty) and text in a.text


def test_ignition_time_is_read_at_the_lowest_igniting_velocity(tmp_path):
    text = BASE + """
[targets.delay]
quantity = "ignition-time"
unit = "s"
band = { low = 60.0e-6, high = 150.0e-6 }
weight = 1.0
source = "[L] Bowden & Gurton"
"""
    target = load_targets(write(tmp_path, text)).targets[-1]
    record = search_record([ev(8.0, {"E": 1.3e-5}), ev(4.2, {"G": 4.0e-5}), ev(4.1)])
    a = target.assess({target.experiments[0]: Outcome(record)})
    # 40 us at 4.2 m/s (not 13 us at 8 m/s): 20 us below 60 us over the 90 us band
    assert a.value == pytest.approx(4.0e-5) and a.violation == pytest.approx(20 / 90)


def test_mixed_band_width_is_the_widest_non_monotone_band(tmp_path):
    text = """
[targets.mono]
quantity = "mixed-band-width"
settings = { cells = [40, 80], low = 4.0, high = 4.4, step = 0.1 }
unit = "m/s"
band = { high = 0.0 }
scale = 0.1
weight = 1.0
source = "[D] numerical"
"""
    target = load_targets(write(tmp_path, text)).targets[0]
    assert len(target.experiments) == 10
    lit = {40: [False, True, True, True, True],   # monotone
           80: [False, True, False, False, True]}  # 4.1 ignites, 4.2 and 4.3 do not
    results = {}
    for cells, verdicts in lit.items():
        for v, on in zip((4.0, 4.1, 4.2, 4.3, 4.4), verdicts, strict=True):
            results[Shot(cells, 300e-6, v)] = Outcome(ev(v, {"G": 4e-5} if on else None))
    a = target.assess(results)
    # mixed from 4.1 (lowest go) to 4.3 (highest no-go above it): 0.2 m/s, 2 scales
    assert a.value == pytest.approx(0.2) and a.violation == pytest.approx(2.0)
    assert "40: monotone" in a.text and "80: mixed 4.1-4.3" in a.text
    # a failed shot is left out of its scan
    results[Shot(80, 300e-6, 4.2)] = Outcome(None, "solver failed")
    assert target.assess(results).value == pytest.approx(0.2)
    assert "1 shots failed" in target.assess(results).text


def test_the_drop_weight_targets_take_the_command_cells_unless_they_set_their_own(tmp_path):
    targets = {t.name: t for t in load_targets(write(tmp_path, BASE), cells=20,
                                               duration_s=200e-6).targets}
    assert targets["vc"].experiments == (DropWeightSearch(20, 200e-6, 1.0, 12.0, 0.05),)
    assert [s.cells for s in targets["spread"].experiments] == [40, 80]


def mutate(old: str, new: str) -> str:
    assert old in BASE
    return BASE.replace(old, new, 1)


@pytest.mark.parametrize(("text", "message"), [
    (mutate('quantity = "critical-velocity"', 'quantity = "speed"'),
     "[targets.vc]: quantity = 'speed'; allowed critical-velocity, first-ignition"),
    (mutate('unit = "m/s"', 'unit = "km/h"'),
     "[targets.vc]: unit = 'km/h'; the quantity's unit is 'm/s'"),
    (mutate("band = { low = 4.0, high = 4.5 }", "band = { low = 4.5, high = 4.0 }"),
     "[targets.vc]: band.low = 4.5 is above band.high = 4"),
    (mutate("band = { low = 4.0, high = 4.5 }", "band = { low = 4.0, top = 4.5 }"),
     "[targets.vc]: band = {'low': 4.0, 'top': 4.5}; allowed a table { low, high }"),
    (mutate("band = { low = 4.0, high = 4.5 }", "band = { high = 4.5 }"),
     "[targets.vc]: scale is required for a band with an open end or zero width"),
    (mutate("scale = 5.0e6", "scale = -1.0"), "[targets.ucs]: scale = -1; allowed a number > 0"),
    (mutate("weight = 2.0", "weight = 0.0"), "[targets.vc]: weight = 0; allowed a number > 0"),
    (mutate('source = "[P] paper"', 'source = "the paper"'),
     "[targets.vc]: source = 'the paper'; allowed a citation starting with one of [P]"),
    (mutate("settings = { rate = 1.0e3, strain = 0.05 }", "settings = { rate = 1.0e9 }"),
     "[targets.ucs]: settings.rate = 1000000000.0; allowed 0.0001 <= rate <= 1e+08 [1/s]"),
    (mutate("settings = { rate = 1.0e3, strain = 0.05 }", "settings = { strain = 0.05 }"),
     "[targets.ucs]: settings.rate is required for unconfined-strength"),
    (mutate("settings = { rate = 1.0e3, strain = 0.05 }",
            "settings = { rate = 1e3, strain = 1.0 }"),
     "settings.strain = 1.0; allowed 0 < strain < 1 [-]"),
    (mutate("settings = { rate = 1.0e3, strain = 0.05 }",
            "settings = { rate = 1e3, strain = 0.05, cells = 40 }"),
     "[targets.ucs]: unknown setting 'cells' of unconfined-strength; allowed rate, strain, n_out"),
    (mutate('expect = "no-ignition"', 'expect = "maybe"'),
     "[targets.noign]: expect = 'maybe'; allowed no-ignition, ignition"),
    (mutate('expect = "no-ignition"', 'unit = ""'),
     "[targets.noign]: point-ignition is an expectation quantity: give expect, not unit"),
    (mutate("settings = { test = \"uniaxial-stress\"", "settings = { test = \"bend\""),
     "settings.test = 'bend'; allowed uniaxial-stress, uniaxial-tension"),
    (mutate("cells = [40, 80]", "cells = [40, 40]"),
     "settings.cells = [40, 40]; allowed a list of at least two distinct integers, each 4 <="),
    (mutate("[targets.vc]", "[targets.vc]\nsettings = { low = 5.0, high = 4.0 }"),
     "[targets.vc]: settings.low = 5 must be below settings.high = 4 [m/s]"),
    (mutate("weight = 2.0", "weight = 2.0\ncolour = 'red'"),
     "[targets.vc]: unknown key 'colour'; allowed quantity, settings"),
    ("[target.vc]\nquantity = 'x'\n", "unknown table [target]; allowed [meta], [targets.NAME]"),
    ("[meta]\nname = 'n'\n", "no [targets.NAME] tables; allowed at least one target"),
    ("[targets.vc\n", "is not valid TOML"),
])
def test_bad_targets_are_one_line_naming_the_field(tmp_path, text, message):
    with pytest.raises(InputError) as info:
        load_targets(write(tmp_path, text))
    assert len(str(info.value).splitlines()) == 1
    assert message in str(info.value)


def test_a_missing_targets_file_is_one_line(tmp_path):
    with pytest.raises(InputError, match="--targets: file '.*nope.toml' does not exist"):
        load_targets(tmp_path / "nope.toml")


def test_the_shipped_targets_hold_every_row_of_the_v4_constraint_table():
    targets = {t.name: t for t in load_targets(SHIPPED).targets}
    by_quantity = {}
    for t in targets.values():
        by_quantity.setdefault(t.quantity.name, []).append(t)
    (vc,) = by_quantity["critical-velocity"]
    assert (vc.band.low, vc.band.high, vc.unit) == (4.0, 4.5, "m/s") and vc.source[:3] == "[P]"
    (first,) = by_quantity["first-ignition"]
    assert first.expect == {"line": "L2", "mechanism": "crack", "axis": "later-or-never"}
    (delay,) = by_quantity["ignition-time"]
    assert (delay.band.low, delay.band.high) == (60e-6, 150e-6)
    assert "Bowden & Gurton" in delay.source
    rates = sorted(t.settings["rate"] for t in by_quantity["point-ignition"])
    assert rates == [1e3, 3e3] and all(t.expect == "no-ignition" and t.settings["strain"] == 0.05
                                       for t in by_quantity["point-ignition"])
    ucs = {t.settings["rate"]: (t.band.low, t.band.high)
           for t in by_quantity["unconfined-strength"]}
    assert ucs == {1e-3: (4e6, 20e6), 1e3: (10e6, 50e6)}
    (tensile,) = by_quantity["tensile-strength"]
    assert (tensile.band.low, tensile.band.high, tensile.settings["rate"]) == (2e6, 8e6, 1e-3)
    (spread,) = by_quantity["threshold-spread"]
    assert spread.settings["cells"] == (40, 80, 160) and spread.band.high == 0.3
    (mono,) = by_quantity["mixed-band-width"]
    assert mono.settings["cells"] == (40, 80) and mono.band.high == 0.0
    assert (mono.settings["low"], mono.settings["high"], mono.settings["step"]) == (3.0, 6.0, 0.1)
    assert {t.source[:3] for t in targets.values()} == {"[P]", "[L]", "[D]"}
    # each row of the table weighs 1: the two unconfined no-ignition targets share one row
    assert sum(t.weight for t in targets.values()) == pytest.approx(9.0)
    # the shared search runs once: 3 medium targets, one experiment
    medium = {e for t in targets.values() if t.tier == "medium" for e in t.experiments}
    assert len(medium) == 1

