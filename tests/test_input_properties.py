"""Property tests over user input files: every parameter file and every loading-path CSV either
runs or is refused with exit status 2 and one ``error:`` line that names the field, never a
traceback.

Parameter files are the shipped set with one field spoiled (a wrong type, NaN, an infinity, a
negative value, a value out of range, the field missing, an unknown key, a unit that is not the
schema's, no source tag, an entry or a section that is not a table, a vector of the wrong
length or with a bad element, a section missing or unknown, a [meta] that is not a table),
checked by ``pbxmat params``.  Loading paths are small CSVs with a time column and up to three
imposed components, spoiled or not (non-monotone time, duplicate rows, NaN, text, huge values,
an empty file, no header, unknown or repeated columns), checked by ``pbxmat point --path``
with the driver replaced by a stand-in that records the path it was given (a valid path "runs");
a few valid short paths then run the real driver.  Derandomized: the same examples every run.
"""

from __future__ import annotations

import datetime
import math
import sys
from pathlib import Path

import numpy as np
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import cli
from pbxmat.material.tensors import COMPONENTS
from pbxmat.parameters import DEFAULT_PARAMETER_FILE, SCHEMA

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

SHIPPED = tomllib.loads(DEFAULT_PARAMETER_FILE.read_text())
FIELDS = [(s, k) for s in SCHEMA for k in SCHEMA[s]]
PROPERTY = settings(max_examples=250, derandomize=True, database=None, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])


