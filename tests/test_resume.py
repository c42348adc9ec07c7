"""Resume instead of restart: each long command is stopped for real at a random finished
evaluation (SIGINT to its process group as a terminal's Ctrl-C, SIGTERM, kill -9 of the
command, kill -9 of a worker), then continued with --resume, and its outputs are compared byte
for byte with those of an uninterrupted run (the wall-time fields aside).  The journal keeps
the finished evaluations (pbxmat.journal) in the run's temporary directory beside --out.
"""

from __future__ import annotations

import os
import random
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

import cli
from criteria.sweep import SweepPoint
from pbxmat.journal import JOURNAL_FILE, count_records
from pbxmat.output import LOCK_SUFFIX, MARKER, PARTIAL_SUFFIX, sibling
from pbxmat.parameters import shipped_file

ROOT = Path(__file__).resolve().parents[1]
DATA = str(ROOT / "data" / "calibration" / "synthetic_pbx_hmx95.csv")
TINY = ["--cells", "4", "--duration", "20e-6"]
#: a search needs an ignition below 12 m/s within those 20 us: the v3 set's crack has one (the
#: v4 default first ignites by the wall, after 40 us even at 11 m/s)
IGNITING = ["--params", str(shipped_file("pbx_hmx95_v3.toml"))]
#: JSON fields that hold a wall-clock time (the one thing two identical runs differ in)
TIMED = re.compile(rb'^\s*"(wall_time_s|elapsed_s)": .*$\n?', re.MULTILINE)
#: the same in a printed table ("; 41 evaluations, 132 model runs, 1.3 s", "... 12.3 s")
TIMED_TEXT = re.compile(r"\d+(\.\d+)? s\b")


def journal_of(out: Path) -> Path:
    return sibling(out, PARTIAL_SUFFIX) / JOURNAL_FILE


def workers_of(pid: int) -> set[int]:
    """The worker processes forked by ``pid`` (its children with its command line)."""
    found = set()
    for task in Path(f"/proc/{pid}/task").iterdir():
        found |= {int(c) for c in (task / "children").read_text().split()}
    cmdline = Path(f"/proc/{pid}/cmdline").read_bytes()
    return {c for c in found if _cmdline(c) == cmdline}


def _cmdline(pid: int) -> bytes | None:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return None


