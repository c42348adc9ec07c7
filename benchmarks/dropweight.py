"""Benchmark: one drop-weight evaluation by parts, its growth with the cells, and the compile time,
this checkout beside a baseline environment (issue 14 items 4, 5).

What is measured (wall time, ``time.perf_counter``):

1. **One evaluation** at ``--velocity`` (default 4.5 m/s, 40 cells, 300 us) as the
   critical-velocity search makes it (``DropWeightEvaluator`` called with the velocity), split
   into the column, the point histories, the point mechanics A-G (driver), the hot spots, the
   verdict and the rest (see ``benchmarks/evaluation_worker.py`` for how the parts are timed).
2. **Scaling** with ``--cells`` (default 20,40,80,160): the column and the whole evaluation per
   cell count, and the growth exponent between consecutive counts, log(cost ratio) /
   log(cells ratio) (1 is linear).  The baseline runs at ``--baseline-cells`` only (default
   20,40,80: at 160 cells one numpy evaluation takes minutes).
3. **Compile time** (numba kernels cached on disk, ``pbxmat/kernel_cache.py``), each
   environment ``--repeat`` times, alternating: a fresh process with ``NUMBA_CACHE_DIR`` on an
   empty temporary directory (import, first evaluation = compile + run, second evaluation),
   then a second fresh process on the same, now warm, cache (import, first evaluation = cache
   load + run).  The import row times the modules
   an evaluation needs (``criteria.dropweight``, ``pbxmat.dropweight.run``,
   ``pbxmat.point.driver``, ``pbxmat.parameters``).  Then the first run of a command: a third
   fresh process on another empty cache runs ``pbxmat.dropweight.run.load_kernels``, what the
   commands run before their pools fork (this checkout compiles in two processes there on a
   machine with two cores, ``pbxmat.dropweight.warm_up``; the CPU row is the command's
   process's only), and one evaluation after it.

How: both environments run the SAME timing code, ``benchmarks/evaluation_worker.py``, in
long-lived worker processes (the new one under this interpreter, the baseline under
``--baseline-python``) from a neutral directory.  After one excluded first call in each worker
(compilation or cache load; reported separately), the repetitions alternate new, baseline, new,
baseline ... so that the drift of a shared machine hits both alike; the tables give the median
of ``--repeat`` repetitions.  The timing workers use each environment's usual cache.

Each environment runs on its own shipped parameters (``--params FILE`` gives the new code
another file, e.g. data/pbx_hmx95_v3.toml, ``--baseline-params FILE`` the baseline); the
outcome of each environment's evaluation is printed beside the table, since a parameter set
that ignites at the velocity costs differently from one that does not.

Usage::

    python benchmarks/dropweight.py [--repeat 3] [--velocity 4.5] [--duration 300e-6]
        [--cells 20,40,80,160] [--baseline-cells 20,40,80] [--baseline-python PATH]
        [--skip-baseline] [--skip-compile] [--params FILE] [--baseline-params FILE]
        [--csv PATH]

Quick check of the script itself (numbers not meaningful)::

    python benchmarks/dropweight.py --repeat 1 --cells 20,40 --duration 60e-6 --skip-baseline
"""

from __future__ import annotations

import argparse
import math
import tempfile

import pandas as pd
from environments import (
    Environment,
    Worker,
    add_baseline_option,
    baseline_environment,
    current_environment,
    median,
    print_table,
    ratio,
    write_csv,
)

REFERENCE_CELLS = 40
BUDGET_S = 0.5  # one evaluation at 4.5 m/s, 40 cells, 300 us, on 2 cores [s]
PARTS = [("column", "column"), ("histories", "point histories (extraction)"),
         ("mechanics", "point mechanics A-G (driver)"), ("hotspots", "hot spots"),
         ("verdict", "verdict"), ("rest", "rest (summary, bookkeeping)"),
         ("total", "one evaluation"), ("total_cpu", "one evaluation, CPU time of the process")]


def cell_counts(text: str) -> list[int]:
    return sorted({int(c) for c in text.split(",") if c.strip()})


def measure(workers: dict[str, Worker], cells: dict[str, list[int]], velocity: float,
            duration_s: float, repeat: int) -> dict[str, dict[int, list[dict]]]:
    """``repeat`` evaluations per environment and cell count, alternating the environments
    within each repetition; a first call per worker precedes them (key 0: excluded)."""
    samples: dict[str, dict[int, list[dict]]] = {name: {} for name in workers}
    for name, worker in workers.items():
        samples[name][0] = [worker.evaluate(velocity, REFERENCE_CELLS, duration_s)]
    every = sorted(set().union(*cells.values()))
    for n in every:
        for r in range(repeat):
            for name, worker in workers.items():
                if n in cells[name]:
                    samples[name].setdefault(n, []).append(
                        worker.evaluate(velocity, n, duration_s))
                    print(f"  {name}: {n} cells, repetition {r + 1}/{repeat}: "
                          f"{samples[name][n][-1]['total']:.2f} s", flush=True)
    return samples


def part_median(runs: list[dict] | None, part: str) -> float:
    return median([run[part] for run in runs]) if runs else math.nan


