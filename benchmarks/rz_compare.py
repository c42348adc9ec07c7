"""The column measured against the r-z model (docs/rz.md): rewrites the generated block of
docs/rz.md and its figures docs/figures/rz_compare_*.png.

1. At ``--velocity`` (default 4.5 m/s, 300 us) both models with their points A-G: the driver's
   pressure, von Mises stress, shear |sigma_rz|, equivalent strain rate sqrt(2/3 D':D') and
   lock ratio per point, overlaid (one figure per quantity); per point and quantity the peaks
   and the largest difference |column - rz| over the run as a share of the r-z peak, and whether
   that is within 20 %.
2. The critical velocity of each model (bisection-trisection search, ``--low``/``--high``/
   ``--tol``) with its first-ignition point, mechanism and time.
3. A sweep of the r-z model over ``--sweep`` (default 4..11 m/s): which points ignite, when and
   by which mechanism; whether and when the axis L1 (A, B, C) ignites.

The block between ``<!-- rz-compare: begin -->`` and ``<!-- rz-compare: end -->`` in docs/rz.md
records the parameter set, the code's commit and the settings it came from.

Usage::

    python benchmarks/rz_compare.py [--params FILE] [--cells 40] [--element-size 0.5e-3]
        [--velocity 4.5] [--duration 300e-6] [--sweep 4,5,6,7,8,9,10,11] [--workers 2]
        [--skip-search] [--check]     (--check: print the block, write nothing)
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from criteria.critical_velocity import critical_velocity
from criteria.dropweight import DropWeightEvaluator, evaluation_of_run
from criteria.executor import open_executor
from pbxmat.dropweight.points import POINTS
from pbxmat.dropweight.run import load_kernels
from pbxmat.parameters import load_parameters

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "rz.md"
FIGURES = ROOT / "docs" / "figures"
BLOCK = re.compile(r"(<!-- rz-compare: begin -->\n)(.*?)(<!-- rz-compare: end -->)", re.S)
#: the compared quantities: key, label, scale to the figure's unit
QUANTITIES = (("pressure", "pressure [MPa]", 1e-6), ("von_mises", "von Mises [MPa]", 1e-6),
              ("shear", "|sigma_rz| [MPa]", 1e-6), ("strain_rate", "strain rate [1/s]", 1.0),
              ("lock_ratio", "lock ratio [-]", 1.0))
COMPONENTS = ("xx", "yy", "zz", "yz", "xz", "xy")


def quantities(history) -> dict[str, np.ndarray]:
    """The compared quantities of one driver history table."""
    D = np.column_stack([history[f"strain_rate_{c} [1/s]"].to_numpy() for c in COMPONENTS])
    dev = D.copy()
    dev[:, :3] -= D[:, :3].mean(axis=1, keepdims=True)
    eq = np.sqrt(2.0 / 3.0 * ((dev[:, :3] ** 2).sum(1) + 2 * (dev[:, 3:] ** 2).sum(1)))
    return {"time": history["time [s]"].to_numpy(), "pressure": history["pressure [Pa]"].to_numpy(),
            "von_mises": history["von_mises [Pa]"].to_numpy(),
            "shear": np.abs(history["stress_xz [Pa]"].to_numpy()), "strain_rate": eq,
            "lock_ratio": history["lock_ratio [-]"].to_numpy()}


def compare_points(col_run, rz_run) -> tuple[str, dict]:
    """The per-point table (markdown) and the figures' data."""
    rows = ["| point | quantity | column peak | rz peak | max abs(column - rz) / rz peak | "
            "within 20 % |", "|---|---|---|---|---|---|"]
    data = {}
    for name in POINTS:
        qc = quantities(col_run.points[name].history)
        qr = quantities(rz_run.points[name].history)
        data[name] = (qc, qr)
        for key, label, scale in QUANTITIES:
            c = np.interp(qr["time"], qc["time"], qc[key])
            peak = np.abs(qr[key]).max()
            share = np.abs(c - qr[key]).max() / peak if peak > 0 else np.inf
            unit = label.split("[")[1].rstrip("]")
            rows.append(f"| {name} | {label.split(' [')[0]} | {np.abs(qc[key]).max() * scale:.4g} "
                        f"{unit} | {peak * scale:.4g} {unit} | {share:.2f} | "
                        f"{'yes' if share <= 0.2 else 'no'} |")
    return "\n".join(rows), data


def figures(data: dict, velocity: float) -> list[str]:
    names = []
    for key, label, scale in QUANTITIES:
        fig = Figure(figsize=(14, 6))
        axes = fig.subplots(2, 4, sharex=True).ravel()
        for ax, name in zip(axes, POINTS, strict=False):
            qc, qr = data[name]
            ax.plot(qc["time"] * 1e6, qc[key] * scale, label="column")
            ax.plot(qr["time"] * 1e6, qr[key] * scale, label="rz", ls="--")
            ax.set_title(f"point {name}", fontsize=9)
            ax.set_xlabel("time [us]")
            ax.set_ylabel(label)
        axes[-1].axis("off")
        axes[0].legend(fontsize=8)
        fig.suptitle(f"{label.split(' [')[0]} at the points, column against rz, {velocity:g} m/s")
        fig.tight_layout()
        name = f"rz_compare_{key}.png"
        fig.savefig(FIGURES / name, dpi=90)
        names.append(name)
    return names


