"""Ranges of a sensitivity study: --vary texts, TOML files, validation against the parameter
schema (criteria/sensitivity/ranges.py)."""

from pathlib import Path

import pytest

from criteria.sensitivity import ParameterRange, check_ranges, parse_vary, read_ranges
from pbxmat.errors import InputError
from pbxmat.parameters import load_parameters, shipped_file

PARAMS = load_parameters()
LEVERS = Path(__file__).resolve().parents[1] / "data" / "sensitivity" / "levers.toml"


def test_vary_text_gives_the_interval_in_the_schema_unit():
    assert parse_vary("crack.c_init=30e-6:120e-6") == ParameterRange("crack.c_init", 30e-6,
                                                                     120e-6, "m")
    assert parse_vary(" crack.mu_s = 0.2 : 0.5 ").unit == "1"


@pytest.mark.parametrize("text, match", [
    ("crack.mu_s", "expected section.name=LOW:HIGH"),
    ("crack.mu_s=0.2", "expected section.name=LOW:HIGH"),
    ("crack.mu_s=:0.5", "expected section.name=LOW:HIGH"),
    ("crack.mu=0.2:0.5", "unknown parameter 'crack.mu'"),
    ("mu_s=0.2:0.5", "unknown parameter 'mu_s'"),
    ("viscoelastic.G_n=1:2", "viscoelastic.G_n is a vector parameter"),
    ("criteria.use_fixed_Tc=0:1", "is a bool parameter"),
    ("crack.mu_s=low:0.5", "low = 'low' is not a number"),
    ("crack.mu_s=0.2:inf", "allowed a finite number"),
])
def test_malformed_vary_texts_are_one_line_errors(text, match):
    with pytest.raises(InputError, match=match) as info:
        parse_vary(text)
    assert len(str(info.value).splitlines()) == 1


def vary(*texts):
    return check_ranges([parse_vary(t) for t in texts], PARAMS)


def test_ranges_inside_the_validated_bounds_pass_in_order():
    got = vary("friction.mu_wall=0.3:0.5", "crack.mu_s=0.15:0.5")
    assert [r.name for r in got] == ["friction.mu_wall", "crack.mu_s"]


@pytest.mark.parametrize("texts, match", [
    (("crack.mu_s=0.5:0.2", "friction.mu_wall=0.3:0.5"), "crack.mu_s=0.5:0.2: low must be below"),
    (("crack.mu_s=0.3:0.3", "friction.mu_wall=0.3:0.5"), "low must be below high"),
    (("crack.mu_s=0.2:3", "friction.mu_wall=0.3:0.5"),
     r"crack.mu_s = 3.0 is out of range: allowed 0 <= mu_s <= 2 \[1\]"),
    (("plasticity.f0=-0.1:0.01", "crack.mu_s=0.2:0.5"), "allowed 0 <= f0 < 1"),
    (("crack.c_init=30e-6:2e-3", "crack.mu_s=0.2:0.5"), "c_init must be below crack.a_cr"),
    (("crack.mu_s=0.2:0.5",), "1 parameter.s. given; allowed at least two"),
    (("crack.mu_s=0.2:0.5", "crack.mu_s=0.3:0.4"), "crack.mu_s is given twice"),
])
def test_bad_ranges_name_the_field_and_its_allowed_range(texts, match):
    with pytest.raises(InputError, match=match) as info:
        vary(*texts)
    assert len(str(info.value).splitlines()) == 1


def test_the_shipped_levers_file_reads_and_validates_with_sources():
    ranges = check_ranges(read_ranges(LEVERS), PARAMS)
    assert len(ranges) >= 8
    assert all(r.source.startswith(("[P]", "[L]", "[C]")) for r in ranges)
    assert {"apparatus.M_hammer", "friction.mu_wall", "crack.mu_s"} <= {r.name for r in ranges}
    assert all(r.origin == "--ranges levers.toml" for r in ranges)


@pytest.mark.parametrize("name", ["calibrated_neighbourhood.toml", "calibrated_top4.toml"])
def test_the_study_files_hold_the_calibrated_point_inside_their_ranges(name):
    """The boxes of docs/sensitivity.md section 9 are neighbourhoods of the v3 set (the default
    when the study was run; the files say so)."""
    v3 = load_parameters(shipped_file("pbx_hmx95_v3.toml"))
    ranges = check_ranges(read_ranges(LEVERS.with_name(name)), v3)
    assert all(r.source.startswith(("[P]", "[L]", "[C]")) for r in ranges)
    assert all(r.low <= v3.get(r.name) <= r.high for r in ranges)


@pytest.mark.parametrize("text, match", [
    ('[crack]\nmu_s = { low = 0.2, high = 0.5, unit = "1", source = "x" }\n'
     'c_init = { low = 30.0, high = 120.0, unit = "um" }\n',
     "crack.c_init has unit 'um'; the schema's unit is 'm'"),
    ('[crack]\nmu_s = { low = 0.2, unit = "1" }\n', r"must be a table \{ low, high, unit"),
    ('[crack]\nmu_s = [0.2, 0.5]\n', "must be a table"),
    ('[crack]\nmu_s = { low = 0.2, high = 0.5, unit = "1", step = 0.1 }\n', "unknown key 'step'"),
    ('[crack]\nmu = { low = 0.2, high = 0.5, unit = "1" }\n', "unknown parameter 'crack.mu'"),
    ('mu_s = 0.2\n', "'mu_s' must be a section"),
    ('[crack\n', "is not valid TOML"),
])
def test_bad_range_files_are_one_line_errors(tmp_path, text, match):
    path = tmp_path / "ranges.toml"
    path.write_text(text)
    with pytest.raises(InputError, match=match) as info:
        read_ranges(path)
    assert len(str(info.value).splitlines()) == 1


def test_a_missing_range_file_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        read_ranges(tmp_path / "none.toml")
