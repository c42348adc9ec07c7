"""The shipped parameter sets: the v4 default, the v3 set it was calibrated from, and the
literature starting set (docs/model.md sections 11, 12.2 and 12.2.1; docs/validation.md,
docs/validation_v3.md).

The fast tests check the bookkeeping (the sets differ in their calibrated values only, each
inside its documented range and tagged with its target) and the material-point findings the
pages report.  The slow tests (``-m slow``, about 25 s each on 2 cores) run the shipped
critical-velocity search on the sets.
"""

import numpy as np
import pytest
import tomllib

from criteria.critical_velocity import critical_velocity
from criteria.dropweight import DropWeightEvaluator
from pbxmat.parameters import load_parameters, shipped_file
from pbxmat.point.driver import run_test

#: the values moved by the v3 calibration and their ranges of docs/model.md section 12.2
MOVED_V3 = {"plasticity.alpha_p": (0.0, 0.6), "hotspot.kappa_v": (1.0, 50.0),
            "crack.K0": (1e5, 5e5)}
LEVERS_V4 = shipped_file("calibration/levers_v4.toml")


@pytest.fixture(scope="module")
def sets():
    return {"v4": load_parameters(), "v3": load_parameters(shipped_file("pbx_hmx95_v3.toml")),
            "literature": load_parameters(shipped_file("pbx_hmx95_literature.toml"))}


def _moved(a, b):
    assert a.names() == b.names()
    return {n for n in a.names() if not np.array_equal(np.asarray(a.get(n)), np.asarray(b.get(n)))}


def _v4_levers():
    table = tomllib.loads(LEVERS_V4.read_text())
    return {f"{section}.{name}": (entry["low"], entry["high"])
            for section, entries in table.items() for name, entry in entries.items()}


def test_the_v3_set_differs_from_the_literature_set_in_its_calibrated_values_only(sets):
    assert _moved(sets["v3"], sets["literature"]) == set(MOVED_V3)


def test_the_v4_set_differs_from_the_v3_set_in_the_v4_levers_only(sets):
    assert _moved(sets["v4"], sets["v3"]) == set(_v4_levers())


@pytest.mark.parametrize("name", sorted(MOVED_V3))
def test_each_v3_value_is_inside_its_range_and_names_its_target(sets, name):
    low, high = MOVED_V3[name]
    v3, start = sets["v3"], sets["literature"]
    assert low <= v3.get(name) <= high and low <= start.get(name) <= high
    assert "[C]" in v3.source(name) and "4.0-4.5 m/s" in v3.source(name)


@pytest.mark.parametrize("name", sorted(_v4_levers()))
def test_each_v4_value_is_inside_its_lever_range_and_names_its_targets(sets, name):
    low, high = _v4_levers()[name]
    v4 = sets["v4"]
    high = v4.get(high) if isinstance(high, str) else high  # mu_d <= mu_s
    assert low <= v4.get(name) <= high
    assert v4.source(name).startswith("[C] calibrated jointly to every v4 target")
    assert "targets_pbx_hmx95.toml" in v4.source(name)


def test_the_v3_crack_ignites_an_unconfined_split_hopkinson_specimen(sets):
    """The failed cross-check of docs/validation_v3.md ("The calibrated crack hot spot in a
    compression test"): at 3e3 1/s to 5 % strain the literature set's crack face stays below
    410 K, the v3 one runs away near its peak stress.  If this starts failing, the documented
    finding has changed: update the page."""
    runs = [run_test(sets[k], "uniaxial-stress", rate=3.0e3, strain=0.05, hotspots=True)
            for k in ("v3", "literature")]
    v3, start = (r.summary for r in runs)
    assert start["hotspot_ignition"] is None and start["peak_T_crack_K"] < 410.0
    ignition = v3["hotspot_ignition"]
    assert ignition is not None and ignition["mechanism"] == "crack"
    assert 3.0e3 * ignition["time_s"] > 0.02  # once the crack grows, near the peak stress


def test_the_v4_set_holds_its_split_hopkinson_targets(sets):
    """docs/validation.md, "Target by target": the v4 set does not ignite an unconfined specimen
    at 3e3 1/s to 5 % strain, and its unconfined strength at 1e3 1/s lies in the cited 10-50 MPa
    band (26.4 MPa), where the v3 set's is 131 MPa."""
    hot = run_test(sets["v4"], "uniaxial-stress", rate=3.0e3, strain=0.05, hotspots=True)
    assert hot.summary["hotspot_ignition"] is None
    strength = {k: -run_test(sets[k], "uniaxial-stress", rate=1.0e3, strain=0.05,
                             hotspots=False).summary["peak_stress_Pa"] for k in ("v4", "v3")}
    assert 10e6 <= strength["v4"] <= 50e6 < strength["v3"]


def _search(params):
    evaluate = DropWeightEvaluator.from_parameters(params, cells=40)
    return critical_velocity(evaluate, 1.0, 12.0, 0.05, params.apparatus.M_hammer, workers=2,
                             progress=False)


def _upper_end_points(result):
    upper = next(e for e in result.evaluations if e.velocity_m_s == result.high_m_s)
    return {p["point"]: p for p in upper.payload["points"]}


@pytest.mark.slow
def test_the_v4_set_misses_the_papers_velocity_by_the_wall_hot_spot(sets):
    """The documented miss (docs/validation.md): 6.39-6.46 m/s, first ignition at E by the
    sleeve-wall hot spot, the axis not igniting."""
    result = _search(sets["v4"])
    assert 6.3 <= result.low_m_s < result.high_m_s <= 6.5
    assert result.first_ignition_point == "E" and result.mechanism == "wall"
    assert not _upper_end_points(result)["C"]["ignited"]
    assert result.monotonicity.monotone


@pytest.mark.slow
def test_the_v3_set_ignites_on_the_boundary_by_the_crack(sets):
    """The v3 set with the v4 physics (docs/validation_v3.md): about 3.9 m/s, first ignition on
    L2 by the crack hot spot, C not igniting."""
    result = _search(sets["v3"])
    assert 3.8 <= result.low_m_s < result.high_m_s <= 4.0
    assert result.first_ignition_point in "EFG" and result.mechanism == "crack"
    assert not _upper_end_points(result)["C"]["ignited"]


@pytest.mark.slow
def test_the_literature_set_ignites_later_by_the_sleeve_wall(sets):
    result = _search(sets["literature"])
    assert result.low_m_s > 6.0
    assert result.first_ignition_point == "E" and result.mechanism == "wall"
