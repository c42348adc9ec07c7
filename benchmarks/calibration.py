"""Calibration study of the critical velocity (docs/validation_v3.md, "Calibration to the paper's
headline"; issue 13 item 5).

A small design of experiments over two or three [C] levers, each search a full critical-velocity
bisection (``criteria.critical_velocity``) on the drop-weight model at a reduced column (20
cells by default), then the first ignition's point and mechanism, and whether the axis point C
ignites.  Prints a table and writes it as CSV.  Every value is a ``-p`` override of the parameter
file given (the shipped defaults by default) and is validated like one.

    python benchmarks/calibration.py --grid "plasticity.alpha_p=[0, 0.2, 0.35, 0.5]" \\
        --grid "hotspot.kappa_v=[1, 5, 10, 20, 40]" [--cells 20] [--tol 0.1] [--out cal.csv]
    python benchmarks/calibration.py --solve hotspot.kappa_v=5:40 --target 4.25 \\
        -p plasticity.alpha_p=0.35        # brentq on one lever for a target velocity
    python benchmarks/calibration.py --oat "crack.K0=[2.45e5, 3.2e5]" \\
        --oat "hotspot.kappa_v=[15, 25]" --cells 40   # one lever at a time around the file

brentq assumes a critical velocity continuous in the lever; near the calibrated set it is not
(docs/validation_v3.md, "Non-monotone verdicts"), so the shipped calibration used the design and
velocity scans instead.  One-at-a-time rows start with the file's own search ("base").

Searches that do not find a bracket in --low/--high, or whose runs fail, are reported, not
fatal.
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time

import pandas as pd
from scipy.optimize import brentq

from criteria.critical_velocity import critical_velocity
from criteria.dropweight import DropWeightEvaluator
from criteria.executor import open_executor
from pbxmat.errors import InputError, SolverError
from pbxmat.parameters import load_parameters, parse_override


def search(params, cells: int, low: float, high: float, tol: float, executor) -> dict:
    """One critical-velocity search: its result as a flat record (or why it failed)."""
    evaluator = DropWeightEvaluator.from_parameters(params, cells=cells)
    start = time.perf_counter()
    try:
        r = critical_velocity(evaluator, low, high, tol, params.apparatus.M_hammer, workers=2,
                              progress=False, executor=executor)
    except (InputError, SolverError) as exc:  # a bracket that does not hold, a failed run
        return {"critical_velocity_m_s": None, "error": str(exc),
                "wall_s": time.perf_counter() - start}
    high_ev = next(e for e in r.evaluations if e.velocity_m_s == r.high_m_s)
    points = {p["point"]: p for p in high_ev.payload["points"]}
    m = r.monotonicity
    return {"critical_velocity_m_s": r.critical_velocity_m_s, "low_m_s": r.low_m_s,
            "high_m_s": r.high_m_s, "first_point": r.first_ignition_point,
            "mechanism": r.mechanism, "ignition_time_us": 1e6 * high_ev.ignition_time_s,
            "C_ignites": points["C"]["ignited"],
            "ignited_points": "".join(n for n, p in points.items() if p["ignited"]),
            "monotone": m.monotone, "evaluations": len(r.evaluations),
            "wall_s": time.perf_counter() - start}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid", action="append", default=[], metavar="NAME=V1,V2,...")
    parser.add_argument("--solve", default=None, metavar="NAME=LO:HI")
    parser.add_argument("--oat", action="append", default=[], metavar="NAME=[V1, V2]")
    parser.add_argument("--target", type=float, default=4.25, help="target velocity [m/s]")
    parser.add_argument("-p", dest="overrides", action="append", default=[])
    parser.add_argument("--params", default=None)
    parser.add_argument("--cells", type=int, default=20)
    parser.add_argument("--low", type=float, default=1.0)
    parser.add_argument("--high", type=float, default=12.0)
    parser.add_argument("--tol", type=float, default=0.1)
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    base = load_parameters(args.params, args.overrides)
    rows = []
    with open_executor(None, 2) as executor:
        if args.solve:
            name, _, span = args.solve.partition("=")
            lo, hi = (float(x) for x in span.split(":"))

            def miss(x: float) -> float:
                rec = search(base.with_values({name: x}), args.cells, args.low, args.high,
                             args.tol, executor)
                rows.append({name: x, **rec})
                print(rows[-1], flush=True)
                v = rec["critical_velocity_m_s"]
                return (v if v is not None else args.high) - args.target

            x = brentq(miss, lo, hi, xtol=1e-3 * (hi - lo), rtol=1e-3)
            print(f"{name} = {x:.6g} gives {args.target} m/s")
        elif args.oat:
            rows.append({"lever": "base", "value": None,
                         **search(base, args.cells, args.low, args.high, args.tol, executor)})
            print(rows[-1], flush=True)
            for name, vals in (parse_override(o) for o in args.oat):
                for value in vals if isinstance(vals, (list, tuple)) else [vals]:
                    rec = search(base.with_values({name: value}), args.cells, args.low,
                                 args.high, args.tol, executor)
                    rows.append({"lever": name, "value": value, **rec})
                    print(rows[-1], flush=True)
        else:
            grids = [parse_override(g) for g in args.grid]
            names = [n for n, _ in grids]
            values = [[float(v) for v in str(vals).split(",")] if isinstance(vals, str)
                      else list(vals) if isinstance(vals, (list, tuple)) else [vals]
                      for _, vals in grids]
            for combo in itertools.product(*values):
                point = dict(zip(names, combo, strict=True))
                rec = search(base.with_values(point), args.cells, args.low, args.high,
                             args.tol, executor)
                rows.append({**point, **rec})
                print(rows[-1], flush=True)
    table = pd.DataFrame(rows)
    with pd.option_context("display.width", 200, "display.max_columns", 30):
        print(table.drop(columns=["error"], errors="ignore").to_string(index=False))
    if args.out:
        table.to_csv(args.out, index=False)
        print(f"wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
