"""Where independent evaluations run: this process, a local process pool, or Dask distributed.

Every command that runs several drop-weight evaluations that do not depend on each other (the
rounds of the critical-velocity search, the velocities of a sweep, the shots of a grid campaign,
the replicates of a sequential campaign, the samples of a sensitivity study) hands them to one
:class:`Executor`.  The results come back in the order of the inputs, whichever worker computed
them, so a run gives the same output, bit for bit, on one core, on a process pool or on a Dask
cluster (the evaluations themselves are deterministic).

Kinds (``open_executor(scheduler, workers)``):

- ``scheduler=None, workers=1``: in this process, one after the other;
- ``scheduler=None, workers=k > 1``: a local process pool of k workers (``fork`` where the
  platform has it, so the workers start with the compiled kernels the parent loaded through
  ``prepare``); the workers ignore SIGINT, end with the parent (Linux) and are killed at once
  when the parent is interrupted; a worker that dies (killed, out of memory) stops the run
  with :class:`~pbxmat.errors.RunInterrupted`, never a hang;
- ``scheduler="local-dask"``: a Dask ``LocalCluster`` of k single-threaded worker processes;
- ``scheduler="tcp://HOST:PORT"``: the Dask scheduler at that address (its workers must be able
  to import pbxmat); an address where nothing listens is refused at once, one where nothing
  answers after DASK_CONNECT_TIMEOUT_S.  Dask runs again the tasks of a worker it lost; a task
  that lost its worker several times, or a lost scheduler, stops the run with
  :class:`~pbxmat.errors.RunInterrupted`.

``workers`` is capped at the cores this process may use (:func:`usable_cores`) for the local
kinds; :func:`check_workers` says so in one line.

With a :class:`pbxmat.journal.Journal` (``open_executor(journal=...)``) every evaluation is
memoised: one already in the journal is read back instead of computed, every new one is
recorded as it arrives, so that an interrupted run resumes where it stopped whatever algorithm
places its evaluations.
"""

from __future__ import annotations

import multiprocessing
import os
import socket
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import CancelledError, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from pbxmat.errors import InputError, RunInterrupted, SolverError
from pbxmat.processes import start_child, usable_cores

if TYPE_CHECKING:
    from pbxmat.journal import Journal

LOCAL_DASK = "local-dask"
#: seconds a connection to a Dask scheduler may take before the address counts as unreachable
DASK_CONNECT_TIMEOUT_S = 10.0


def check_workers(workers: int, scheduler: str | None = None) -> tuple[int, str | None]:
    """Validate ``workers`` (an integer >= 1) and cap it at :func:`usable_cores` for the local
    kinds.

    Returns
    -------
    (workers, notice)
        The number of workers to use and, when it was capped, a one-line notice for the user.

    Raises
    ------
    InputError
        ``workers`` is not an integer >= 1.
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"--workers = {workers!r}: allowed an integer >= 1")
    if scheduler is not None and scheduler != LOCAL_DASK:
        return workers, None  # a remote cluster has its own workers
    cores = usable_cores()
    if workers > cores:
        return cores, (f"notice: --workers {workers} capped at the {cores} usable cores of "
                       "this machine")
    return workers, None


def check_scheduler(scheduler: str | None) -> str | None:
    """Validate a ``--scheduler`` value: None, ``local-dask`` or ``tcp://HOST:PORT``."""
    if scheduler is None or scheduler == LOCAL_DASK:
        return scheduler
    host, sep, port = scheduler.removeprefix("tcp://").rpartition(":")
    if not (scheduler.startswith("tcp://") and sep and host and port.isdigit()
            and 0 < int(port) < 65536):
        raise InputError(f"--scheduler = {scheduler!r}: allowed 'local-dask' or "
                         "tcp://HOST:PORT (PORT 1-65535)")
    return scheduler


@dataclass(frozen=True)
class Outcome:
    """What one evaluation gave: its ``value``, or the ``error`` message of the solver failure
    that stopped it (``value`` is then None)."""

    value: Any = None
    error: str | None = None

    @property
    def ok(self) -> bool:
        return self.error is None


@dataclass(frozen=True)
class _Caught:
    """A picklable wrapper that turns a SolverError of ``fn`` into an Outcome."""

    fn: Callable[[Any], Any]

    def __call__(self, item: Any) -> Outcome:
        try:
            return Outcome(self.fn(item))
        except SolverError as exc:
            return Outcome(None, str(exc))


