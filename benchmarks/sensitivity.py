"""Physics study (slow): one-at-a-time sensitivity of the critical velocity to [C] parameters.

For the shipped parameter file and for each change listed in ``CHANGES`` (one parameter at a
time), the critical impact velocity is searched with the full drop-weight evaluator of
`pbxmat critical-velocity` (column, points A-G with hot spots, verdict), at a coarser setting
than the command's default so that the study runs in minutes: ``--cells`` (20) and ``--tol``
(0.1 m/s) over the bracket ``--low`` - ``--high`` (4-10 m/s), two velocities per round.  A change
that moves the critical velocity out of the bracket is reported as "< low" or "> high".  The
baseline row is the shipped file at the same setting (compare the changes with it, not with
the 40-cell result).  Prints a table and writes it as CSV with ``--out FILE``.

    python benchmarks/sensitivity.py [--cells 20] [--tol 0.1] [--out sensitivity.csv]
"""

from __future__ import annotations

import argparse
import time

import pandas as pd

from criteria.critical_velocity import critical_velocity
from criteria.dropweight import DropWeightEvaluator
from pbxmat.errors import InputError
from pbxmat.parameters import load_parameters

#: the [C] values docs/model.md section 12 and docs/validation_v3.md name as levers, one at a time
CHANGES: tuple[dict[str, float], ...] = (
    {},
    {"friction.mu_wall": 0.35},
    {"friction.mu_wall": 0.50},
    {"friction.m_f": 0.8},
    {"plasticity.sigma0": 120e6},
    {"plasticity.sigma0": 180e6},
    {"crack.mu_s": 0.25},
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, default=20)
    ap.add_argument("--tol", type=float, default=0.1)
    ap.add_argument("--low", type=float, default=4.0)
    ap.add_argument("--high", type=float, default=10.0)
    ap.add_argument("--out", default=None, help="CSV file for the table")
    a = ap.parse_args()
    shipped = load_parameters()
    rows = []
    for change in CHANGES:
        params = shipped.with_values(change)
        evaluator = DropWeightEvaluator.from_parameters(params, cells=a.cells)
        label = ", ".join(f"{k} = {v:g}" for k, v in change.items()) or "shipped file"
        start = time.perf_counter()
        try:
            r = critical_velocity(evaluator, a.low, a.high, a.tol, params.apparatus.M_hammer,
                                  workers=2)
            vc, where = r.critical_velocity_m_s, f"{r.first_ignition_point} ({r.mechanism})"
            text = f"{vc:.2f}"
        except InputError as exc:  # the bracket does not hold: outside [low, high]
            vc, where = float("nan"), "-"
            text = f"< {a.low:g}" if "lower the bracket" in str(exc) else f"> {a.high:g}"
        rows.append({"change": label, "critical_velocity_m_s": vc, "result": text,
                     "first_ignition": where, "wall_s": time.perf_counter() - start})
        print(f"{label:<32} {text:>8} m/s  {where:<12} {rows[-1]['wall_s']:6.0f} s", flush=True)
    table = pd.DataFrame(rows)
    base = table["critical_velocity_m_s"].iloc[0]
    table["change_m_s"] = table["critical_velocity_m_s"] - base
    print(f"\ncritical velocity, {a.cells} cells, tol {a.tol:g} m/s, bracket {a.low:g}-"
          f"{a.high:g} m/s")
    print(table[["change", "result", "change_m_s", "first_ignition", "wall_s"]].to_string(
        index=False, float_format=lambda x: f"{x:.2f}"))
    if a.out:
        table.to_csv(a.out, index=False)


if __name__ == "__main__":
    main()
