"""Benchmark: a matrix inside the unconfined-strength bands (sigma0 10-20 MPa) in the point
tests and the drop-weight column, beside the shipped matrix (docs/model.md, "Stiff plastic flow
in the explicit update" and appendix A, "A weak matrix under CVODE").

What is printed:

1. **Column cost**: the column alone (``simulate_column``, 4.5 m/s, 300 us) per evaluation, for
   each ``--sigma0`` (MPa, h 0 for the weak ones, the shipped h for 150) and ``--cells``, the
   median of ``--repeat`` runs taken in turns (all configurations once, then again, so that the
   drift of a shared machine hits them alike), the ratio to the shipped matrix at the same
   cells, the material updates, the cell updates whose plastic flow was backward Euler, the
   subcycles, the peak hammer force and the ledger residual.  One excluded first run compiles
   or loads the kernels.
2. **Point-test grid** (``--grid``): the ready-made uniaxial-stress and uniaxial-strain tests at
   1e-3 and 1e3 1/s to 5 % strain over sigma0 {10, 15, 20} MPa x h {0, 10, 20} MPa x alpha_p
   {0, 0.35, 0.6} x the K0 and c_init of ``--k0`` and ``--c-init``, with ``--beta-p``: how many
   converge, and each failure with its message.

Usage::

    python benchmarks/weak_matrix.py [--repeat 3] [--cells 40,80,160] [--sigma0 150,15]
        [--grid] [--k0 1e5,2.8e5,5e5] [--c-init 20e-6,60e-6,120e-6] [--beta-p 0]

Quick check of the script itself (numbers not meaningful)::

    python benchmarks/weak_matrix.py --repeat 1 --cells 20 --sigma0 150,15
"""

from __future__ import annotations

import argparse
import itertools
import statistics
import time

import numpy as np

from pbxmat.dropweight.column import simulate_column
from pbxmat.errors import SolverError
from pbxmat.parameters import load_parameters
from pbxmat.point.driver import run_test


def _params(sigma0_mpa: float, extra: dict | None = None):
    over = dict(extra or {})
    if sigma0_mpa != 150.0:
        over.update({"plasticity.sigma0": sigma0_mpa * 1e6, "plasticity.h": 0.0})
    return load_parameters(overrides=over)


def column_table(sigma0s: list[float], cells: list[int], repeat: int) -> None:
    configs = list(itertools.product(sigma0s, cells))
    for s, n in configs:  # compile or load the kernels outside the timing
        simulate_column(_params(s), 4.5, cells=n, duration=2e-6)
    times: dict = {c: [] for c in configs}
    runs: dict = {}
    for _ in range(repeat):
        for s, n in configs:
            t = time.perf_counter()
            runs[s, n] = simulate_column(_params(s), 4.5, cells=n)
            times[s, n].append(time.perf_counter() - t)
    print("column at 4.5 m/s, 300 us (median of", repeat, "runs taken in turns)")
    print(f"{'sigma0':>7} {'cells':>5} {'time [s]':>9} {'ratio':>6} {'updates':>8} "
          f"{'implicit':>9} {'subcycles':>9} {'F_max [kN]':>10} {'residual/EK':>11}")
    for s, n in configs:
        r = runs[s, n]
        t = statistics.median(times[s, n])
        ref = statistics.median(times[sigma0s[0], n])
        res = np.max(np.abs(r.energy["residual"])) / r.EK
        print(f"{s:7g} {n:5d} {t:9.3f} {t / ref:6.2f} {r.material_updates:8d} "
              f"{r.implicit_steps:9d} {r.substeps:9d} {r.hammer['force'].max() / 1e3:10.1f} "
              f"{res:11.2e}")


def grid_table(k0s: list[float], c_inits: list[float], beta_p: float) -> None:
    fails = []
    n = 0
    start = time.perf_counter()
    for s0, h, ap, K0, ci in itertools.product((10e6, 15e6, 20e6), (0.0, 10e6, 20e6),
                                               (0.0, 0.35, 0.6), k0s, c_inits):
        p = load_parameters(overrides={"plasticity.sigma0": s0, "plasticity.h": h,
                                       "plasticity.alpha_p": ap, "crack.K0": K0,
                                       "crack.c_init": ci, "hotspot.beta_p": beta_p})
        for test, rate in itertools.product(("uniaxial-stress", "uniaxial-strain"), (1e-3, 1e3)):
            n += 1
            try:
                run_test(p, test, rate, 0.05, n_out=51)
            except SolverError as exc:
                fails.append((s0 / 1e6, h / 1e6, ap, K0, ci * 1e6, test, rate, str(exc)))
    print(f"point tests: {n - len(fails)} of {n} converge (beta_p {beta_p:g}, "
          f"{time.perf_counter() - start:.0f} s)")
    for s0, h, ap, K0, ci, test, rate, why in fails:
        print(f"  sigma0 {s0:g} MPa, h {h:g} MPa, alpha_p {ap:g}, K0 {K0:g}, c_init {ci:g} um, "
              f"{test} at {rate:g} 1/s: {why}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--cells", default="40,80,160")
    ap.add_argument("--sigma0", default="150,15", help="MPa; the first is the reference")
    ap.add_argument("--grid", action="store_true")
    ap.add_argument("--k0", default="2.8e5")
    ap.add_argument("--c-init", default="60e-6")
    ap.add_argument("--beta-p", type=float, default=0.0)
    a = ap.parse_args()
    floats = lambda text: [float(x) for x in text.split(",")]  # noqa: E731
    column_table(floats(a.sigma0), [int(x) for x in a.cells.split(",")], a.repeat)
    if a.grid:
        grid_table(floats(a.k0), floats(a.c_init), a.beta_p)


if __name__ == "__main__":
    main()