class Executor:
    """Runs a function over items, results in the order of the items (see the module docstring).

    Use :func:`open_executor`; ``kind`` is "serial", "pool" or "dask", ``workers`` the number of
    evaluations that run at once.
    """

    def __init__(self, kind: str, workers: int, pool: Any = None, client: Any = None,
                 cluster: Any = None, journal: Journal | None = None) -> None:
        self.kind = kind
        self.workers = workers
        self.journal = journal
        self._pool = pool
        self._client = client
        self._cluster = cluster

    def imap(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> Iterator[Any]:
        """``fn(item)`` for each item, yielded in the order of the items as soon as each is
        known (read back from the journal when it is there).  An exception of ``fn`` is raised
        here, at its item."""
        if self.journal is None:
            return self._compute(fn, list(items))
        return self.journal.imap(fn, items, self._compute)

    def _compute(self, fn: Callable[[Any], Any], items: list[Any]) -> Iterator[Any]:
        if self.kind == "serial":
            yield from map(fn, items)
        elif self.kind == "pool":
            try:  # a worker may die while it computes or between two batches
                futures = [self._pool.submit(fn, item) for item in items]
                for future in futures:
                    yield future.result()
            except BrokenProcessPool:
                raise RunInterrupted("a worker process died (killed, or out of "
                                     "memory)") from None
        else:
            yield from _dask_results(self._client.map(fn, items, pure=False))

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> list[Any]:
        """``[fn(item) for item in items]``, evaluated by the workers."""
        return list(self.imap(fn, items))

    def outcomes(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> Iterator[Outcome]:
        """Like :meth:`imap`, with each solver failure recorded in its Outcome instead of
        raised (a failed sample or shot is reported, not fatal)."""
        return self.imap(_Caught(fn), items)

    def close(self, interrupted: bool = False) -> None:
        """Release the workers; ``interrupted`` stops them at once (Ctrl-C)."""
        if self._pool is not None:
            if interrupted:  # at once: the running evaluations are lost either way
                for process in list(self._pool._processes.values()):  # kill_workers() in 3.14
                    process.kill()
            self._pool.shutdown(wait=True, cancel_futures=interrupted)
            self._pool = None
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None


def _dask_results(futures: list[Any]) -> Iterator[Any]:
    """The results of Dask futures in order; a task Dask gave up on after losing its worker
    again and again (KilledWorker), or a lost connection to the scheduler (its futures are
    cancelled), stops the run."""
    from distributed import KilledWorker
    from distributed.comm.core import CommClosedError

    for future in futures:
        try:
            value = future.result()
        except KilledWorker:
            raise RunInterrupted("Dask lost the workers of an evaluation several times "
                                 "(KilledWorker)") from None
        except (CancelledError, CommClosedError) as exc:
            raise RunInterrupted(f"the connection to the Dask scheduler was lost "
                                 f"({type(exc).__name__})") from None
        yield value


def _probe(scheduler: str) -> None:
    """Refuse at once an address where nothing listens (Dask would retry until its timeout)."""
    host, _, port = scheduler.removeprefix("tcp://").rpartition(":")
    try:
        socket.create_connection((host.strip("[]"), int(port)),
                                 timeout=DASK_CONNECT_TIMEOUT_S).close()
    except OSError as exc:
        raise InputError(f"--scheduler {scheduler}: no Dask scheduler answers there "
                         f"({exc.strerror or type(exc).__name__})") from None


def _dask_executor(scheduler: str, workers: int) -> Executor:
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:  # pragma: no cover - dask is a declared dependency
        raise InputError("--scheduler: dask[distributed] is not installed") from None
    if scheduler == LOCAL_DASK:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=":0")
        return Executor("dask", workers, client=Client(cluster), cluster=cluster)
    _probe(scheduler)
    try:
        client = Client(scheduler, timeout=DASK_CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError) as exc:
        raise InputError(f"--scheduler {scheduler}: no Dask scheduler answers there "
                         f"({type(exc).__name__})") from None
    n = len(client.scheduler_info().get("workers", {})) or 1
    return Executor("dask", n, client=client)


@contextmanager
def open_executor(scheduler: str | None = None, workers: int = 1,
                  prepare: Callable[[], Any] | None = None,
                  journal: Journal | None = None) -> Iterator[Executor]:
    """An :class:`Executor` for the ``with`` block (see the module docstring).

    Parameters
    ----------
    scheduler : None, "local-dask" or "tcp://HOST:PORT"
    workers : int
        Evaluations at once (local kinds), >= 1; use :func:`check_workers` first to cap it.
    prepare : callable, optional
        Called in this process just before a local pool forks its workers, which inherit what
        it loaded (``pbxmat.dropweight.run.load_kernels``: the compiled kernels, so that a cold
        cache is compiled once and not once per worker); not called for the other kinds.
    journal : pbxmat.journal.Journal, optional
        Memoise every evaluation in it (the module docstring).

    Raises
    ------
    InputError
        An invalid scheduler, or an address where no Dask scheduler answers.
    """
    scheduler = check_scheduler(scheduler)
    if scheduler is not None:
        executor = _dask_executor(scheduler, workers)
    elif workers > 1:
        methods = multiprocessing.get_all_start_methods()
        if prepare is not None and "fork" in methods:
            prepare()
        context = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
        pool = ProcessPoolExecutor(workers, mp_context=context, initializer=start_child,
                                   initargs=(os.getpid(),))
        # the first task forks the workers (all of them with fork): fork them here, in the
        # thread that opens the executor, because PR_SET_PDEATHSIG ends a worker with the
        # thread that forked it, and a caller's own short-lived thread (the side-by-side local
        # runs of a target calibration) would take the workers with it when it ends
        pool.submit(int).result()
        executor = Executor("pool", workers, pool=pool)
    else:
        executor = Executor("serial", 1)
    executor.journal = journal
    try:
        yield executor
    except BaseException:
        executor.close(interrupted=True)
        raise
    executor.close()

