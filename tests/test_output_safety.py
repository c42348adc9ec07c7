"""Output safety: no command deletes or replaces what it did not write, the output location is
checked and proved writable before any computation, and two runs never write one directory at
once.

The command-line cases run through click's CliRunner with ``cli.load_parameters`` replaced by a
tripwire: every command checks its ``--out`` before it loads the parameters, so a refused target
must never reach the tripwire (nothing computed, nothing written).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

import cli
import pbxmat.output as output
from pbxmat.errors import InputError
from pbxmat.output import MARKER, atomic_directory, prepare_output, read_marker

POINT = ["point", "--test", "uniaxial-stress", "--rate", "1000", "--strain", "0.05"]
CHEAP_POINT = ["point", "--test", "uniaxial-stress", "--rate", "1e4", "--strain", "0.005",
               "--n-out", "11", "--no-hotspots"]
DATA = str(Path(__file__).resolve().parents[1] / "data" / "calibration"
           / "synthetic_pbx_hmx95.csv")
#: every command that writes a directory, with valid arguments but for --out
COMMANDS = {
    "point": POINT,
    "dropweight": ["dropweight", "--velocity", "4.5", "--cells", "8", "--duration", "20e-6"],
    "sweep": ["sweep", "--velocities", "4,5", "--cells", "8", "--duration", "20e-6"],
    "critical-velocity": ["critical-velocity", "--cells", "8", "--duration", "20e-6"],
    "calibrate": ["calibrate", DATA, "--fit", "K0"],
}


class ComputationStarted(AssertionError):
    pass


@pytest.fixture
def tripwire(monkeypatch):
    def load_parameters(*args, **kwargs):
        raise ComputationStarted("the command began its work before refusing the output")

    monkeypatch.setattr(cli, "load_parameters", load_parameters)


def run(argv: list[str]):
    return CliRunner().invoke(cli.main, argv)


def one_error_line(result) -> str:
    assert result.exit_code == 2, (result.exit_code, result.output, result.exception)
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: --out "), lines
    return lines[0]


@pytest.mark.parametrize("command", COMMANDS)
def test_current_directory_is_refused_and_its_files_stay(tmp_path, monkeypatch, tripwire,
                                                         command):
    """The reproduction: `cd $d && pbxmat point ... --out .` left $d without precious.txt."""
    (tmp_path / "precious.txt").write_text("keep\n")
    monkeypatch.chdir(tmp_path)
    line = one_error_line(run([*COMMANDS[command], "--out", "."]))
    assert "the current directory is never an output directory" in line
    assert [p.name for p in tmp_path.iterdir()] == ["precious.txt"]
    assert (tmp_path / "precious.txt").read_text() == "keep\n"


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("target, why", [
    ("", "give the name of a new directory"),
    ("..", "a parent of the current directory"),
    ("/", "the filesystem root"),
    ("HOME", "the home directory"),
    ("users", "exists and holds files pbxmat did not write"),
])
def test_forbidden_and_foreign_targets_are_refused(tmp_path, monkeypatch, tripwire, command,
                                                   target, why):
    home, work = tmp_path / "home", tmp_path / "work"
    home.mkdir()
    (tmp_path / "users").mkdir()
    (tmp_path / "users" / "notes.txt").write_text("mine\n")
    work.mkdir(parents=True)
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.chdir(work)
    argv = {"HOME": str(home), "users": str(tmp_path / "users")}.get(target, target)
    line = one_error_line(run([*COMMANDS[command], "--out", argv]))
    assert why in line
    assert (tmp_path / "users" / "notes.txt").read_text() == "mine\n"
    assert [p.name for p in work.iterdir()] == []


@pytest.mark.parametrize("command", COMMANDS)
def test_path_under_a_regular_file_is_refused_at_once(tmp_path, monkeypatch, tripwire, command):
    """The reproduction: `touch afile && pbxmat point ... --out afile/o` failed only after the
    whole run."""
    monkeypatch.chdir(tmp_path)
    Path("afile").touch()
    line = one_error_line(run([*COMMANDS[command], "--out", "afile/o"]))
    assert "afile' is not a directory" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


def _deny_write(monkeypatch, denied: Path) -> None:
    """Make os.access report ``denied`` as not writable (the tests may run as root, for whom
    a mode of 0o555 changes nothing)."""
    real_access = os.access

    def access(path, mode, *args, **kwargs):
        if Path(path).resolve() == denied.resolve() and mode & os.W_OK:
            return False
        return real_access(path, mode, *args, **kwargs)

    monkeypatch.setattr(output.os, "access", access)


def test_unwritable_parent_and_read_only_target_are_refused(tmp_path, monkeypatch, tripwire):
    locked = tmp_path / "locked"
    locked.mkdir()
    _deny_write(monkeypatch, locked)
    line = one_error_line(run([*POINT, "--out", str(locked / "new" / "run")]))
    assert "is not writable" in line
    line = one_error_line(run([*POINT, "--out", str(locked)]))
    assert "exists and is read-only" in line
    assert list(locked.iterdir()) == []


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only directories")
def test_read_only_parent_for_real(tmp_path, tripwire):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    try:
        line = one_error_line(run([*POINT, "--out", str(locked / "run")]))
    finally:
        locked.chmod(0o755)
    assert "is not writable" in line


def test_overwrite_replaces_only_a_directory_pbxmat_wrote(tmp_path):
    out = tmp_path / "run"
    first = run([*CHEAP_POINT, "--out", str(out)])
    assert first.exit_code == 0, first.output
    marker = read_marker(out)
    assert marker["command"] == "pbxmat point"
    assert set(marker["files"]) == {p.name for p in out.iterdir()} - {MARKER}
    # again without --overwrite: refused, the run untouched
    before = (out / "history.csv").read_bytes()
    again = run([*CHEAP_POINT, "--out", str(out)])
    assert "holds an earlier pbxmat run" in one_error_line(again) and "--overwrite" in again.stderr
    assert (out / "history.csv").read_bytes() == before
    # with --overwrite: replaced, no temporary sibling left
    again = run([*CHEAP_POINT, "--out", str(out), "--overwrite"])
    assert again.exit_code == 0, again.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]
    assert (out / "history.csv").read_bytes() == before  # same input, same output
    # a file the user put into the run: --overwrite refuses, the file stays
    (out / "notes.txt").write_text("mine\n")
    line = one_error_line(run([*CHEAP_POINT, "--out", str(out), "--overwrite"]))
    assert "files pbxmat did not write ('notes.txt')" in line
    assert (out / "notes.txt").read_text() == "mine\n"


def test_overwrite_never_replaces_a_foreign_directory(tmp_path, tripwire):
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "data.csv").write_text("1,2\n")
    line = one_error_line(run([*POINT, "--out", str(foreign), "--overwrite"]))
    assert "pbxmat did not write" in line
    assert (foreign / "data.csv").read_text() == "1,2\n"


def test_an_empty_directory_may_be_the_target(tmp_path):
    out = tmp_path / "empty"
    out.mkdir()
    with atomic_directory(out, command="test") as tmp:
        (tmp / "a.txt").write_text("a")
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "a.txt"]
    assert json.loads((out / MARKER).read_text())["files"] == ["a.txt"]


def test_atomic_directory_never_removes_user_data_even_when_called_directly(tmp_path):
    foreign = tmp_path / "mine"
    (foreign / "sub").mkdir(parents=True)
    (foreign / "sub" / "keep.txt").write_text("keep")
    with pytest.raises(InputError, match="pbxmat did not write"), \
            atomic_directory(foreign, overwrite=True) as tmp:
        (tmp / "x").write_text("x")
    assert (foreign / "sub" / "keep.txt").read_text() == "keep"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine"]


def test_an_error_or_interrupt_in_the_block_leaves_nothing(tmp_path):
    for exc in (RuntimeError("boom"), KeyboardInterrupt()):
        with pytest.raises(type(exc)), atomic_directory(tmp_path / "run") as tmp:
            (tmp / "half.csv").write_text("1")
            raise exc
        assert list(tmp_path.iterdir()) == []


def test_a_failed_final_rename_leaves_no_temporary_and_restores_the_earlier_run(
        tmp_path, monkeypatch):
    out = tmp_path / "run"
    with atomic_directory(out, command="first") as tmp:
        (tmp / "result.txt").write_text("first")
    real_replace = os.replace

    def replace(src, dst):
        if Path(src).parent.name.endswith(output.PARTIAL_SUFFIX):  # the results' rename
            raise OSError(28, "No space left on device")
        return real_replace(src, dst)

    monkeypatch.setattr(output.os, "replace", replace)
    with pytest.raises(InputError, match="cannot write the results"), \
            atomic_directory(out, overwrite=True, command="second") as tmp:
        (tmp / "result.txt").write_text("second")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no temporary, no .old
    assert (out / "result.txt").read_text() == "first"
    assert read_marker(out)["command"] == "first"


def test_a_symbolic_link_target_is_refused(tmp_path):
    (tmp_path / "real").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "real")
    with pytest.raises(InputError, match="symbolic link"):
        prepare_output(tmp_path / "link")


def test_prepare_output_creates_nothing(tmp_path):
    target = tmp_path / "a" / "b" / "run"
    assert prepare_output(target) == target
    assert list(tmp_path.iterdir()) == []


# -- every output location is proved writable before any work (issue 24 item 2) ---------------

#: locations that refuse root as well as any user: a missing parent that cannot be created
#: (/proc), a read-only pseudo-filesystem, a directory root may not write in, a path under a
#: regular file, a name longer than NAME_MAX
UNWRITABLE = {
    "missing parent in /proc": ("/proc/pbxmat-nope/o",
                                "cannot write there ('/proc/pbxmat-nope': "),
    "read-only /proc/self": ("/proc/self/o", "'/proc/self' is not writable"),
    "read-only /sys": ("/sys/pbxmat-nope", "cannot write there ('/sys/.pbxmat-nope.pbxmat-lock"),
    "under a regular file": ("afile/o", "afile' is not a directory"),
    "name too long": ("x" * 300, "File name too long"),
}


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("where", UNWRITABLE)
def test_unwritable_locations_fail_at_once_for_every_user(tmp_path, monkeypatch, tripwire,
                                                          command, where):
    target, why = UNWRITABLE[where]
    if target.startswith("/") and not Path("/", target.split("/")[1]).exists():
        pytest.skip("needs /proc and /sys")
    monkeypatch.chdir(tmp_path)
    Path("afile").touch()
    start = time.monotonic()
    line = one_error_line(run([*COMMANDS[command], "--out", target]))
    assert time.monotonic() - start < 2.0
    assert why in line, line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


@pytest.mark.skipif(not Path("/proc/self").exists(), reason="needs /proc")
def test_the_reproduction_fails_in_under_2_s_instead_of_after_the_search(tmp_path):
    """`pbxmat critical-velocity --cells 20 --out /proc/pbxmat-nope/o` ran the whole 33 s
    search before it said it could not write; now it fails before the search, the start of the
    interpreter and the imports included."""
    start = time.monotonic()
    done = subprocess.run([sys.executable, "-m", "cli", "critical-velocity", "--cells", "20",
                           "--out", "/proc/pbxmat-nope/o"], capture_output=True, text=True,
                          cwd=Path(__file__).resolve().parents[1], timeout=60)
    elapsed = time.monotonic() - start
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr == ("error: --out '/proc/pbxmat-nope/o': cannot write there "
                           "('/proc/pbxmat-nope': No such file or directory)\n")
    assert elapsed < 2.0, elapsed


def test_parents_made_for_a_run_that_fails_are_removed_again(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    bad = run([*CHEAP_POINT, "-p", "crack.mu_s=9", "--out", "runs/a/b"])
    assert bad.exit_code == 2 and "crack.mu_s = 9.0 is out of range" in bad.stderr
    assert list(tmp_path.iterdir()) == []
    good = run([*CHEAP_POINT, "--out", "runs/a/b"])
    assert good.exit_code == 0, good.output
    assert [p.name for p in (tmp_path / "runs" / "a").iterdir()] == ["b"]  # nothing else


# -- two runs onto one --out at once (issue 24 item 4) -------------------------------------------

HOLDER = """
import sys, time
from pbxmat.output import claim_output
with claim_output(sys.argv[1], command="pbxmat holder"):
    print("claimed", flush=True)
    time.sleep(120)
