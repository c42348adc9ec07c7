"""Where a cold compile of the numba kernels goes: per kernel, per LLVM library and per stage,
over one drop-weight evaluation (docs/model.md, "Compiled kernels").

Run in a fresh process with the kernel cache on an empty temporary directory, it times every
compile of one ``DropWeightEvaluator`` call (the evaluation of the critical-velocity search)
with the CPU time of the process (``time.process_time``: what a shared machine disturbs least):

1. **kernels**: each numba dispatcher's compile time exclusive of the kernels it compiles in
   turn (numba's ``numba:compile`` events), and its specialisations (a kernel compiled for
   several argument types is listed with each);
2. **libraries**: per LLVM library (one per compiled kernel and type), the CPU time of its final
   optimisation (with the libraries it links) and of its machine code, its defined functions
   and the size of its IR; the sum of the sizes against the largest shows what linking repeats;
   and how many libraries hold numba's string formatting (the shape message of an array
   assigned to a slice, which pbxmat.array_copy avoids);
3. **stages**: typing, lowering, numba's Python wrappers, per-function and final optimisation,
   code generation, cache writes.

The stages and libraries are timed by wrapping numba's own methods (numba.core.codegen,
numba.core.typed_passes, numba.core.lowering), which is a benchmark's business only.

Usage::

    python benchmarks/compile_profile.py [--cells 40] [--velocity 4.5] [--top 15]
"""

from __future__ import annotations

import argparse
import collections
import os
import subprocess
import sys
import tempfile
import time
from typing import Any

_STACK: list[list[Any]] = []
_KERNELS: list[tuple[str, str, float]] = []
_STAGES: dict[str, float] = collections.defaultdict(float)
_STAGE_STACK: list[float] = []
_LIBRARIES: list[tuple[str, float, float, int, int]] = []
_STRING_LIBRARIES: list[str] = []


def _listen() -> None:
    from numba.core import event

    class Kernels(event.Listener):
        def on_start(self, ev: Any) -> None:
            _STACK.append([ev.data["dispatcher"], ev.data["args"], time.process_time(), 0.0])

        def on_end(self, ev: Any) -> None:
            dispatcher, args, start, inner = _STACK.pop()
            spent = time.process_time() - start
            if _STACK:
                _STACK[-1][3] += spent
            func = dispatcher.py_func
            _KERNELS.append((f"{func.__module__}.{func.__qualname__}", str(args), spent - inner))

    event.register("numba:compile", Kernels())


def _time_stage(owner: Any, name: str, label: str) -> None:
    original = getattr(owner, name)

    def timed(*args: Any, **kwargs: Any) -> Any:
        start = time.process_time()
        _STAGE_STACK.append(0.0)
        try:
            return original(*args, **kwargs)
        finally:
            spent = time.process_time() - start
            inner = _STAGE_STACK.pop()
            _STAGES[label] += spent - inner
            if _STAGE_STACK:
                _STAGE_STACK[-1] += spent

    setattr(owner, name, timed)


def _instrument() -> None:
    from numba.core import caching, codegen, lowering, typed_passes

    library = codegen.CPUCodeLibrary
    _time_stage(typed_passes.NopythonTypeInference, "run_pass", "typing")
    _time_stage(typed_passes.NativeLowering, "run_pass", "lowering (without the wrappers)")
    _time_stage(lowering.BaseLower, "create_cpython_wrapper", "CPython wrappers")
    _time_stage(lowering.BaseLower, "create_cfunc_wrapper", "C wrappers")
    _time_stage(library, "_optimize_functions", "LLVM per-function optimisation")
    _time_stage(caching.Cache, "save_overload", "cache writes")
    optimise, finalise = library._optimize_final_module, library._finalize_final_module

    def optimise_final(self: Any) -> None:
        start = time.process_time()
        optimise(self)
        self._profile_optimise = time.process_time() - start
        module = self._final_module
        self._profile_functions = sum(not f.is_declaration for f in module.functions)
        self._profile_size = len(str(module))
        self._profile_strings = any("unicode" in f.name for f in module.functions
                                    if not f.is_declaration)

    def finalise_final(self: Any) -> None:
        start = time.process_time()
        finalise(self)
        spent = time.process_time() - start
        _LIBRARIES.append((self.name, getattr(self, "_profile_optimise", 0.0), spent,
                           getattr(self, "_profile_functions", 0),
                           getattr(self, "_profile_size", 0)))
        if getattr(self, "_profile_strings", False) and "pbxmat" in self.name:
            _STRING_LIBRARIES.append(self.name)

    library._optimize_final_module, library._finalize_final_module = optimise_final, \
        finalise_final
    _time_stage(library, "_optimize_final_module", "LLVM final optimisation (linked)")
    _time_stage(library, "_finalize_final_module", "LLVM code generation")


