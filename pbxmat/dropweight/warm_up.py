"""Compiling a drop-weight model's kernels on two cores when the kernel cache is cold
(docs/model.md, "Compiled kernels").

On an empty cache the first drop-weight evaluation compiles its kernels one after the other as
it reaches them, on one core: about 50 s for the column, of which its time loop
``advance_column`` with the kernels only it calls takes about 27 s, the tablet's and the
column's start about 11 s and the points' integration with its hot spots about 8 s (the r-z
model: about 62 s, its time loop ``advance`` 34 s, its start 16 s, the points 10 s).  A time
loop needs only the types of its arguments to compile, not a run of the kernels before it.
:func:`compile_kernels` therefore starts two processes: one compiles the model's time loop
(``pbxmat.dropweight.column.compile_time_loop``, ``pbxmat.dropweight.rz.model.
compile_time_loop``), the other the model's start kernels (``compile_start`` of the same
modules) and then the points' kernels along a compression ramp
(``pbxmat.dropweight.points.compile_points``); this process waits for both and loads the
kernels from the cache afterwards.  Both write the same cache (numba writes each file under a
temporary name and renames it); a kernel both of them reach before the other has written it
is compiled twice, once in vain.  Afterwards every kernel of an evaluation loads from the cache
(``tests/test_warm_up.py`` checks that the parts compile the types an evaluation calls).

The compiled code is the same either way: the parallel compile changes how long the first run
waits, not what it computes.  Should a compiling process fail, its kernels compile later in
this process, as without it.
"""

from __future__ import annotations

import functools
import multiprocessing
import os
import sys
import time
from collections.abc import Callable
from typing import TextIO

from pbxmat.dropweight.points import compile_points
from pbxmat.kernel_cache import record_loaded, was_loaded
from pbxmat.parameters import Parameters
from pbxmat.processes import start_child, usable_cores

Compile = Callable[[Parameters], None]


def model_compiles(model: str) -> tuple[Compile, Compile]:
    """The compile of the drop-weight ``model``'s time loop and of its start ("column" or "rz",
    also the name its kernels are recorded under, ``pbxmat.kernel_cache.record_loaded``).  The
    module is imported here, as ``pbxmat.dropweight.run`` imports the r-z model's: only when
    it is used."""
    if model == "column":
        from pbxmat.dropweight import column as module
    else:
        from pbxmat.dropweight.rz import model as module
    return module.compile_time_loop, module.compile_start


def _start_and_points(model: str, params: Parameters) -> None:
    """The model's start kernels, then the points' kernels."""
    model_compiles(model)[1](params)
    compile_points(params)


def _compile_part(part: Compile, params: Parameters, parent: int) -> None:
    """One compiling process: run ``part``, with the signals of a child of ``parent`` (its pid;
    ``pbxmat.processes.start_child``: it ends on Ctrl-C, SIGTERM or SIGHUP of the waiting
    process, and with it).  A failure ends it with exit code 1 and no traceback (its kernels
    then compile where they are first called, and what goes wrong is reported there)."""
    start_child(parent)
    try:
        part(params)
    except Exception:
        sys.exit(1)


def compile_kernels(params: Parameters, stream: TextIO | None = None,
                    model: str = "column") -> bool:
    """Compile the kernels of the drop-weight ``model`` ("column" or "rz") into the cache in two
    processes (module docstring) when the cache holds no record of them and this process may
    use two cores or more, and record them (``pbxmat.kernel_cache.record_loaded``); otherwise
    do nothing.  This process only waits, so that Ctrl-C (KeyboardInterrupt) stops it at once
    and never inside numba's compiler; it then ends the two.

    ``stream`` (e.g. sys.stderr) gets one line when the compile starts and one when it ends.
    Returns whether both processes compiled their part (False: nothing to do, or a process
    failed, whose kernels then compile where they are first called)."""
    if was_loaded(model) or usable_cores() < 2:
        return False
    start = time.perf_counter()
    if stream is not None:
        print("compiling the model's kernels in two processes (the first run of this version "
              "of pbxmat here; about 30 s, cached afterwards) ...", file=stream, flush=True)
    methods = multiprocessing.get_all_start_methods()
    context = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
    parts = {"time-loop": model_compiles(model)[0],
             "start-and-points": functools.partial(_start_and_points, model)}
    processes = [context.Process(target=_compile_part, args=(part, params, os.getpid()),
                                 daemon=True, name=f"pbxmat-compile-{model}-{name}")
                 for name, part in parts.items()]
    try:
        for process in processes:
            process.start()
        for process in processes:
            process.join()
    finally:
        for process in processes:
            if process.is_alive():
                process.terminate()
                process.join()
    if any(process.exitcode != 0 for process in processes):
        return False
    record_loaded(model)
    if stream is not None:
        print(f"kernels compiled in {time.perf_counter() - start:.0f} s", file=stream,
              flush=True)
    return True