def breakdown_table(samples: dict[str, dict[int, list[dict]]],
                    imports: dict[str, float]) -> pd.DataFrame:
    new, base = samples["new"], samples.get("baseline", {})
    rows = []
    for part, label in PARTS:
        n = part_median(new.get(REFERENCE_CELLS), part)
        b = part_median(base.get(REFERENCE_CELLS), part)
        rows.append((label, n, b, ratio(b, n)))
    for part, label in PARTS[:-2]:
        n = part_median(new.get(REFERENCE_CELLS), f"cpu_{part}")
        b = part_median(base.get(REFERENCE_CELLS), f"cpu_{part}")
        rows.append((f"{label}, CPU time", n, b, ratio(b, n)))
    n, b = new[0][0]["total"], base[0][0]["total"] if base else math.nan
    rows.append(("first call in the process (excluded)", n, b, ratio(b, n)))
    n, b = imports["new"], imports.get("baseline", math.nan)
    rows.append(("import of the evaluation's modules", n, b, ratio(b, n)))
    return pd.DataFrame(rows, columns=["part", "new wall [s]", "baseline wall [s]",
                                       "ratio baseline/new"])


def exponents(cells: list[int], cost: list[float]) -> list[float]:
    """Growth exponent log(c_i / c_{i-1}) / log(n_i / n_{i-1}), nan for the first count."""
    out = [math.nan]
    for i in range(1, len(cells)):
        if cost[i] > 0 and cost[i - 1] > 0 and not math.isnan(cost[i] + cost[i - 1]):
            out.append(math.log(cost[i] / cost[i - 1]) / math.log(cells[i] / cells[i - 1]))
        else:
            out.append(math.nan)
    return out


def scaling_table(samples: dict[str, dict[int, list[dict]]], cells: list[int]) -> pd.DataFrame:
    table = pd.DataFrame({"cells": cells})
    for name in samples:
        runs = [samples[name].get(n) for n in cells]
        steps = [r[0]["column_steps"] if r else math.nan for r in runs]
        column = [part_median(r, "column") for r in runs]
        total = [part_median(r, "total") for r in runs]
        table[f"{name} column steps"] = steps
        table[f"{name} column [s]"] = column
        table[f"{name} column exponent"] = exponents(cells, column)
        table[f"{name} evaluation [s]"] = total
        table[f"{name} evaluation exponent"] = exponents(cells, total)
    if "baseline" in samples:
        table["ratio baseline/new evaluation"] = [
            ratio(b, n) for b, n in zip(table["baseline evaluation [s]"],
                                        table["new evaluation [s]"], strict=True)]
    return table


def _compile_once(env: Environment, velocity: float, duration_s: float,
                  cache: str) -> dict[str, float]:
    """One cold then one warm fresh process of ``env`` on the empty cache directory ``cache``."""
    env = env.with_env(NUMBA_CACHE_DIR=cache)
    with Worker(env) as cold:
        first = cold.evaluate(velocity, REFERENCE_CELLS, duration_s)
        second = cold.evaluate(velocity, REFERENCE_CELLS, duration_s)
        out = {"start_cold": cold.startup_s, "import_cold": cold.import_s,
               "first": first["total"], "second": second["total"],
               "compile_cpu": first["total_cpu"] - second["total_cpu"]}
    with Worker(env) as warm:
        out["warm_first"] = warm.evaluate(velocity, REFERENCE_CELLS, duration_s)["total"]
        out["start_warm"], out["import_warm"] = warm.startup_s, warm.import_s
    out["compile"] = out["first"] - out["second"]
    out["load"] = out["warm_first"] - out["second"]
    return out


def _load_kernels_once(env: Environment, velocity: float, duration_s: float,
                       cache: str) -> dict[str, float]:
    """The commands' first run: ``load_kernels`` in a fresh process of ``env`` on the empty
    cache directory ``cache`` (this checkout: two processes on a machine with two cores), then
    one evaluation."""
    with Worker(env.with_env(NUMBA_CACHE_DIR=cache)) as cold:
        load = cold.load_kernels()
        after = cold.evaluate(velocity, REFERENCE_CELLS, duration_s)
    return {"load_kernels": load["load_kernels_s"], "load_kernels_cpu": load["load_kernels_cpu"],
            "after_load": after["total"]}