def profile(cells: int, velocity: float, top: int) -> None:
    """One instrumented cold evaluation in this process (the cache must be empty)."""
    _listen()
    _instrument()
    start = time.process_time()
    import criteria.dropweight
    from pbxmat.parameters import load_parameters

    evaluator = criteria.dropweight.DropWeightEvaluator.from_parameters(
        load_parameters(None), cells=cells, duration_s=300e-6)
    outcome = evaluator(velocity).describe()
    first = time.process_time() - start
    start = time.process_time()
    evaluator(velocity)
    second = time.process_time() - start
    print(f"{velocity:g} m/s, {cells} cells: {outcome}")
    print(f"import + first evaluation {first:.1f} s CPU, second evaluation {second:.2f} s CPU")

    kernels: dict[str, list[Any]] = collections.defaultdict(lambda: [0.0, set()])
    for name, args, spent in _KERNELS:
        kernels[name][0] += spent
        kernels[name][1].add(args)
    total = sum(k[0] for k in kernels.values())
    print(f"\nkernels: {total:.1f} s CPU in {len(_KERNELS)} compiles of {len(kernels)} "
          f"dispatchers; the {top} largest (exclusive of what they compile in turn):")
    for name, (spent, signatures) in sorted(kernels.items(), key=lambda kv: -kv[1][0])[:top]:
        print(f"  {spent:6.2f} s  {len(signatures):2d} signature(s)  {name}")
    several = {n: k for n, k in kernels.items() if len(k[1]) > 1 and n.startswith("pbxmat")}
    for name, (_, signatures) in sorted(several.items()):
        print(f"  {name}: {len(signatures)} specialisations")

    size = sum(lib[4] for lib in _LIBRARIES)
    largest = max((lib[4] for lib in _LIBRARIES), default=0)
    print(f"\nlibraries: {len(_LIBRARIES)}, {size / 1e6:.1f} MB of LLVM IR through the final "
          f"optimisation (the largest {largest / 1e6:.1f} MB); the {top} most expensive:")
    for name, optimise, codegen, functions, text in sorted(
            _LIBRARIES, key=lambda lib: -(lib[1] + lib[2]))[:top]:
        print(f"  {optimise:5.2f} s optimise  {codegen:5.2f} s codegen  {functions:4d} functions"
              f"  {text / 1e3:6.0f} kB  {name[:80]}")
    print(f"libraries with numba's string formatting (an array assigned to a slice: "
          f"use pbxmat.array_copy): {len(_STRING_LIBRARIES)}"
          + (f", e.g. {_STRING_LIBRARIES[0][:60]}" if _STRING_LIBRARIES else ""))
    print("\nstages (CPU, exclusive):")
    for label, spent in sorted(_STAGES.items(), key=lambda kv: -kv[1]):
        print(f"  {spent:6.2f} s  {label}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=int, default=40, help="tablet cells")
    parser.add_argument("--velocity", type=float, default=4.5, help="impact velocity [m/s]")
    parser.add_argument("--top", type=int, default=15, help="rows of the kernel and library "
                                                             "tables")
    parser.add_argument("--in-process", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.in_process:
        profile(args.cells, args.velocity, args.top)
        return
    with tempfile.TemporaryDirectory(prefix="pbxmat-compile-profile-") as cache:
        command = [sys.executable, os.path.abspath(__file__), "--in-process",
                   "--cells", str(args.cells), "--velocity", str(args.velocity),
                   "--top", str(args.top)]
        sys.exit(subprocess.run(command, env={**os.environ, "NUMBA_CACHE_DIR": cache},
                                cwd=tempfile.gettempdir()).returncode)


if __name__ == "__main__":
    main()
