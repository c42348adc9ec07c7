"""`pbxmat calibrate --targets` end to end on a tiny targets file of cheap targets (the real
material-point driver): its outputs, the same calibration.csv on one worker and on two, the
--overwrite rule, and bad input in one line with exit status 2 and nothing written."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner

from cli import main
from criteria.calibration.targets import load_targets
from criteria.executor import Outcome
from pbxmat.parameters import load_parameters

TARGETS = """
[meta]
name = "tiny"

[targets.tensile]
quantity = "tensile-strength"
settings = { rate = 1.0e4, strain = 0.01, n_out = 21 }
unit = "Pa"
band = { low = 4.5e6, high = 6.0e6 }
weight = 1.0
source = "[D] closed form: 3 p_spall"

[targets.quiet]
quantity = "point-ignition"
settings = { test = "uniaxial-stress", rate = 1.0e4, strain = 0.005, n_out = 21 }
expect = "no-ignition"
weight = 1.0
source = "[D] a short test"
"""

LEVERS = """
[eos]
p_spall = { low = 0.5e6, high = 5.0e6, unit = "Pa", source = "[C] test" }
[crack]
mu_s = { low = 0.2, high = 0.7, unit = "1" }
mu_d = { low = 0.1, high = "crack.mu_s", unit = "1" }
"""

#: cracks that cannot grow: the tension peak is then 3 p_spall, whatever the shipped set
FIXED = ["-p", "crack.K0=1e8"]
SMALL = ["--n-design", "4", "--starts", "1", "--max-evals", "12", "--cells", "8"]


@pytest.fixture
def files(tmp_path: Path) -> tuple[Path, Path]:
    (tmp_path / "targets.toml").write_text(TARGETS)
    (tmp_path / "levers.toml").write_text(LEVERS)
    return tmp_path / "targets.toml", tmp_path / "levers.toml"


def run(files, out: Path, *extra: str):
    targets, levers = files
    return CliRunner().invoke(main, ["calibrate", "--targets", str(targets), "--levers",
                                     str(levers), "--out", str(out), *SMALL, *FIXED, *extra])


def test_a_tiny_calibration_writes_every_output_the_same_on_one_and_two_workers(files,
                                                                                tmp_path):
    one = run(files, tmp_path / "one", "--workers", "1", "--json")
    assert one.exit_code == 0, one.output
    report = json.loads(one.stdout)
    out = tmp_path / "one"
    assert {p.name for p in out.iterdir()} == {"calibration.csv", "report.json", "score.png",
                                              "calibrated.toml", ".pbxmat-run"}
    assert report == json.loads((out / "report.json").read_text())
    # p_spall of the best set makes the tension peak 3 p_spall inside 4.5-6 MPa
    assert report["targets"]["tensile"]["holds"] and report["targets"]["quiet"]["holds"]
    assert report["score"] == 0.0 and report["misses"] == []
    assert 1.5e6 <= report["moved"]["eos.p_spall"]["value"] <= 2.0e6
    assert report["targets"]["tensile"]["value"] == pytest.approx(
        3.0 * report["moved"]["eos.p_spall"]["value"], rel=1e-4)
    table = pd.read_csv(out / "calibration.csv")
    assert list(table.columns[:8]) == ["candidate", "phase", "complete", "score",
                                       "stage_a_score", "eos.p_spall [Pa]", "crack.mu_s [1]",
                                       "crack.mu_d [1]"]
    # cheap targets only: every candidate is complete after stage A
    assert (table["stage_a_score"] == table["score"]).all()
    assert {"tensile [Pa]", "tensile violation", "quiet", "quiet violation"} <= set(table)
    assert len(table) == report["search"]["candidates"] and table["complete"].all()
    assert (table["crack.mu_d [1]"] <= table["crack.mu_s [1]"]).all()
    assert table["score"].min() == report["score"]
    # calibrated.toml loads, and every moved value says [C] with its targets
    calibrated = load_parameters(out / "calibrated.toml")
    for name, moved in report["moved"].items():
        assert calibrated.get(name) == moved["value"]
        assert calibrated.source(name).startswith("[C] calibrated by pbxmat calibrate "
                                                  "--targets targets.toml")
        assert "targets tensile, quiet" in calibrated.source(name)
    assert calibrated.crack.K0 == 1e8  # the override is part of the starting set
    # the same seed gives the same table on two workers
    two = run(files, tmp_path / "two", "--workers", "2")
    assert two.exit_code == 0, two.output
    assert (tmp_path / "two" / "calibration.csv").read_bytes() == \
        (out / "calibration.csv").read_bytes()
    assert "score 0" in two.stdout and "wrote" in two.stdout
    # the directory of an earlier run is replaced only with --overwrite
    again = run(files, out, "--workers", "1")
    assert again.exit_code == 2 and "--overwrite" in again.output
    assert run(files, out, "--workers", "1", "--overwrite").exit_code == 0


@pytest.mark.parametrize(("args", "targets", "levers", "message"), [
    ([], TARGETS.replace('quantity = "tensile-strength"', 'quantity = "tensile"'), LEVERS,
     "targets.toml: [targets.tensile]: quantity = 'tensile'; allowed critical-velocity"),
    ([], TARGETS.replace("strain = 0.01, n_out", "strain = 2.0, n_out"), LEVERS,
     "settings.strain = 2.0; allowed 0 < strain < 1 [-]"),
    ([], TARGETS, LEVERS.replace('high = "crack.mu_s"', 'high = "crack.mu"'),
     "'crack.mu' is not another lever of the file"),
    ([], TARGETS, LEVERS.replace("high = 5.0e6", "high = 5.0e11"),
     "eos.p_spall = 500000000000.0 is out of range"),
    (["--n-design", "6"], TARGETS, LEVERS, "--n-design = 6; allowed a power of two"),
    (["--fit", "sigma0"], TARGETS, LEVERS, "--fit: only with DATA, not with --targets"),
    (["--n-out", "20"], TARGETS, LEVERS, "--n-out: only with DATA, not with --targets"),
    (["--scheduler", "tcp://nowhere"], TARGETS, LEVERS, "--scheduler = 'tcp://nowhere'"),
])
def test_bad_input_is_one_line_exit_2_and_nothing_written(tmp_path, args, targets, levers,
                                                          message):
    (tmp_path / "targets.toml").write_text(targets)
    (tmp_path / "levers.toml").write_text(levers)
    result = CliRunner().invoke(main, ["calibrate", "--targets", str(tmp_path / "targets.toml"),
                                       "--levers", str(tmp_path / "levers.toml"),
                                       "--out", str(tmp_path / "out"), *SMALL[:2], *args])
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0], lines
    assert sorted(p.name for p in tmp_path.iterdir()) == ["levers.toml", "targets.toml"]


@pytest.mark.parametrize(("argv", "message"), [
    (["calibrate", "--out", "o"], "give either DATA (curve fitting, with --fit) or --targets"),
    (["calibrate", "d.csv", "--targets", "t.toml", "--out", "o"], "give either DATA"),
    (["calibrate", "d.csv", "--out", "o"], "--fit: required with DATA"),
    (["calibrate", "d.csv", "--fit", "K0", "--levers", "l.toml", "--out", "o"],
     "--levers: only with --targets, not with DATA"),
    (["calibrate", "d.csv", "--fit", "K0", "--cells", "80", "--out", "o"],
     "--cells: only with --targets, not with DATA"),
    (["calibrate", "--targets", "t.toml", "--out", "o"], "--levers: required with --targets"),
])
def test_the_two_modes_are_exclusive(tmp_path, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(main, argv)
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], lines
    assert list(tmp_path.iterdir()) == []


def test_the_search_targets_read_what_the_critical_velocity_command_prints(tmp_path):
    """The medium targets measure a search made by the code of `pbxmat critical-velocity
    --workers 1` (a small column: 8 cells, 100 us, tol 1 m/s)."""
    text = """
