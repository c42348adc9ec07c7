"""Record the ignition margin of the drop-weight model against the impact velocity (the test data
of tests/test_critical_velocity_curves.py).

For each parameter set of ``SETS`` the drop-weight evaluator of `pbxmat critical-velocity`
(40 cells, 300 us) runs on a velocity grid (``--low`` to ``--high`` in steps of ``--step``,
default 1-12 m/s by 0.25) and, near the threshold the grid finds, on a finer grid (``--fine``
m/s, default 0.02, from the highest non-igniting to the lowest igniting grid velocity); one CSV
per set is written into ``--out`` (default tests/data/margin_curves): velocity_m_s, ignited,
margin, first_ignition_point, mechanism.  The tests replay the critical-velocity search on
these curves.  Re-run after a change of the physics or of the shipped parameters:

    python benchmarks/margin_curves.py [--sets shipped,literature,top4_low,top4_high]
        [--workers 2] [--out tests/data/margin_curves]

The four sets: the v3 one ("shipped" when the curves were recorded, data/pbx_hmx95_v3.toml),
data/pbx_hmx95_literature.toml, and the low and high corners
of data/sensitivity/calibrated_top4.toml (its four ranges at their lower ends, then at their
upper ends; everything else the v3 set).
"""

from __future__ import annotations

import argparse
import functools
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from criteria.dropweight import DropWeightEvaluator  # noqa: E402
from criteria.executor import open_executor  # noqa: E402
from criteria.sensitivity.ranges import read_ranges  # noqa: E402
from pbxmat.dropweight.run import load_kernels  # noqa: E402
from pbxmat.parameters import load_parameters, shipped_file  # noqa: E402

TOP4 = ROOT / "data" / "sensitivity" / "calibrated_top4.toml"


def corner(which: int) -> dict[str, float]:
    """The overrides of calibrated_top4.toml at its lower (0) or upper (1) ends."""
    return {r.name: (r.low, r.high)[which] for r in read_ranges(TOP4)}


SETS = {
    "shipped": lambda: load_parameters(shipped_file("pbx_hmx95_v3.toml")),
    "literature": lambda: load_parameters(shipped_file("pbx_hmx95_literature.toml")),
    "top4_low": lambda: load_parameters(shipped_file("pbx_hmx95_v3.toml"), overrides=corner(0)),
    "top4_high": lambda: load_parameters(shipped_file("pbx_hmx95_v3.toml"), overrides=corner(1)),
}


def _row(evaluator: DropWeightEvaluator, velocity: float) -> dict:
    e = evaluator(velocity)
    return {"velocity_m_s": velocity, "ignited": e.ignited, "margin": e.margin,
            "first_ignition_point": e.first_ignition_point, "mechanism": e.mechanism}


def _rows(ex: Any, evaluator: DropWeightEvaluator, velocities: list[float],
          name: str) -> list[dict]:
    """The rows of the velocities whose evaluation ran; a solver failure is printed and left
    out (the column fails at the top of some sets' range)."""
    rows = []
    for v, outcome in zip(velocities, ex.outcomes(functools.partial(_row, evaluator),
                                                  velocities), strict=True):
        if outcome.ok:
            rows.append(outcome.value)
        else:
            print(f"{name}: {v:g} m/s left out: {outcome.error}", flush=True)
    return rows


def curve(name: str, low: float, high: float, step: float, fine: float,
          workers: int) -> pd.DataFrame:
    params = SETS[name]()
    evaluator = DropWeightEvaluator.from_parameters(params, cells=40, duration_s=300e-6)
    grid = [float(v) for v in np.round(np.arange(low, high + 0.5 * step, step), 6)]
    with open_executor(None, workers, prepare=functools.partial(load_kernels, params)) as ex:
        rows = _rows(ex, evaluator, grid, name)
        lit = [r["velocity_m_s"] for r in rows if r["ignited"]]
        unlit = [r["velocity_m_s"] for r in rows if not r["ignited"]]
        if lit and unlit:
            first = min(lit)
            below = max([v for v in unlit if v < first], default=first - step)
            extra = [float(v) for v in np.round(np.arange(below + fine, first, fine), 6)
                     if below < v < first]
            rows += _rows(ex, evaluator, extra, name)
    return pd.DataFrame(rows).sort_values("velocity_m_s", ignore_index=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sets", default=",".join(SETS))
    parser.add_argument("--low", type=float, default=1.0)
    parser.add_argument("--high", type=float, default=12.0)
    parser.add_argument("--step", type=float, default=0.25)
    parser.add_argument("--fine", type=float, default=0.02)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", default=str(ROOT / "tests" / "data" / "margin_curves"))
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for name in args.sets.split(","):
        table = curve(name, args.low, args.high, args.step, args.fine, args.workers)
        table.to_csv(out / f"{name}.csv", index=False)
        flips = int((table["ignited"].astype(int).diff().abs() > 0).sum())
        print(f"{name}: {len(table)} velocities, verdict changes {flips} times; wrote "
              f"{out / f'{name}.csv'}", flush=True)


if __name__ == "__main__":
    main()
