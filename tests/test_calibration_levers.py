"""Levers of a target calibration (criteria/calibration/levers.py): the ranges format of the
sensitivity study with dependent ends and log scales, the map from the unit cube, and the
shipped v4 levers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.stats import qmc

from criteria.calibration.levers import check_levers, read_levers
from pbxmat.errors import InputError
from pbxmat.parameters import load_parameters

ROOT = Path(__file__).resolve().parents[1]
V4 = ROOT / "data" / "calibration" / "levers_v4.toml"
PARAMS = load_parameters()

FRICTION = """
[crack]
mu_s = { low = 0.2, high = 0.7, unit = "1", source = "[L] Yin 2023" }
mu_d = { low = 0.1, high = "crack.mu_s", unit = "1" }
[plasticity]
sigma0 = { low = 10.0e6, high = 300.0e6, unit = "Pa", scale = "log" }
"""


def box_of(tmp_path: Path, text: str):
    path = tmp_path / "levers.toml"
    path.write_text(text)
    return check_levers(read_levers(path), PARAMS)


def test_a_dependent_end_keeps_mu_d_between_its_low_end_and_mu_s(tmp_path):
    box = box_of(tmp_path, FRICTION)
    assert box.names == ("crack.mu_s", "crack.mu_d", "plasticity.sigma0")
    for u in qmc.Sobol(3, seed=3).random(64):
        v = box.values(u)
        # mu_d is the share u[1] of the interval 0.1 - mu_s
        assert v["crack.mu_d"] == pytest.approx(0.1 + u[1] * (v["crack.mu_s"] - 0.1))
        assert 0.1 <= v["crack.mu_d"] <= v["crack.mu_s"] <= 0.7
        np.testing.assert_allclose(box.position(v), u, rtol=0, atol=1e-12)
    corners = box.values([1.0, 1.0, 0.0])
    assert corners == {"crack.mu_s": 0.7, "crack.mu_d": 0.7, "plasticity.sigma0": 10.0e6}


def test_a_log_scale_is_uniform_in_the_logarithm(tmp_path):
    box = box_of(tmp_path, FRICTION)
    # the middle of 10-300 MPa in the logarithm is their geometric mean
    assert box.values([0.0, 0.0, 0.5])["plasticity.sigma0"] == pytest.approx(np.sqrt(3000) * 1e6)
    assert box.values([0.0, 0.0, 1.0])["plasticity.sigma0"] == pytest.approx(300e6)


def test_a_point_outside_the_box_has_a_position_outside_the_cube(tmp_path):
    box = box_of(tmp_path, FRICTION)
    u = box.position({"crack.mu_s": 0.8, "crack.mu_d": 0.25, "plasticity.sigma0": 150e6})
    assert u[0] > 1.0 and 0.0 < u[1] < 1.0 and 0.0 < u[2] < 1.0


@pytest.mark.parametrize(("text", "message"), [
    (FRICTION.replace('high = "crack.mu_s"', 'high = "crack.mu_x"'),
     "'crack.mu_x' is not another lever of the file; allowed a number or one of crack.mu_s"),
    (FRICTION.replace('high = "crack.mu_s"', 'high = "crack.mu_d"'),
     "'crack.mu_d' is not another lever of the file"),
    (FRICTION.replace("low = 0.1, high", "low = 0.3, high"),
     "low must be below high at crack.mu_s = 0.2 (0.3 >= 0.2)"),
    (FRICTION.replace('low = 0.2, high = 0.7', 'low = 0.2, high = "crack.mu_d"'),
     "crack.mu_d has a dependent end itself"),
    (FRICTION.replace('low = 10.0e6', 'low = 0.0'), "a log scale needs low > 0"),
    (FRICTION.replace('scale = "log"', 'scale = "sqrt"'), "scale = 'sqrt'; allowed linear, log"),
    (FRICTION.replace('unit = "Pa"', 'unit = "MPa"'),
     "plasticity.sigma0 has unit 'MPa'; the schema's unit is 'Pa'"),
    (FRICTION.replace("high = 0.7", "high = 3.0"),
     "crack.mu_s = 3.0 is out of range: allowed 0 <= mu_s <= 2 [1]"),
    (FRICTION + "[elastic]\nrho0 = { low = 1.0, high = 2.0, unit = 'kg/m^3', colour = 1 }\n",
     "unknown key 'colour'; allowed low, high, unit, source, scale"),
    ("", "no levers given"),
])
def test_bad_levers_are_one_line_naming_the_lever(tmp_path, text, message):
    with pytest.raises(InputError) as info:
        box_of(tmp_path, text)
    assert len(str(info.value).splitlines()) == 1
    assert message in str(info.value)


def test_the_shipped_v4_levers_validate_with_their_ranges():
    box = check_levers(read_levers(V4), PARAMS)
    ranges = {lv.name: (lv.low, lv.high) for lv in box.levers}
    assert ranges == {
        "hotspot.kappa_v": (1.0, 5.0), "hotspot.beta_p": (0.0, 3.0), "hotspot.a_p": (0.02, 1.0),
        "plasticity.alpha_p": (0.0, 0.6),
        "plasticity.sigma0": (10e6, 300e6), "plasticity.h": (0.0, 200e6),
        "crack.c_init": (20e-6, 120e-6), "crack.K0": (1e5, 5e5), "crack.mu_s": (0.2, 0.7),
        "crack.mu_d": (0.1, "crack.mu_s"), "friction.mu_wall": (0.3, 0.5),
        "friction.m_f": (0.5, 0.95), "apparatus.clearance": (0.0, 50e-6),
        "thermal.chi": (0.8, 1.0)}
    assert all(lv.source.startswith(("[L]", "[C]")) for lv in box.levers)
    # every corner of the cube is a valid parameter set
    for corner in (np.zeros(box.dimension), np.ones(box.dimension)):
        PARAMS.with_values(box.values(corner))