def stop_after(argv: list[str], out: Path, k: int, how: str) -> subprocess.CompletedProcess:
    """Run ``pbxmat ARGV --out OUT`` in a subprocess and stop it once its journal holds ``k``
    finished evaluations: ``how`` is "SIGINT" (to the process group, as Ctrl-C), "SIGTERM"
    (to the command), "kill -9" (the command; its workers end with it) or "worker" (kill -9 of
    one worker process)."""
    proc = subprocess.Popen([sys.executable, "-m", "cli", *argv, "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, cwd=ROOT)
    deadline = time.monotonic() + 300.0
    while count_records(journal_of(out)) < k:
        assert proc.poll() is None, ("finished before it was stopped", proc.communicate())
        assert time.monotonic() < deadline
        time.sleep(0.01)
    workers = workers_of(proc.pid)
    if how == "SIGINT":
        os.killpg(proc.pid, signal.SIGINT)
    elif how == "SIGTERM":
        os.kill(proc.pid, signal.SIGTERM)
    elif how == "kill -9":
        os.kill(proc.pid, signal.SIGKILL)
    else:
        assert workers, "no worker process to kill"
        os.kill(min(workers), signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=120)
    if how == "kill -9":  # the workers end with the command (PR_SET_PDEATHSIG)
        deadline = time.monotonic() + 10.0
        while any(Path(f"/proc/{w}").exists() for w in workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not any(Path(f"/proc/{w}").exists() for w in workers)
    return subprocess.CompletedProcess(argv, proc.returncode, stdout, stderr)


def run(argv: list[str], out: Path, *extra: str):
    return CliRunner().invoke(cli.main, [*argv, "--out", str(out), *extra])


def assert_same_outputs(reference: Path, resumed: Path) -> None:
    names = sorted(p.name for p in reference.iterdir())
    assert sorted(p.name for p in resumed.iterdir()) == names
    for name in names:
        if name == MARKER:  # holds the date of the run
            continue
        a, b = (reference / name).read_bytes(), (resumed / name).read_bytes()
        if name.endswith(".json"):
            a, b = TIMED.sub(b"", a), TIMED.sub(b"", b)
        assert a == b, f"{name} differs"


def check_resume(tmp_path: Path, argv: list[str], k: int, how: str,
                 status: int = 0) -> None:
    """The whole check: reference run, stopped run, its journal and one line, refusals of a
    plain restart and of other inputs, --resume, byte-for-byte comparison, nothing left."""
    reference, out = tmp_path / "reference", tmp_path / "run"
    first = run(argv, reference)
    assert first.exit_code == status, (first.stderr.strip().splitlines()[-1:], first.exception)

    stopped = stop_after(argv, out, k, how)
    kept = count_records(journal_of(out))
    assert kept >= k
    assert not out.exists()
    if how == "kill -9":
        assert stopped.returncode == -signal.SIGKILL
    else:
        assert stopped.returncode == 130, stopped.stderr
        last = stopped.stderr.strip().splitlines()[-1]
        why = {"SIGINT": "interrupted", "SIGTERM": "stopped by SIGTERM",
               "worker": "a worker process died (killed, or out of memory)"}[how]
        assert last == (f"error: {why}; {kept} finished evaluations are kept in "
                        f"'{sibling(out, PARTIAL_SUFFIX)}': run the same command again with "
                        "--resume to continue"), last
        assert "Traceback" not in stopped.stderr

    # a plain restart is refused at once, naming both ways on
    again = run(argv, out)
    assert again.exit_code == 2 and again.stdout == ""
    assert again.stderr.strip() == (
        f"error: --out '{out}': an interrupted run left {kept} finished evaluations in "
        f"'{sibling(out, PARTIAL_SUFFIX)}'; add --resume to continue it, or --overwrite to "
        "discard them")
    # a journal of other inputs is refused, never mixed in, and stays
    other = run([*argv, "-p", "crack.mu_d=0.3"], out, "--resume")
    assert other.exit_code == 2 and len(other.stderr.strip().splitlines()) == 1
    assert "belongs to a run with other inputs (overrides " in other.stderr
    assert count_records(journal_of(out)) == kept

    resumed = run(argv, out, "--resume")
    assert resumed.exit_code == status, (resumed.stderr.strip().splitlines()[-1:],
                                         resumed.exception)
    expected = first.stdout.replace(str(reference), str(out))
    assert TIMED_TEXT.sub("", resumed.stdout) == TIMED_TEXT.sub("", expected)
    assert_same_outputs(reference, out)
    # the finished run removed its journal, temporary directory and lock
    assert sorted(p.name for p in tmp_path.iterdir()) == ["reference", "run"]
    assert not sibling(out, LOCK_SUFFIX).exists()


pytestmark = pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs /proc")


def test_sweep_resumes_after_ctrl_c(tmp_path):
    argv = ["sweep", "--velocities", "3,5,7,9", *TINY, "--workers", "2"]
    check_resume(tmp_path, argv, random.Random("sweep").randint(1, 3), "SIGINT")


def test_critical_velocity_resumes_after_sigterm(tmp_path):
    argv = ["critical-velocity", *TINY, *IGNITING, "--tol", "1", "--workers", "2"]
    check_resume(tmp_path, argv, random.Random("critical-velocity").randint(1, 5), "SIGTERM")


def test_critical_velocity_resumes_after_a_worker_was_killed(tmp_path):
    argv = ["critical-velocity", *TINY, *IGNITING, "--tol", "1", "--workers", "2"]
    check_resume(tmp_path, argv, random.Random("worker").randint(1, 5), "worker")


def test_campaign_resumes_after_kill_9(tmp_path):
    argv = ["campaign", "--design", "bruceton", "--shots", "5", "--start", "0.9", "--step",
            "0.1", "--replicates", "2", "--shot-counts", "3,5", *TINY, "--workers", "2"]
    # status 1: five shots this close to the threshold cannot identify sigma
    check_resume(tmp_path, argv, random.Random("campaign").randint(1, 8), "kill -9", status=1)


def test_sensitivity_resumes_after_ctrl_c(tmp_path):
    argv = ["sensitivity", "--vary", "crack.mu_s=0.2:0.5", "--vary",
            "friction.mu_wall=0.3:0.5", "--n", "2", "--quantity", "peak-T-crack@5", *TINY,
            "--workers", "2"]
    check_resume(tmp_path, argv, random.Random("sensitivity").randint(1, 5), "SIGINT")


def test_calibrate_resumes_after_sigterm(tmp_path):
    argv = ["calibrate", DATA, "--fit", "K0,sigma0", "--max-evals", "6"]
    # status 1: six evaluations are too few to converge; the outputs are written all the same
    check_resume(tmp_path, argv, random.Random("calibrate").randint(2, 30), "SIGTERM",
                 status=1)


def test_calibrate_to_targets_resumes_after_ctrl_c(tmp_path, tmp_path_factory):
    """Two local runs side by side on two workers, both recording into the journal."""
    inputs = tmp_path_factory.mktemp("inputs")
    (inputs / "targets.toml").write_text(
        '[targets.tensile]\nquantity = "tensile-strength"\n'
        'settings = { rate = 1.0e4, strain = 0.01, n_out = 21 }\nunit = "Pa"\n'
        'band = { low = 4.5e6, high = 6.0e6 }\nweight = 1.0\nsource = "[D] 3 p_spall"\n')
    (inputs / "levers.toml").write_text(
        '[eos]\np_spall = { low = 0.5e6, high = 5.0e6, unit = "Pa" }\n'
        '[friction]\nmu_wall = { low = 0.3, high = 0.5, unit = "1" }\n')
    argv = ["calibrate", "--targets", str(inputs / "targets.toml"), "--levers",
            str(inputs / "levers.toml"), "--n-design", "4", "--starts", "2", "--max-evals", "8",
            "--workers", "2", "-p", "crack.K0=1e8"]
    check_resume(tmp_path, argv, random.Random("targets").randint(2, 16), "SIGINT")


def test_a_journal_of_another_code_version_is_refused(tmp_path, monkeypatch):
    argv = ["sweep", "--velocities", "3,4", *TINY, "--workers", "1"]
    out = tmp_path / "run"
    real = SweepPoint.__call__

    def stop_at_the_second(self, v):
        if v == 4.0:
            raise KeyboardInterrupt
        return real(self, v)

    with monkeypatch.context() as patch:
        patch.setattr(SweepPoint, "__call__", stop_at_the_second)
        stopped = run(argv, out)
    assert stopped.exit_code == 130 and "1 finished evaluations are kept" in stopped.stderr
    monkeypatch.setattr("pbxmat.journal.code_version", lambda: "0123456789abcdef")
    refused = run(argv, out, "--resume")
    assert refused.exit_code == 2
    line = refused.stderr.strip()
    assert line.startswith("error: --resume: the journal in ") and "\n" not in line
    assert "was written by another version of the code" in line and "--overwrite" in line
    assert count_records(journal_of(out)) == 1
    # --overwrite discards it and starts again
    fresh = run(argv, out, "--overwrite")
    assert fresh.exit_code == 0, fresh.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]
