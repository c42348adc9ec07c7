"""Compiling the column model's kernels on two cores when the kernel cache is cold
(docs/model.md, "Compiled kernels").

On an empty cache the first drop-weight evaluation compiles its kernels one after the other as
it reaches them, on one core: about 50 s, of which the column's time loop ``advance_column``
with the kernels only it calls takes about 27 s, the tablet's and the column's start about 11 s
and the points' integration with its hot spots about 8 s.  The time loop needs only the types
of its arguments to compile, not a run of the kernels before it.  :func:`compile_kernels`
therefore starts a second process that compiles the time loop
(``pbxmat.dropweight.column.compile_time_loop``) while this one compiles the column's start
(``compile_start``) and the points' kernels along a compression ramp
(``pbxmat.dropweight.points.compile_points``), and waits for it.  Both write the same cache
(numba writes each file under a temporary name and renames it); a kernel both of them reach
before the other has written it is compiled twice, once in vain.  Afterwards every kernel of an
evaluation loads from the cache (``tests/test_warm_up.py`` checks that the two parts compile
the types an evaluation calls).

The compiled code is the same either way: the parallel compile changes how long the first run
waits, not what it computes.  Should the second process fail, its kernels compile later in this
process, as without it.
"""

from __future__ import annotations

import multiprocessing
import signal
import sys
import time
from typing import TextIO

from pbxmat.cores import usable_cores
from pbxmat.dropweight.column import compile_start, compile_time_loop
from pbxmat.dropweight.points import compile_points
from pbxmat.kernel_cache import record_loaded, was_loaded
from pbxmat.parameters import Parameters

#: the name the column model's kernels are recorded under in the cache
#: (``pbxmat.kernel_cache.record_loaded``)
COLUMN_KERNELS = "column"


def _second_process(params: Parameters) -> None:
    """The second process: compile the time loop; an interrupt is the first process's to handle
    (it ends this one), and a failure ends it with exit code 1 and no traceback (the first
    process then compiles the time loop itself and reports what goes wrong there)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        compile_time_loop(params)
    except Exception:
        sys.exit(1)


def compile_kernels(params: Parameters, stream: TextIO | None = None) -> bool:
    """Compile the column model's kernels into the cache in two processes (module docstring)
    when the cache holds no record of them and this process may use two cores or more, and
    record them (``pbxmat.kernel_cache.record_loaded``); otherwise do nothing.

    ``stream`` (e.g. sys.stderr) gets one line when the compile starts and one when it ends.
    Returns whether both processes compiled their part (False: nothing to do, or the second
    process failed, whose kernels then compile where they are first called)."""
    if was_loaded(COLUMN_KERNELS) or usable_cores() < 2:
        return False
    start = time.perf_counter()
    if stream is not None:
        print("compiling the model's kernels in two processes (the first run of this version "
              "of pbxmat here; about 30 s, cached afterwards) ...", file=stream, flush=True)
    methods = multiprocessing.get_all_start_methods()
    context = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
    second = context.Process(target=_second_process, args=(params,), daemon=True,
                             name="pbxmat-compile-time-loop")
    second.start()
    try:
        compile_start(params)
        compile_points(params)
        second.join()
    finally:
        if second.is_alive():
            second.terminate()
            second.join()
    if second.exitcode != 0:
        return False
    record_loaded(COLUMN_KERNELS)
    if stream is not None:
        print(f"kernels compiled in {time.perf_counter() - start:.0f} s", file=stream,
              flush=True)
    return True