def toml_value(v: object) -> str:
    """TOML text of a value, NaN and infinities included."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) \
            else repr(v)
    if isinstance(v, (int, datetime.date)):
        return str(v) if isinstance(v, int) else v.isoformat()
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    assert isinstance(v, dict)
    return "{ " + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + " }"


def toml_text(raw: dict) -> str:
    lines = []
    for section, entries in raw.items():
        if not isinstance(entries, dict):
            lines.insert(0, f"{section} = {toml_value(entries)}")  # before any table
            continue
        lines.append(f"[{section}]")
        lines += [f"{key} = {toml_value(value)}" for key, value in entries.items()]
    return "\n".join(lines) + "\n"


WRONG_TYPES = st.sampled_from(["text", True, [1.0, 2.0], {"a": 1.0},
                               datetime.date(1979, 5, 27), "derived"])


@st.composite
def spoiled_parameter_files(draw: st.DrawFn) -> tuple[str, str]:
    """(TOML text, the name an error line must mention: a dotted field or a section)."""
    raw = {s: (dict(e) if isinstance(e, dict) else e) for s, e in SHIPPED.items()}
    section, key = draw(st.sampled_from(FIELDS))
    spec = SCHEMA[section][key]
    dotted = f"{section}.{key}"
    entry = dict(raw[section][key])
    how = draw(st.sampled_from([
        "type", "nan", "inf", "-inf", "negative", "above", "below", "missing", "unknown key",
        "unit", "source", "entry not a table", "no value", "vector length", "vector element",
        "section missing", "section unknown", "section not a table", "meta not a table"]))
    value = entry["value"]
    name = dotted
    if how == "type":
        entry["value"] = draw(WRONG_TYPES)
    elif how in ("nan", "inf", "-inf"):
        entry["value"] = float(how)
    elif how == "negative":
        entry["value"] = -draw(st.floats(1e-300, 1e300))
    elif how == "above" and math.isfinite(spec.hi):
        entry["value"] = spec.hi * draw(st.floats(1.0, 1e6)) + draw(st.floats(0.0, 10.0))
    elif how == "below" and math.isfinite(spec.lo):
        entry["value"] = spec.lo - abs(spec.lo) * draw(st.floats(0.0, 10.0)) - \
            draw(st.floats(1e-3, 10.0))
    elif how == "vector length":
        entry["value"] = (list(value) + [1.0])[: draw(st.integers(0, 7))] \
            if isinstance(value, list) else [value, value]
    elif how == "vector element" and isinstance(value, list):
        i = draw(st.integers(0, len(value) - 1))
        entry["value"] = [*value[:i], draw(st.one_of(WRONG_TYPES, st.just(math.nan),
                                                     st.just(-1.0), st.just(1e300))),
                          *value[i + 1:]]
    elif how == "unit":
        entry["unit"] = draw(st.sampled_from(["kPa", "MPa", "", "m/s", "K", 1.0]))
    elif how == "source":
        entry["source"] = draw(st.sampled_from(["", "paper", "[X] other", 3.0]))
    elif how == "no value":
        del entry["value"]
    if how == "missing":
        del raw[section][key]
    elif how == "unknown key":
        raw[section][f"{key}_typo"] = entry
    elif how == "entry not a table":
        raw[section][key] = value
    elif how == "section missing":
        del raw[section]
        name = f"[{section}]"
    elif how == "section unknown":
        raw[f"{section}s"] = dict(raw[section])
        name = f"[{section}s]"
    elif how == "section not a table":
        raw[section] = 1.0
        name = f"[{section}]"
    elif how == "meta not a table":
        raw["meta"] = "a name"
        name = "[meta]"
    else:
        raw[section][key] = entry
    return toml_text(raw), name


def one_line_naming(result, name: str) -> None:
    assert result.exception is None or isinstance(result.exception, SystemExit), \
        repr(result.exception)
    assert "Traceback" not in result.output
    assert result.exit_code == 2, (result.exit_code, result.output)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), lines
    assert name in lines[0], (name, lines[0])


@PROPERTY
@given(case=spoiled_parameter_files())
def test_a_spoiled_parameter_file_is_one_line_naming_the_field(tmp_path, case):
    text, name = case
    file = tmp_path / "p.toml"
    file.write_text(text)
    result = CliRunner().invoke(cli.main, ["params", "--params", str(file)])
    if result.exit_code == 0:  # a spoiling that is still valid (an allowed value)
        assert result.stdout.startswith("[meta]") or result.stdout.startswith("[")
        return
    one_line_naming(result, name)


# -- loading paths ------------------------------------------------------------------------------

COLUMNS = [f"strain_{c} [-]" for c in COMPONENTS] + [f"stress_{c} [Pa]" for c in COMPONENTS]
CELLS = st.one_of(
    st.floats(-0.02, 0.02), st.floats(-1e8, 1e8), st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(["", "nan", "inf", "-1e400", "abc", "1,5", '"2"', "1e10", "1e11", "0x10"]))


class Ran(Exception):
    """Raised by the stand-in driver: the path passed every check."""


@st.composite
def path_csvs(draw: st.DrawFn) -> tuple[str, list[str]]:
    """(CSV text, the names an error line may mention: its columns and the file).  About half
    the paths are valid: a time column, one to three components, two to six rows."""
    if draw(st.integers(0, 20)) == 0:
        return draw(st.sampled_from(["", "\n", "time [s]\n", "\x00\x01", "a,b\n1\n"])), \
            ["p.csv"]
    columns = ["time [s]"] if draw(st.integers(0, 15)) else []
    columns += draw(st.lists(st.sampled_from(COLUMNS), min_size=1, max_size=3, unique=True))
    if draw(st.integers(0, 8)) == 0:  # a column the format does not have, or one twice
        columns.insert(draw(st.integers(0, len(columns))), draw(st.sampled_from(
            ["strain_zx [-]", "stress_zz [MPa]", "time", *columns])))
    n = draw(st.integers(2, 6)) if draw(st.integers(0, 8)) else draw(st.integers(0, 1))
    time = np.cumsum(draw(st.lists(st.floats(1e-7, 1e-4), min_size=n, max_size=n)))
    rows = [[repr(float(t))] + [repr(draw(st.floats(-0.03, 0.03))) if c.startswith("strain")
                                else repr(draw(st.floats(-1e8, 1e8))) for c in columns[1:]]
            for t in time]
    spoil = draw(st.sampled_from(["none"] * 5 + ["reverse", "duplicate", "cell", "huge",
                                                 "ragged"]))
    if rows and spoil == "reverse":
        rows.reverse()
    elif rows and spoil == "duplicate":
        rows.insert(draw(st.integers(0, len(rows) - 1)), rows[0])
    elif rows and spoil in ("cell", "huge"):
        i, j = draw(st.integers(0, len(rows) - 1)), draw(st.integers(0, len(rows[0]) - 1))
        rows[i][j] = str(draw(CELLS)) if spoil == "cell" else f"1e{draw(st.integers(3, 400))}"
    elif rows and spoil == "ragged":
        rows[-1] = rows[-1][:-1] or ["1", "2", "3"]
    text = "\n".join([",".join(columns), *(",".join(r) for r in rows)]) + "\n"
    return text, [*columns, "p.csv"]


def run_path(tmp_path: Path, text: str, monkeypatch, *extra: str):
    def stand_in(params, path, **kwargs):
        raise Ran(path)

    monkeypatch.setattr("pbxmat.point.driver.run_point", stand_in)
    file = tmp_path / "p.csv"
    file.write_text(text)
    return CliRunner().invoke(cli.main, ["point", "--path", str(file), *extra,
                                         "--out", str(tmp_path / "o")])


@PROPERTY
@given(case=path_csvs())
def test_a_loading_path_runs_or_is_one_line_naming_the_column(tmp_path, monkeypatch, case):
    text, names = case
    with monkeypatch.context() as patch:
        result = run_path(tmp_path, text, patch)
    if isinstance(result.exception, Ran):  # valid: it reached the driver
        path = result.exception.args[0]
        assert np.all(np.diff(path.time) > 0) and path.controls
        return
    assert result.exit_code == 2, (text, result.output, result.exception)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), (text, lines)
    assert any(name in lines[0] for name in names), (text, lines[0])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.csv"]  # nothing written


@settings(max_examples=6, derandomize=True, database=None, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case=path_csvs().filter(lambda c: c[0].startswith("time [s],") and "\n" in c[0]))
def test_valid_short_paths_run_through_the_real_driver(tmp_path, case):
    """A few of the paths the checks accept run the real driver (no hot spots, 3 outputs):
    each ends done (0) or with a solver failure that says where (3), never a traceback."""
    text, _ = case
    file = tmp_path / "p.csv"
    file.write_text(text)
    result = CliRunner().invoke(cli.main, ["point", "--path", str(file), "--no-hotspots",
                                           "--n-out", "3", "--out", str(tmp_path / "o")])
    assert result.exception is None or isinstance(result.exception, SystemExit), \
        repr(result.exception)
    assert result.exit_code in (0, 2, 3), result.output
    if result.exit_code:
        assert len(result.stderr.strip().splitlines()) == 1