def describe_search(result, seconds: float) -> str:
    ev = {round(e.velocity_m_s, 6): e for e in result.evaluations}
    first = ev.get(round(result.high_m_s, 6))
    t = first.ignition_time_s if first is not None else None
    return (f"{result.critical_velocity_m_s:.3f} m/s (bracket {result.low_m_s:.3f}-"
            f"{result.high_m_s:.3f}), first ignition at {result.first_ignition_point} by the "
            f"{result.mechanism} hot spot" + (f" at {t * 1e6:.1f} us" if t else "")
            + f"; {len(result.evaluations)} evaluations, {seconds:.0f} s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--params", default=None)
    ap.add_argument("--cells", type=int, default=40)
    ap.add_argument("--element-size", type=float, default=0.5e-3)
    ap.add_argument("--velocity", type=float, default=4.5)
    ap.add_argument("--duration", type=float, default=300e-6)
    ap.add_argument("--sweep", default="4,5,6,7,8,9,10,11")
    ap.add_argument("--low", type=float, default=1.0)
    ap.add_argument("--high", type=float, default=12.0)
    ap.add_argument("--tol", type=float, default=0.05)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--skip-search", action="store_true")
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args()
    params = load_parameters(args.params)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                            capture_output=True, text=True).stdout.strip()
    # uncommitted changes to the code (the generated docs and figures aside)
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", ".",
                            ":!docs"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    col = DropWeightEvaluator.from_parameters(params, cells=args.cells, duration_s=args.duration)
    rz = DropWeightEvaluator.from_parameters(params, model="rz", element_size_m=args.element_size,
                                             duration_s=args.duration)
    print(f"runs at {args.velocity:g} m/s ...", file=sys.stderr)
    col_run, rz_run = col.run(args.velocity), rz.run(args.velocity)
    table, data = compare_points(col_run, rz_run)
    names = figures(data, args.velocity)
    lines = [
        f"Generated by `python benchmarks/rz_compare.py` on commit {commit}"
        + (" (with uncommitted changes)" if dirty else "") + f", parameter set "
        f"`{args.params or 'data/pbx_hmx95.toml'}` ({params.meta['name']}); column {args.cells} "
        f"cells, rz {args.element_size * 1e3:g} mm elements, {args.duration * 1e6:g} us.",
        "",
        f"### Point histories at {args.velocity:g} m/s",
        "",
        "Figures: " + ", ".join(f"`docs/figures/{n}`" for n in names) + ".",
        "",
        table,
        "",
    ]
    for label, run in (("column", col_run), ("rz", rz_run)):
        ev = evaluation_of_run(args.velocity, run, params)
        lines.append(f"- {label} at {args.velocity:g} m/s: {ev.describe()}")
    lines.append("")
    if not args.skip_search:
        lines += ["### Critical velocity", ""]
        def prepare() -> None:
            for model in ("column", "rz"):
                load_kernels(params, model)

        with open_executor(None, args.workers, prepare=prepare) as ex:
            for label, ev in (("column", col), ("rz", rz)):
                t0 = time.perf_counter()
                res = critical_velocity(ev, args.low, args.high, args.tol,
                                        params.apparatus.M_hammer, workers=args.workers,
                                        executor=ex, progress=False)
                lines.append(f"- {label}: " + describe_search(res, time.perf_counter() - t0))
        lines.append("")
    speeds = [float(v) for v in args.sweep.split(",") if v]
    if speeds:
        lines += ["### Sweep of the rz model", "",
                  "| v [m/s] | verdict | L1 (A, B, C) ignited: point at time | other points "
                  "ignited |", "|---|---|---|---|"]
        for v in speeds:
            e = rz(v)
            recs = {r["point"]: r for r in e.payload["points"]}
            l1 = [f"{p} {recs[p]['ignition_time_s'] * 1e6:.1f} us ({recs[p]['mechanism']})"
                  for p in "ABC" if recs[p]["ignited"]]
            other = [f"{p} {recs[p]['ignition_time_s'] * 1e6:.1f} us ({recs[p]['mechanism']})"
                     for p in "DEFG" if recs[p]["ignited"]]
            lines.append(f"| {v:g} | {'ignited' if e.ignited else 'no ignition'} | "
                         f"{', '.join(l1) or 'none'} | {', '.join(other) or 'none'} |")
        lines.append("")
    block = "\n".join(lines) + "\n"
    if args.check:
        print(block)
        return
    text = DOC.read_text()
    DOC.write_text(BLOCK.sub(lambda m: m.group(1) + block + m.group(3), text))
    print(block)


if __name__ == "__main__":
    main()
