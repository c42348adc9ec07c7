"""The reproduction commands of issue 17 (items 3, 4, 6, 8): bounded inputs checked before the
run, no tracebacks, exit codes that mean one thing each, progress on the long commands, Ctrl-C.
"""

from __future__ import annotations

import importlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

import cli
from criteria.executor import usable_cores
from pbxmat.errors import InputError
from pbxmat.parameters import shipped_file

POINT = ["point", "--test", "uniaxial-stress", "--rate", "1000", "--strain", "0.05"]


def run(argv: list[str]):
    return CliRunner().invoke(cli.main, argv)


def error_line(result, status: int = 2) -> str:
    """The one ``error:`` line of a failed command (and nothing on stdout)."""
    assert result.exit_code == status, (result.exit_code, result.output, result.exception)
    assert result.stdout == "" and "Traceback" not in result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), lines
    return lines[0]


def test_unknown_command_or_option_is_one_line():
    line = error_line(run(["bogus"]))
    assert "No such command 'bogus'" in line and "critical-velocity" in line
    assert "No such option '--bogus'" in error_line(run(["--bogus"]))
    bare = run([])  # no command: the help
    assert "Commands:" in bare.output and "Traceback" not in bare.output


@pytest.mark.parametrize("argv, words", [
    ([*POINT[:3], "--rate", "1e-30", "--strain", "0.05", "--out", "x"],
     "allowed 0.0001 <= rate <= 1e+08"),
    ([*POINT, "--n-out", "2000000", "--out", "x"], "'--n-out'"),
    ([*POINT, "--rtol", "10", "--out", "x"], "'--rtol'"),
    ([*POINT, "--rtol", "nan", "--out", "x"], "'nan' is not a finite number"),
    (["critical-velocity", "--tol", "100"], "allowed 0.001 <= tol < high - low = 11"),
    (["critical-velocity", "--tol", "1e-9"], "allowed 0.001 <= tol"),
    (["critical-velocity", "--cells", "0"], "'--cells'"),
    (["critical-velocity", "--workers", "0"], "'--workers'"),
    (["critical-velocity", "--duration", "1"], "'--duration'"),
    (["dropweight", "--velocity", "51", "--out", "x"], "0<x<=50"),
    (["dropweight", "--velocity", "5", "--cells", "0", "--out", "x"], "'--cells'"),
    (["sweep", "--velocities", "4,,5", "--out", "x"], "item 2 is empty"),
    (["sweep", "--velocities", "4,60", "--out", "x"], "allowed 0 < v <= 50 [m/s]"),
    (["sweep", "--velocities", "4", "--cells", "0", "--out", "x"], "'--cells'"),
    (["calibrate", "d.csv", "--fit", "K0", "--out", "x", "--max-evals", "0"], "'--max-evals'"),
    (["critical-temperature", "--size", "1e-6", "-p", "reaction.Z=1e300"],
     "reaction.Z = 1e+300 is out of range: allowed 0 <= Z <= 1e+30 [1/s]"),
    (["critical-temperature", "--size", "5"], "'--size'"),
])
def test_out_of_range_input_is_one_line_before_any_work(tmp_path, monkeypatch, argv, words):
    """Each of these started work (or a progress line) before failing, or ran for ever."""
    monkeypatch.chdir(tmp_path)
    line = error_line(run(argv))
    assert words in line, line
    assert list(tmp_path.iterdir()) == []


def test_path_with_an_unphysical_stress_is_bad_input(tmp_path):
    """The reproduction: a --path CSV imposing 1e12 Pa ended in LinAlgError: Singular matrix."""
    csv = tmp_path / "p.csv"
    csv.write_text("time [s],stress_xx [Pa]\n0,0\n1e-5,1e12\n")
    line = error_line(run(["point", "--path", str(csv), "--out", str(tmp_path / "o")]))
    assert "allowed |stress_xx| <= 1e+10 [Pa]" in line


def test_a_singular_control_is_a_solver_failure_with_where_and_why(tmp_path):
    """Tension beyond what the cracked material carries: the control's tangent turns singular
    (before, an uncaught LinAlgError)."""
    csv = tmp_path / "p.csv"
    csv.write_text("time [s],stress_xx [Pa]\n0,0\n1e-5,1e10\n")
    line = error_line(run(["point", "--path", str(csv), "--no-hotspots", "--n-out", "11",
                           "--out", str(tmp_path / "o")]), status=3)
    assert "solver failed at point path, t = " in line and "tangent is singular" in line
    assert not (tmp_path / "o").exists()


