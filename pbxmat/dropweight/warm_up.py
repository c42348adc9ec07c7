"""Compiling a drop-weight model's kernels on two cores when the kernel cache is cold
(docs/model.md, "Compiled kernels").

On an empty cache the first drop-weight evaluation compiles its kernels one after the other as
it reaches them, on one core: about 50 s for the column.  numba needs only the types of a
kernel's arguments to compile it, not a run of the kernels before it, and it loads from the
cache every kernel another process has compiled before it reaches it.  :func:`compile_kernels`
therefore starts two processes that compile the model's plan (:func:`compile_plan`), two lists
of steps, one per process, each step compiling some kernels for the types an evaluation calls
them with: for the column (``pbxmat.dropweight.column.compile_plan``) one process compiles
the material kernels the others call, the full update's Euler step and commit, and then the
time loop ``advance_column`` (whose own typing, lowering and LLVM passes, about a third of
that process's time, nobody can share), the other the hot spots
(``pbxmat.dropweight.points.compile_hot_spots``), what only the time loop calls, the stress
rate, the macro opening, the branch solve, the tablet's and the column's start, and then the
points' kernels along a compression ramp (``pbxmat.dropweight.points.compile_points``).  A
step that calls kernels of the other process's steps waits until they are done
(``CompileStep.after``), so no kernel of the plan compiles twice and what each process does
does not depend on which is faster; the r-z model's plan is its time loop in one process and
the hot spots, its start and the points in the other.  This process only waits and loads
the kernels from the cache afterwards.  Both write the same cache (numba writes each file
under a temporary name and renames it).  Afterwards every kernel of an evaluation loads from
the cache (``tests/test_warm_up.py`` checks that the steps compile the types an evaluation
calls, and each planned kernel once).

The compiled code is the same either way: the parallel compile changes how long the first run
waits, not what it computes.  Should a compiling process fail, the other stops waiting for
it, and the failed one's kernels compile later in this process, as without it.
"""

from __future__ import annotations

import functools
import multiprocessing
import os
import sys
import time
from ctypes import c_int
from multiprocessing.synchronize import Event
from typing import TextIO

from pbxmat.dropweight.points import compile_hot_spots, compile_points
from pbxmat.kernel_cache import CompileStep, record_loaded, was_loaded
from pbxmat.parameters import Parameters
from pbxmat.processes import start_child, usable_cores

Plan = tuple[tuple[CompileStep, ...], tuple[CompileStep, ...]]

#: how often a waiting compiling process looks whether the step it waits for is done or the
#: other process failed, and the command's process whether one of them ended [s]
_POLL_S = 0.05


def compile_plan(model: str, params: Parameters) -> Plan:
    """The two compiling processes' steps for the drop-weight ``model`` ("column" or "rz",
    also the name its kernels are recorded under, ``pbxmat.kernel_cache.record_loaded``): the
    model's own plan (``compile_plan`` of ``pbxmat.dropweight.column`` or
    ``pbxmat.dropweight.rz.model``, imported here only when used, as
    ``pbxmat.dropweight.run`` imports the r-z model), with the hot spots' kernels at the start
    of the second list (they call no model kernel) and the points' kernels at its end.  Every
    step a step waits for is one of the other list's (else it would wait for itself: a
    ValueError)."""
    if model == "column":
        from pbxmat.dropweight import column as module
    else:
        from pbxmat.dropweight.rz import model as module
    first, second = module.compile_plan(params)
    plan = (first, (CompileStep("hot spots", functools.partial(compile_hot_spots, params)),)
            + second + (CompileStep("points", functools.partial(compile_points, params)),))
    for own, other in (plan, plan[::-1]):
        names = {step.name for step in other}
        for step in own:
            if not set(step.after) <= names:
                raise ValueError(f"compile step {step.name!r} waits for "
                                 f"{sorted(set(step.after) - names)}, not steps of the other "
                                 "process")
    return plan


def _compile_part(model: str, params: Parameters, number: int, progress: list[c_int],
                  failed: Event, parent: int) -> None:
    """The compiling process ``number`` (0 or 1) of ``model``'s plan, which it builds itself
    (the waiting process builds nothing, and a spawned process needs only picklable
    arguments): run its steps in turn, each once the steps of the other process it waits for
    are done (``progress[k]``: how many steps of process k are done; or that process failed:
    then this one compiles what they would have), counting its own; with the signals of a child of
    ``parent`` (its pid; ``pbxmat.processes.start_child``: it ends on Ctrl-C, SIGTERM or
    SIGHUP of the waiting process, and with it).  A failure sets ``failed`` and ends it with
    exit code 1 and no traceback (its kernels then compile where they are first called, and
    what goes wrong is reported there)."""
    start_child(parent)
    try:
        plan = compile_plan(model, params)
        other = [step.name for step in plan[1 - number]]
        for count, step in enumerate(plan[number], 1):
            for name in step.after:
                while progress[1 - number].value <= other.index(name) and not failed.is_set():
                    time.sleep(_POLL_S)
            step.run()
            progress[number].value = count
    except Exception:
        failed.set()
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
    progress = [context.Value("i", 0, lock=False) for _ in range(2)]
    failed = context.Event()
    processes = [context.Process(target=_compile_part,
                                 args=(model, params, number, progress, failed, os.getpid()),
                                 daemon=True, name=f"pbxmat-compile-{model}-{number + 1}")
                 for number in range(2)]
    try:
        for process in processes:
            process.start()
        while any(process.is_alive() for process in processes):
            for process in processes:
                process.join(_POLL_S)
                if process.exitcode not in (None, 0):
                    failed.set()  # killed before it could say so: the other waits no more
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
