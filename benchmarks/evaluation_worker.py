"""Timing worker: one drop-weight evaluation, timed by parts, in whichever pbxmat it runs under.

The benchmarks (``benchmarks/dropweight.py``, ``benchmarks/critical_velocity.py``) start this
file by its path with the python of each environment they compare (the current checkout and a
baseline commit installed in a second venv), so both environments run the SAME timing code.  It
uses only the API the versions share: ``pbxmat.parameters.load_parameters`` and
``criteria.dropweight.DropWeightEvaluator.from_parameters(params, cells=, duration_s=)``, called
with a velocity as the critical-velocity search calls it.  The parts are timed by wrapping the
module-level functions the evaluation calls:

- ``column``: ``pbxmat.dropweight.run.simulate_column`` (the reduced-order column);
- ``histories``: ``pbxmat.dropweight.run.extract_point_histories``;
- ``points``: ``pbxmat.dropweight.run.integrate_points`` (driver of points A-G with their hot
  spots), of which ``hotspots`` is ``pbxmat.point.driver.solve_point_hotspots``;
  ``mechanics = points - hotspots`` (the point integration, its history tables, any burn run);
- ``verdict``: ``criteria.dropweight.evaluation_of_run``;
- ``total``: the whole call; ``rest = total - column - histories - points - verdict``;
  ``total_cpu``: the CPU time of this process over the call (``time.process_time``: what a
  machine shared with other jobs disturbs least), and ``cpu_<part>`` each part's CPU time.

Usage: ``python evaluation_worker.py [PARAMETER_FILE]`` (default: the environment's shipped
parameters).  Protocol: the worker imports pbxmat, then answers one JSON line per request line
on its original stdout (the libraries' own output, C-level included, goes to stderr):

    {"import_s": ..., "root": "..."}                                  on start
    {"velocity": 4.5, "cells": 40, "duration_s": 3e-4}  ->  {"total": ..., "column": ..., ...,
                                                             "column_steps": ..., "outcome": ...}
    {"load_kernels": true}  ->  {"load_kernels_s": ..., "load_kernels_cpu": ...}

(``pbxmat.dropweight.run.load_kernels``: what the commands run before their pools fork, the
first run's compile on a cold cache.)

Wall times [s] by ``time.perf_counter``.  Run it from a neutral directory so that the current
directory does not shadow the package of the environment.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Callable
from typing import Any


def _protocol_stream() -> Any:
    """The original stdout as the answer stream; fd 1 from now on writes to stderr."""
    answers = os.fdopen(os.dup(1), "w", buffering=1)
    sys.stdout.flush()
    os.dup2(2, 1)
    return answers


class Stopwatch:
    """Accumulated wall time and call count of wrapped module attributes, by part name."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self.cpu_seconds: dict[str, float] = {}
        self.calls: dict[str, int] = {}
        self.last: dict[str, Any] = {}

    def wrap(self, module: Any, attribute: str, part: str) -> None:
        """Replace ``module.attribute`` by a timed call of the original."""
        original: Callable[..., Any] = getattr(module, attribute)

        def timed(*args: Any, **kwargs: Any) -> Any:
            start, cpu = time.perf_counter(), time.process_time()
            try:
                self.last[part] = original(*args, **kwargs)
                return self.last[part]
            finally:
                self.seconds[part] = self.seconds.get(part, 0.0) + time.perf_counter() - start
                self.cpu_seconds[part] = (self.cpu_seconds.get(part, 0.0) + time.process_time()
                                          - cpu)
                self.calls[part] = self.calls.get(part, 0) + 1

        setattr(module, attribute, timed)

    def reset(self) -> None:
        self.seconds.clear()
        self.cpu_seconds.clear()
        self.calls.clear()
        self.last.clear()


def main() -> None:
    answers = _protocol_stream()
    start = time.perf_counter()
    import criteria.dropweight
    import pbxmat.dropweight.run
    import pbxmat.point.driver
    from pbxmat.parameters import load_parameters

    import_s = time.perf_counter() - start
    watch = Stopwatch()
    watch.wrap(pbxmat.dropweight.run, "simulate_column", "column")
    watch.wrap(pbxmat.dropweight.run, "extract_point_histories", "histories")
    watch.wrap(pbxmat.dropweight.run, "integrate_points", "points")
    watch.wrap(pbxmat.point.driver, "solve_point_hotspots", "hotspots")
    watch.wrap(criteria.dropweight, "evaluation_of_run", "verdict")
    params = load_parameters(sys.argv[1] if len(sys.argv) > 1 else None)
    root = os.path.dirname(os.path.dirname(os.path.abspath(pbxmat.__file__)))
    answers.write(json.dumps({"import_s": import_s, "root": root}) + "\n")
    for line in sys.stdin:
        request = json.loads(line)
        if request.get("load_kernels"):
            start, cpu = time.perf_counter(), time.process_time()
            pbxmat.dropweight.run.load_kernels(params)
            answers.write(json.dumps({"load_kernels_s": time.perf_counter() - start,
                                      "load_kernels_cpu": time.process_time() - cpu}) + "\n")
            continue
        evaluator = criteria.dropweight.DropWeightEvaluator.from_parameters(
            params, cells=int(request["cells"]), duration_s=float(request["duration_s"]))
        watch.reset()
        start, cpu = time.perf_counter(), time.process_time()
        evaluation = evaluator(float(request["velocity"]))
        total = time.perf_counter() - start
        total_cpu = time.process_time() - cpu
        missing = {"column", "histories", "points", "hotspots", "verdict"} - set(watch.calls)
        if missing:  # the evaluation no longer goes through a wrapped function: no valid split
            raise RuntimeError(f"parts not called: {sorted(missing)} ({root})")
        parts = dict(watch.seconds)
        parts["mechanics"] = parts["points"] - parts["hotspots"]
        parts["rest"] = total - sum(parts[p] for p in ("column", "histories", "points",
                                                       "verdict"))
        cpu_parts = dict(watch.cpu_seconds)
        cpu_parts["mechanics"] = cpu_parts["points"] - cpu_parts["hotspots"]
        cpu_parts["rest"] = total_cpu - sum(cpu_parts[p] for p in ("column", "histories",
                                                                   "points", "verdict"))
        parts.update({f"cpu_{p}": v for p, v in cpu_parts.items()})
        answers.write(json.dumps({
            "total": total, "total_cpu": total_cpu, **parts,
            "column_steps": int(watch.last["column"].steps),
            "hotspot_solves": watch.calls["hotspots"], "outcome": evaluation.describe()}) + "\n")


if __name__ == "__main__":
    main()
