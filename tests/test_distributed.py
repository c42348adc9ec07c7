"""Distributed runs fail cleanly (criteria.executor): an address where nothing listens is one
line and exit 2 within seconds; a Dask LocalCluster gives the same bytes as the local pool; a
Dask worker killed during a run does not change the answer, and a task whose workers keep
dying stops the run with one line (loopback only, small runs)."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import dask
import pytest
from click.testing import CliRunner

import cli
from criteria.executor import open_executor
from pbxmat.errors import RunInterrupted
from pbxmat.journal import JOURNAL_FILE, count_records
from pbxmat.output import PARTIAL_SUFFIX, sibling
from pbxmat.parameters import shipped_file

ROOT = Path(__file__).resolve().parents[1]
# the v3 set: its crack ignites below 12 m/s within these 20 us (the v4 default's wall, after 40 us)
SEARCH = ["critical-velocity", "--cells", "4", "--duration", "20e-6", "--tol", "1",
          "--params", str(shipped_file("pbx_hmx95_v3.toml"))]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_scheduler_address_where_nothing_listens_fails_at_once(tmp_path):
    port = free_port()  # closed again: nothing listens there
    start = time.monotonic()
    done = subprocess.run([sys.executable, "-m", "cli", *SEARCH, "--scheduler",
                           f"tcp://127.0.0.1:{port}", "--out", str(tmp_path / "o")],
                          capture_output=True, text=True, cwd=ROOT, timeout=60)
    elapsed = time.monotonic() - start
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.strip() == (f"error: --scheduler tcp://127.0.0.1:{port}: no Dask "
                                   "scheduler answers there (Connection refused)")
    assert elapsed < 15.0, elapsed
    assert list(tmp_path.iterdir()) == []


@pytest.fixture(scope="module")
def pool_search(tmp_path_factory):
    out = tmp_path_factory.mktemp("pool") / "cv"
    done = CliRunner().invoke(cli.main, [*SEARCH, "--workers", "2", "--out", str(out)])
    assert done.exit_code == 0, done.output
    return out


def same_files(a: Path, b: Path) -> None:
    for name in ("evaluations.csv", "summary.json", "evaluations.png"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


def test_local_dask_and_two_pool_workers_write_the_same_bytes(tmp_path, pool_search):
    out = tmp_path / "cv"
    done = CliRunner().invoke(cli.main, [*SEARCH, "--workers", "2", "--scheduler",
                                         "local-dask", "--out", str(out)])
    assert done.exit_code == 0, done.output
    same_files(pool_search, out)


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs /proc")
def test_a_dask_worker_killed_during_the_run_does_not_change_the_answer(tmp_path, pool_search):
    out = tmp_path / "cv"
    proc = subprocess.Popen([sys.executable, "-m", "cli", *SEARCH, "--workers", "2",
                             "--scheduler", "local-dask", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, cwd=ROOT)
    journal = sibling(out, PARTIAL_SUFFIX) / JOURNAL_FILE
    deadline = time.monotonic() + 300.0
    while count_records(journal) < 1:  # the workers are running the search
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.02)
    children = set()
    for task in Path(f"/proc/{proc.pid}/task").iterdir():
        children |= {int(c) for c in (task / "children").read_text().split()}
    workers = [c for c in children  # the nannies' worker processes, not the resource tracker
               if b"spawn_main" in Path(f"/proc/{c}/cmdline").read_bytes()]
    assert len(workers) == 2, workers
    os.kill(workers[0], signal.SIGKILL)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert "Restarting worker" in err and "Traceback" not in err  # Dask's one log line
    same_files(pool_search, out)


def die(_: int) -> int:
    os._exit(1)  # the worker process ends in the middle of its task


def test_a_task_whose_workers_keep_dying_stops_the_run_with_one_line():
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}), \
            pytest.raises(RunInterrupted, match=r"Dask lost the workers of an evaluation "
                                                r"several times \(KilledWorker\)"), \
            open_executor("local-dask", 1) as executor:
        executor.map(die, [1])


def test_a_lost_scheduler_stops_the_run_with_one_line(monkeypatch):
    """A Dask scheduler and worker of their own (loopback); the scheduler is killed while the
    worker runs a task: the run stops (RunInterrupted, like Ctrl-C) instead of hanging."""
    monkeypatch.setattr("criteria.executor.DASK_CONNECT_TIMEOUT_S", 2.0)
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask_cli = [sys.executable, "-m", "distributed.cli"]
    scheduler = subprocess.Popen([*dask_cli[:2], f"{dask_cli[2]}.dask_scheduler", "--host",
                                  "127.0.0.1", "--port", str(port), "--no-dashboard"],
                                 stderr=subprocess.DEVNULL)
    worker = None
    try:
        deadline = time.monotonic() + 60
        while True:  # until the scheduler listens
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                assert time.monotonic() < deadline
                time.sleep(0.2)
        worker = subprocess.Popen([*dask_cli[:2], f"{dask_cli[2]}.dask_worker", address,
                                   "--nthreads", "1", "--no-dashboard"],
                                  stderr=subprocess.DEVNULL)
        killer = threading.Timer(3.0, scheduler.kill)  # while the task runs
        with pytest.raises(RunInterrupted, match=r"the connection to the Dask scheduler was "
                                                 r"lost \(FutureCancelledError\)"), \
                open_executor(address, 1) as executor:
            killer.start()
            executor.map(time.sleep, [60.0])
    finally:
        for proc in (scheduler, worker):
            if proc is not None:
                proc.kill()
                proc.wait()