def compile_table(envs: dict[str, Environment], velocity: float, duration_s: float,
                  repeat: int) -> pd.DataFrame:
    """Cold then warm numba cache in fresh processes (see the module docstring, item 3), each
    environment ``repeat`` times, alternating; medians."""
    runs: dict[str, list[dict[str, float]]] = {name: [] for name in envs}
    for r in range(repeat):
        for name, env in envs.items():
            with tempfile.TemporaryDirectory(prefix="pbxmat-numba-cold-") as cache:
                print(f"compile time: {name}, cold cache, repetition {r + 1}/{repeat} ...",
                      flush=True)
                runs[name].append(_compile_once(env, velocity, duration_s, cache))
                print(f"  {name}: compile {runs[name][-1]['compile']:.1f} s wall, "
                      f"{runs[name][-1]['compile_cpu']:.1f} s CPU", flush=True)
            with tempfile.TemporaryDirectory(prefix="pbxmat-numba-cold-") as cache:
                runs[name][-1].update(_load_kernels_once(env, velocity, duration_s, cache))
                print(f"  {name}: load_kernels on a cold cache "
                      f"{runs[name][-1]['load_kernels']:.1f} s wall", flush=True)
    labels = [
        ("start_cold", "process start to ready (interpreter, imports), cold cache"),
        ("import_cold", "import of the evaluation's modules, cold cache"),
        ("first", "first evaluation, cold cache (compile + run)"),
        ("second", "second evaluation in that process"),
        ("start_warm", "process start to ready, warm cache"),
        ("import_warm", "import of the evaluation's modules, warm cache"),
        ("warm_first", "first evaluation, warm cache (cache load + run)"),
        ("compile", "compile: cold first - second evaluation"),
        ("compile_cpu", "compile, CPU time of the process: cold first - second evaluation"),
        ("load", "cache load: warm first - second evaluation"),
        ("load_kernels", "first run of a command: load_kernels, cold cache (this checkout: "
                         "two processes)"),
        ("load_kernels_cpu", "  its CPU time in the command's process"),
        ("after_load", "  the evaluation after it"),
    ]
    rows = []
    for key, label in labels:
        values = {name: median([run[key] for run in runs[name]]) for name in envs}
        rows.append((label, values["new"], values.get("baseline", math.nan),
                     ratio(values.get("baseline", math.nan), values["new"])))
    return pd.DataFrame(rows, columns=["fresh processes, median", "new wall [s]",
                                       "baseline wall [s]", "ratio baseline/new"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--velocity", type=float, default=4.5, help="impact velocity [m/s]")
    parser.add_argument("--duration", type=float, default=300e-6, help="simulated time [s]")
    parser.add_argument("--cells", default="20,40,80,160", help="cell counts of the scaling")
    parser.add_argument("--baseline-cells", default="20,40,80",
                        help="cell counts the baseline runs at")
    parser.add_argument("--repeat", type=int, default=3, help="repetitions (median reported)")
    add_baseline_option(parser)
    parser.add_argument("--skip-baseline", action="store_true", help="time the new code only")
    parser.add_argument("--skip-compile", action="store_true",
                        help="no cold-cache measurement (the new workers then use the usual "
                             "cache)")
    parser.add_argument("--params", default=None, metavar="FILE",
                        help="parameter file of the new code (default: its shipped one)")
    parser.add_argument("--baseline-params", default=None, metavar="FILE",
                        help="parameter file of the baseline (default: its shipped one)")
    parser.add_argument("--csv", default=None, metavar="PATH", help="write the tables as CSV")
    args = parser.parse_args()
    if args.repeat < 1:
        parser.error("--repeat must be >= 1")

    new = current_environment().with_params(args.params)
    base = (None if args.skip_baseline
            else baseline_environment(args.baseline_python, args.baseline_root))
    if base is not None:
        base = base.with_params(args.baseline_params)
    print(new.source())
    if base is not None:
        print(base.source())
    cells = cell_counts(args.cells)
    wanted = {"new": sorted({*cells, REFERENCE_CELLS})}
    if base is not None:
        wanted["baseline"] = sorted({*cell_counts(args.baseline_cells), REFERENCE_CELLS})

    tables = {}
    if not args.skip_compile:
        envs = {"new": new} if base is None else {"new": new, "baseline": base}
        tables["compile"] = compile_table(envs, args.velocity, args.duration, args.repeat)
    workers = {"new": Worker(new)}
    if base is not None:
        workers["baseline"] = Worker(base)
    try:
        samples = measure(workers, wanted, args.velocity, args.duration, args.repeat)
    finally:
        for worker in workers.values():
            worker.close()
    imports = {name: worker.import_s for name, worker in workers.items()}
    tables["evaluation"] = breakdown_table(samples, imports)
    tables["scaling"] = scaling_table(samples, cells)

    print_table(tables["evaluation"],
                f"One evaluation at {args.velocity:g} m/s ({REFERENCE_CELLS} cells, "
                f"{args.duration * 1e6:g} us): median of {args.repeat}, alternating")
    for name, runs in samples.items():
        run = runs[REFERENCE_CELLS][0]
        print(f"{name}: {run['outcome']}; {run['column_steps']} column steps, "
              f"{run['hotspot_solves']} hot-spot solves")
    total = tables["evaluation"]["new wall [s]"].iloc[len(PARTS) - 2]  # "one evaluation"
    print(f"budget: {total:.2f} s against {BUDGET_S:g} s "
          f"({'met' if total < BUDGET_S else 'NOT met'})")
    print_table(tables["scaling"], f"Scaling with the cells at {args.velocity:g} m/s "
                                   f"(median of {args.repeat}; exponent 1 = linear)")
    if "compile" in tables:
        print_table(tables["compile"], "Compile time (numba cache on disk)")
    write_csv(tables, args.csv)


if __name__ == "__main__":
    main()
