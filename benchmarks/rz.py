"""Benchmark and resolution study of the r-z drop-weight model (docs/rz.md, "Cost" and
"Convergence").

1. **Cost** of one evaluation as the critical-velocity search makes it
   (``DropWeightEvaluator(model="rz")``: the model sampled every 1 us, then the points A-G with
   their hot spots and the verdict) at each ``--sizes`` (default 1.0, 0.5, 0.25 mm), split into
   the r-z model and the rest; the repetitions alternate the sizes (a shared machine's drift
   hits them alike) and the table gives the median, the steps, the elements and the growth
   exponent log(cost ratio) / log(size ratio) between consecutive sizes, beside the column
   at 40 cells measured in the same rounds.
2. **Convergence** at ``--velocity`` (default 4.5 m/s, 300 us): the peak pressure at C, and per
   point the largest difference of the driver's pressure and von Mises histories between
   consecutive sizes as a fraction of the finer one's peak.

The tables are printed and written into docs/rz.md between ``<!-- rz-benchmark: begin -->``
and ``<!-- rz-benchmark: end -->`` (``--check``: print only).

Usage::

    python benchmarks/rz.py [--repeat 3] [--sizes 1e-3,0.5e-3,0.25e-3] [--velocity 4.5]
        [--duration 300e-6] [--params FILE] [--check]
"""

from __future__ import annotations

import argparse
import math
import re
import statistics
import subprocess
import time
from pathlib import Path

import numpy as np

from criteria.dropweight import DropWeightEvaluator, evaluation_of_run
from pbxmat.dropweight.points import POINTS
from pbxmat.parameters import load_parameters

ROOT = Path(__file__).resolve().parents[1]
BLOCK = re.compile(r"(<!-- rz-benchmark: begin -->\n)(.*?)(<!-- rz-benchmark: end -->)", re.S)


def _timed(evaluator: DropWeightEvaluator, velocity: float) -> tuple[float, float, object]:
    """(model seconds, total seconds, run) of one evaluation."""
    import pbxmat.dropweight.run as run_module

    spent = {}
    simulate = run_module.simulate

    def timed_simulate(*args, **kwargs):
        t0 = time.perf_counter()
        out = simulate(*args, **kwargs)
        spent["model"] = time.perf_counter() - t0
        return out

    run_module.simulate = timed_simulate
    try:
        t0 = time.perf_counter()
        run = evaluator.run(velocity)
        evaluation_of_run(velocity, run, evaluator.params)
        total = time.perf_counter() - t0
    finally:
        run_module.simulate = simulate
    return spent["model"], total, run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--sizes", default="1e-3,0.5e-3,0.25e-3")
    ap.add_argument("--velocity", type=float, default=4.5)
    ap.add_argument("--duration", type=float, default=300e-6)
    ap.add_argument("--params", default=None)
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args()
    out: list[str] = []
    params = load_parameters(args.params)
    sizes = [float(s) for s in args.sizes.split(",")]
    evaluators = {h: DropWeightEvaluator.from_parameters(params, model="rz", element_size_m=h,
                                                         duration_s=args.duration)
                  for h in sizes}
    column = DropWeightEvaluator.from_parameters(params, duration_s=args.duration)
    for ev in (*evaluators.values(), column):  # compile or load the kernels, excluded
        ev.run(args.velocity)
    times = {h: [] for h in [*sizes, "column"]}
    runs = {}
    for _ in range(args.repeat):
        for h in [*sizes, "column"]:
            model, total, run = _timed(evaluators.get(h, column), args.velocity)
            times[h].append((model, total))
            runs[h] = run
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                            capture_output=True, text=True).stdout.strip()
    out.append(f"Commit {commit}, parameter set `{args.params or 'data/pbx_hmx95.toml'}`. Cost "
               f"of one evaluation at {args.velocity:g} m/s, {args.duration * 1e6:g} us "
               f"(median of {args.repeat}; points A-G with hot spots and the verdict "
               "included; exponent: log(cost ratio) / log(size ratio)):")
    out.append("")
    out.append("| model | elements | steps | model [s] | total [s] | exponent |")
    out.append("|---|---|---|---|---|---|")
    previous = None
    for h in [*sizes, "column"]:
        model = statistics.median(t[0] for t in times[h])
        total = statistics.median(t[1] for t in times[h])
        stats = runs[h].result.stats
        label = "column 40 cells" if h == "column" else f"rz {h * 1e3:g} mm"
        elements = stats.get("elements", stats.get("cells"))
        exponent = "" if previous is None or h == "column" else \
            f"{math.log(total / previous[1]) / math.log(previous[0] / h):.2f}"
        out.append(f"| {label} | {elements} | {stats['steps']} | {model:.2f} | {total:.2f} | "
                   f"{exponent} |")
        if h != "column":
            previous = (h, total)
    out.append("")
    out.append("Convergence: the peak pressure at C, and per point the largest difference of "
               "the driver's pressure / von Mises histories from the next finer size, as a "
               "share of its peak:")
    out.append("")
    out.append("| sizes | peak p at C [MPa] | " + " | ".join(POINTS) + " |")
    out.append("|---|---|" + "---|" * len(POINTS))
    for a, b in zip(sizes, sizes[1:], strict=False):
        ra, rb = runs[a], runs[b]
        cells = []
        for name in POINTS:
            ha, hb = ra.points[name].history, rb.points[name].history
            pair = []
            for key in ("pressure [Pa]", "von_mises [Pa]"):
                x, y = ha[key].to_numpy(), hb[key].to_numpy()
                n = min(x.size, y.size)
                pair.append(f"{np.abs(x[:n] - y[:n]).max() / np.abs(y).max():.3f}")
            cells.append(" / ".join(pair))
        pa = ra.points["C"].history["pressure [Pa]"].max() / 1e6
        pb = rb.points["C"].history["pressure [Pa]"].max() / 1e6
        out.append(f"| {a * 1e3:g} -> {b * 1e3:g} mm | {pa:.1f} -> {pb:.1f} | "
                   + " | ".join(cells) + " |")
    block = "\n".join(out) + "\n"
    print(block)
    if not args.check:
        doc = ROOT / "docs" / "rz.md"
        doc.write_text(BLOCK.sub(lambda m: m.group(1) + block + m.group(3), doc.read_text()))


if __name__ == "__main__":
    main()