def test_solver_failure_on_valid_input_exits_3(tmp_path):
    """A valid input the model cannot follow exits 3 with one line and writes nothing: 90 %
    confined compression in 9 ns (1e8 1/s) with the starting parameter set drives the state out
    of the model's range.  (The first reproduction, `--test hydrostatic --rate 1e5 --strain
    0.5`, exited 2; it left f_c's range after the void ignited, and runs since the porosity's
    floor no longer holds a compacted matrix beyond the Gurson surface.)"""
    out = tmp_path / "o"
    line = error_line(run(["point", "--test", "uniaxial-strain", "--rate", "1e8", "--strain",
                           "0.9", "--params", str(shipped_file("pbx_hmx95_literature.toml")),
                           "--out", str(out)]), status=3)
    assert line.startswith("error: solver failed at point uniaxial-strain, t = ")
    assert not out.exists()


def test_calibrate_with_no_evaluation_budget_is_refused_by_the_library_too():
    from pbxmat.calibration.fit import calibrate

    with pytest.raises(InputError, match="--max-evals = 0: allowed an integer >= 1"):
        calibrate(None, None, ["K0"], max_evaluations=0)


def test_workers_are_capped_at_the_usable_cores_with_a_notice(monkeypatch):
    """The reproduction: `--workers 1000` started a first round of 1000 simulations."""
    search = importlib.import_module("criteria.critical_velocity")
    seen = {}

    def stop(evaluate, low, high, tol, M_kg, *, workers=1, **kwargs):
        seen["workers"] = workers
        raise InputError("stopped before the search")

    monkeypatch.setattr(search, "critical_velocity", stop)
    result = run(["critical-velocity", "--workers", "1000"])
    assert result.exit_code == 2
    notice = f"notice: --workers 1000 capped at the {usable_cores()} usable cores of this machine"
    assert result.stderr.splitlines() == [notice, "error: stopped before the search"]
    assert seen["workers"] == usable_cores()


def test_dropweight_beyond_the_subcycle_limit_stops_with_a_solver_error(tmp_path):
    """The first reproduction, `dropweight --velocity 50 --cells 20`, ran for ever (its column
    asked for 3e11 material subcycles in one step); with the stiff plastic flow backward Euler it
    now runs.  The subcycle limit stays a guard: a material rate that forward Euler cannot follow
    in MAX_SUBSTEPS subcycles (a crack-speed lag of 1 ps) stops the run at once with a
    SolverError naming the cell, the time and the subcycles, and nothing written."""
    out = tmp_path / "dw"
    line = error_line(run(["dropweight", "--velocity", "4.5", "--cells", "20", "-p",
                           "crack.tau_rate=1e-12", "--out", str(out)]), status=3)
    assert "solver failed at point column cell " in line and "subcycles" in line
    time_s = float(line.split("t = ")[1].split(" s")[0])
    assert 0.0 <= time_s < 1e-6
    assert not out.exists()


def test_dropweight_shows_its_progress(tmp_path):
    """dropweight showed no progress for 10-13 s; here a short cheap column."""
    out = tmp_path / "dw"
    result = run(["dropweight", "--velocity", "12", "--cells", "8", "--duration", "3e-6",
                  "--no-points", "--out", str(out)])
    assert result.exit_code == 0, result.output
    lines = [line for line in result.stderr.splitlines() if line.startswith("dropweight ")]
    # not a terminal: one line at every tenth of the simulated time
    assert lines[0].startswith("dropweight 0.") and lines[-1].startswith("dropweight 3/3 us")
    assert 9 <= len(lines) <= 11
    assert "impact velocity      12 m/s" in result.stdout


def _children(pid: int) -> set[int]:
    found = set()
    for task in Path(f"/proc/{pid}/task").iterdir():
        found |= {int(c) for c in (task / "children").read_text().split()}
    return found


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs /proc")
def test_ctrl_c_prints_one_line_stops_the_workers_at_once_and_leaves_nothing(tmp_path):
    out = tmp_path / "cv"
    proc = subprocess.Popen([sys.executable, "-m", "cli", "critical-velocity", "--cells", "80",
                             "--duration", "300e-6", "--workers", "2", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, cwd=Path(__file__).resolve().parents[1])
    first = proc.stderr.readline()  # the first round has started
    assert first.startswith("critical velocity 0/"), first
    deadline = time.monotonic() + 30.0
    workers: set[int] = set()
    while len(workers) < 2 and time.monotonic() < deadline:
        workers = _children(proc.pid)
        time.sleep(0.05)
    assert len(workers) >= 2, workers
    time.sleep(0.5)  # the workers are inside their evaluations
    pressed = time.monotonic()
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C: the terminal signals the whole group
    _, err = proc.communicate(timeout=30)
    elapsed = time.monotonic() - pressed
    assert proc.returncode == 130
    assert err.strip().splitlines() == ["error: interrupted"]
    assert elapsed < 2.0, elapsed
    assert not any(Path(f"/proc/{w}").exists() for w in workers)
    assert list(tmp_path.iterdir()) == []