"""


def hold(target: Path) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, "-c", HOLDER, str(target)], stdout=subprocess.PIPE,
                            text=True, cwd=Path(__file__).resolve().parents[1])
    assert proc.stdout.readline() == "claimed\n"
    return proc


def test_a_second_run_is_refused_naming_the_first_and_a_dead_ones_lock_is_taken_over(tmp_path):
    out = tmp_path / "run"
    holder = hold(out)
    try:
        with pytest.raises(InputError) as refused:
            with output.claim_output(out, command="pbxmat second"):
                pass
        assert str(refused.value).startswith(
            f"--out '{out}': another pbxmat run is writing there ('pbxmat holder', process "
            f"{holder.pid}, since ")
        assert str(refused.value).endswith("wait for it to end or name another directory")
    finally:
        holder.kill()  # kill -9: the lock file and the temporary directory stay behind
        holder.wait()
    lock = output.sibling(out, output.LOCK_SUFFIX)
    assert json.loads(lock.read_text())["pid"] == holder.pid  # stale: its process is dead
    with atomic_directory(out, command="pbxmat second") as tmp:
        (tmp / "result.txt").write_text("second")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]
    assert read_marker(out)["command"] == "pbxmat second"


def test_a_second_command_onto_a_running_ones_out_never_mixes_their_files(tmp_path):
    out = tmp_path / "sweep"
    first = subprocess.Popen([sys.executable, "-m", "cli", "sweep", "--velocities", "4,5",
                              "--cells", "8", "--duration", "20e-6", "--out", str(out)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             cwd=Path(__file__).resolve().parents[1])
    lock = output.sibling(out, output.LOCK_SUFFIX)
    deadline = time.monotonic() + 60
    while not (lock.exists() and lock.read_text()):
        assert first.poll() is None and time.monotonic() < deadline
        time.sleep(0.02)
    second = run([*CHEAP_POINT, "--out", str(out), "--overwrite"])
    line = one_error_line(second)
    assert f"another pbxmat run is writing there ('pbxmat sweep', process {first.pid}" in line
    assert first.wait(timeout=300) == 0, first.communicate()
    marker = read_marker(out)
    assert marker["command"] == "pbxmat sweep"
    assert sorted(marker["files"]) == sorted(p.name for p in out.iterdir() if p.name != MARKER)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep"]
