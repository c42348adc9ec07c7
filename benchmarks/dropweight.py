"""Benchmark: wall time of the drop-weight column and of the point integrations (issue 5).

For one 300-us run at 4.5 m/s with 20, 40 and 80 tablet cells: the column (the default
multirate update, the material updated every fourth step), the column updating the material
every step (``material_every=1``), the column iterating the control law every step, and the
driver integrations of the monitored points.  Times are printed with their ratio to the 40-cell
default column of the same process.

    python benchmarks/dropweight.py [--duration 300e-6] [--points ABCDEFG | --no-points]
"""

from __future__ import annotations

import argparse
import time

from pbxmat.dropweight.column import simulate_column
from pbxmat.dropweight.points import extract_point_histories, integrate_points
from pbxmat.parameters import load_parameters


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=300e-6)
    parser.add_argument("--cells", default="20,40,80")
    parser.add_argument("--points", default="ABCDEFG")
    parser.add_argument("--no-points", action="store_true")
    args = parser.parse_args()
    params = load_parameters()
    rows = []
    for cells in (int(c) for c in args.cells.split(",")):
        t0 = time.perf_counter()
        column = simulate_column(params, 4.5, cells=cells, duration=args.duration)
        t_col = time.perf_counter() - t0
        t0 = time.perf_counter()
        simulate_column(params, 4.5, cells=cells, duration=args.duration, material_every=1)
        t_every = time.perf_counter() - t0
        t0 = time.perf_counter()
        simulate_column(params, 4.5, cells=cells, duration=args.duration, one_pass=False)
        t_newton = time.perf_counter() - t0
        t_pts = None
        if not args.no_points:
            hist = extract_point_histories(column, params)
            t0 = time.perf_counter()
            integrate_points(params, hist, names=tuple(args.points))
            t_pts = time.perf_counter() - t0
        rows.append((cells, column.steps, column.material_updates, t_col, t_every, t_newton,
                     t_pts))
        print(f"  done: {cells} cells", flush=True)
    base = next((r[3] for r in rows if r[0] == 40), rows[0][3])
    print(f"\nDrop-weight benchmark: {args.duration * 1e6:.0f} us at 4.5 m/s; ratios to the "
          f"40-cell default column ({base:.2f} s)")
    print(f"{'cells':>5} {'steps':>7} {'updates':>8} {'column [s]':>11} {'ratio':>6} "
          f"{'every step [s]':>15} {'ratio':>6} {'iterating [s]':>14} {'ratio':>6} "
          f"{'points ' + args.points + ' [s]':>18} {'ratio':>6}")
    for cells, steps, updates, t_col, t_every, t_newton, t_pts in rows:
        pts = f"{t_pts:18.2f} {t_pts / base:6.2f}" if t_pts is not None else f"{'-':>18} {'-':>6}"
        print(f"{cells:5d} {steps:7d} {updates:8d} {t_col:11.2f} {t_col / base:6.2f} "
              f"{t_every:15.2f} {t_every / base:6.2f} {t_newton:14.2f} {t_newton / base:6.2f} "
              f"{pts}")


if __name__ == "__main__":
    main()