[targets.vc]
quantity = "critical-velocity"
settings = { tol = 1.0 }
unit = "m/s"
band = { low = 4.0, high = 4.5 }
weight = 1.0
source = "[P] paper"

[targets.first]
quantity = "first-ignition"
settings = { tol = 1.0 }
expect = { line = "L2", mechanism = "crack" }
weight = 1.0
source = "[P] paper"

[targets.delay]
quantity = "ignition-time"
settings = { tol = 1.0 }
unit = "s"
band = { low = 60.0e-6, high = 150.0e-6 }
weight = 1.0
source = "[L] Bowden & Gurton"
"""
    (tmp_path / "t.toml").write_text(text)
    targets = load_targets(tmp_path / "t.toml", cells=8, duration_s=100e-6)
    (search,) = targets.experiments()
    record = search(load_parameters())
    got = {t.name: t.assess({search: Outcome(record)})
           for t in targets.targets}
    result = CliRunner().invoke(main, ["critical-velocity", "--workers", "1", "--cells", "8",
                                       "--duration", "1e-4", "--tol", "1", "--json"])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert got["vc"].value == summary["critical_velocity_m_s"]
    high = next(e for e in summary["evaluations"]
                if e["velocity_m_s"] == summary["bracket_m_s"][1])
    assert got["delay"].value == high["ignition_time_s"]
    point, mechanism = summary["first_ignition_point"], summary["mechanism"]
    assert got["first"].text.startswith(f"{point} {mechanism} ")
    expected = ((point not in ("E", "F", "G")) + (mechanism != "crack")) / 2
    assert got["first"].violation == expected
