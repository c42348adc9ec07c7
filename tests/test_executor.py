"""The shared executor: order, failures, worker caps, scheduler addresses (criteria/executor.py)."""

import os

import pytest

from criteria.executor import (
    Outcome,
    check_scheduler,
    check_workers,
    open_executor,
    usable_cores,
)
from pbxmat.errors import InputError, SolverError


def square_after_pause(x: float) -> float:
    """Later items finish first, so an ordered result is not the completion order."""
    import time

    time.sleep(0.02 * (3 - x) if x < 3 else 0.0)
    return x * x


def fails_at_two(x: int) -> int:
    if x == 2:
        raise SolverError("CVODE: test failure", time_s=1e-6, point="F", variable="T_b")
    return x


def test_results_come_back_in_input_order_on_every_local_kind():
    items = [0, 1, 2, 3, 4]
    with open_executor(None, 1) as serial:
        expected = serial.map(square_after_pause, items)
    with open_executor(None, 2) as pool:
        assert pool.kind == "pool"
        assert pool.map(square_after_pause, items) == expected == [x * x for x in items]


def test_a_pool_outlives_the_thread_that_gave_it_its_first_task():
    """The workers are forked when the executor opens, not by the first caller's thread: a
    worker dies with the thread that forked it (PR_SET_PDEATHSIG), and callers hand tasks from
    threads of their own (the side-by-side local runs of pbxmat calibrate --targets)."""
    import threading

    with open_executor(None, 2) as pool:
        got = []
        caller = threading.Thread(target=lambda: got.append(pool.map(square_after_pause,
                                                                     [0, 1])))
        caller.start()
        caller.join()
        assert got == [[0, 1]]
        # the first caller's thread has ended; its tasks' workers are still there
        assert pool.map(square_after_pause, [2, 3, 4]) == [4, 9, 16]


def test_solver_failures_are_recorded_not_raised():
    with open_executor(None, 2) as pool:
        out = list(pool.outcomes(fails_at_two, [1, 2, 3]))
    assert [o.ok for o in out] == [True, False, True]
    assert out[0] == Outcome(1) and out[2] == Outcome(3)
    assert "point F" in out[1].error and "t = 1e-06 s" in out[1].error


def test_other_errors_propagate_from_a_worker():
    with pytest.raises(ZeroDivisionError), open_executor(None, 2) as pool:
        pool.map(lambda_free_division, [1, 0])


def lambda_free_division(x: int) -> float:
    return 1 / x


#: set by ``prepare`` in the parent; a forked worker sees the parent's value
PREPARED: list[int] = []


def prepare() -> None:
    PREPARED.append(os.getpid())


def prepared_by(_: int) -> list[int]:
    return list(PREPARED)


def test_prepare_runs_in_the_parent_before_the_pool_forks_and_the_workers_inherit_it():
    PREPARED.clear()
    with open_executor(None, 1, prepare=prepare) as ex:
        assert ex.map(prepared_by, [0]) == [[]]  # no pool, nothing to prepare
    with open_executor(None, 2, prepare=prepare) as ex:
        seen = ex.map(prepared_by, [0, 1, 2])
    assert PREPARED == [os.getpid()]  # once, here
    assert seen == [[os.getpid()]] * 3  # every worker started with it


def test_workers_are_capped_at_the_usable_cores_with_a_notice():
    cores = usable_cores()
    assert cores == len(os.sched_getaffinity(0))
    assert check_workers(1) == (1, None)
    n, notice = check_workers(1000)
    assert n == cores and "capped" in notice and "1000" in notice
    assert check_workers(1000, "tcp://10.0.0.1:8786") == (1000, None)  # the cluster decides
    for bad in (0, -1, 2.5, True):
        with pytest.raises(InputError, match="--workers"):
            check_workers(bad)


@pytest.mark.parametrize("bad", ["tcp://", "tcp://host", "tcp://host:0", "tcp://host:70000",
                                 "http://host:8786", "host:8786", "local"])
def test_bad_scheduler_addresses_are_refused(bad):
    with pytest.raises(InputError, match="--scheduler"):
        check_scheduler(bad)


def test_unreachable_scheduler_is_one_input_error(monkeypatch):
    monkeypatch.setattr("criteria.executor.DASK_CONNECT_TIMEOUT_S", 1.0)
    with pytest.raises(InputError, match="no Dask scheduler answers"), \
            open_executor("tcp://127.0.0.1:9", 1):
        pass
