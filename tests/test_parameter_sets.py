"""The shipped parameter set against the starting set it was calibrated from (issue 13 items 5
and 8; docs/validation_v3.md, "Calibration to the paper's headline").

The fast tests check the bookkeeping: the two files differ in the calibrated values only, each
inside its documented range and tagged with its target.  The slow tests (``-m slow``, about 25 s
each on 2 cores) run the shipped critical-velocity search on both sets.
"""

import numpy as np
import pytest

from criteria.critical_velocity import critical_velocity
from criteria.dropweight import DropWeightEvaluator
from pbxmat.parameters import load_parameters, shipped_file
from pbxmat.point.driver import run_test

#: the values moved by the calibration and their ranges of docs/model.md section 12.2
MOVED = {"plasticity.alpha_p": (0.0, 0.6), "hotspot.kappa_v": (1.0, 50.0),
         "crack.K0": (1e5, 5e5)}


@pytest.fixture(scope="module")
def sets():
    return load_parameters(), load_parameters(shipped_file("pbx_hmx95_literature.toml"))


def test_the_sets_differ_in_the_calibrated_values_only(sets):
    shipped, start = sets
    assert shipped.names() == start.names()
    moved = {n for n in shipped.names()
             if not np.array_equal(np.asarray(shipped.get(n)), np.asarray(start.get(n)))}
    assert moved == set(MOVED)


def test_the_calibrated_crack_ignites_an_unconfined_split_hopkinson_specimen(sets):
    """The failed cross-check of docs/validation_v3.md ("The calibrated crack hot spot in a
    compression test"): at 3e3 1/s to 5 % strain the starting set's crack face stays below
    410 K, the calibrated one runs away near its peak stress.  If this starts failing, the
    documented finding has changed: update the page."""
    runs = [run_test(p, "uniaxial-stress", rate=3.0e3, strain=0.05, hotspots=True) for p in sets]
    shipped, start = (r.summary for r in runs)
    assert start["hotspot_ignition"] is None and start["peak_T_crack_K"] < 410.0
    ignition = shipped["hotspot_ignition"]
    assert ignition is not None and ignition["mechanism"] == "crack"
    assert 3.0e3 * ignition["time_s"] > 0.02  # once the crack grows, near the peak stress


@pytest.mark.parametrize("name", sorted(MOVED))
def test_each_moved_value_is_inside_its_range_and_names_its_target(sets, name):
    shipped, start = sets
    low, high = MOVED[name]
    assert low <= shipped.get(name) <= high and low <= start.get(name) <= high
    assert "[C]" in shipped.source(name) and "4.0-4.5 m/s" in shipped.source(name)


def _search(params):
    evaluate = DropWeightEvaluator.from_parameters(params, cells=40)
    return critical_velocity(evaluate, 1.0, 12.0, 0.05, params.apparatus.M_hammer, workers=2,
                             progress=False)


def _upper_end_points(result):
    upper = next(e for e in result.evaluations if e.velocity_m_s == result.high_m_s)
    return {p["point"]: p for p in upper.payload["points"]}


@pytest.mark.slow
def test_the_shipped_set_meets_the_papers_headline(sets):
    """4.0-4.5 m/s, first ignition on L2 (E, F or G) by the crack hot spot, C not igniting."""
    result = _search(sets[0])
    assert 4.0 <= result.low_m_s < result.high_m_s <= 4.5
    assert result.first_ignition_point in "EFG" and result.mechanism == "crack"
    assert not _upper_end_points(result)["C"]["ignited"]
    assert result.monotonicity.monotone


@pytest.mark.slow
def test_the_starting_set_ignites_later_by_the_sleeve_wall(sets):
    result = _search(sets[1])
    assert result.low_m_s > 6.0
    assert result.first_ignition_point == "E" and result.mechanism == "wall"
