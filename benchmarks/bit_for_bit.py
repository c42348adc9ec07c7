"""Exact comparison of drop-weight evaluations between two checkouts (docs/same_answers.md).

``dump`` runs the evaluator of the critical-velocity search (``DropWeightEvaluator.run``) at
some velocities with the checkout it is run from and pickles, per velocity, every point's
history table, every array of the column's cells and the run summary.  ``compare`` reads two
dumps and says, per velocity, whether they are equal bit for bit (NaN equal to NaN; the wall
times of the summaries left out), naming the first difference otherwise.

    PYTHONPATH=OLD python benchmarks/bit_for_bit.py dump old.pkl --params OLD/data/pbx_hmx95.toml
    PYTHONPATH=NEW python benchmarks/bit_for_bit.py dump new.pkl --params OLD/data/pbx_hmx95.toml
    python benchmarks/bit_for_bit.py compare old.pkl new.pkl

Defaults: 3.0, 4.135, 4.5 and 6.0 m/s, 40 cells, 300 us, the checkout's shipped parameters.
"""

from __future__ import annotations

import argparse
import json
import pickle
import re
import sys
from typing import Any

import numpy as np


def dump(path: str, params_file: str | None, velocities: list[float], cells: int,
         duration_s: float) -> None:
    from criteria.dropweight import DropWeightEvaluator
    from pbxmat.parameters import load_parameters

    evaluator = DropWeightEvaluator.from_parameters(load_parameters(params_file), cells=cells,
                                                    duration_s=duration_s)
    out = {}
    for v in velocities:
        run = evaluator.run(v)
        out[v] = {"summary": run.summary,
                  "history": {n: r.history for n, r in run.points.items()},
                  "column": dict(getattr(run.result, "cells", {}))}
        print(f"{v:g} m/s done", file=sys.stderr, flush=True)
    with open(path, "wb") as stream:
        pickle.dump(out, stream)


def _summary_text(summary: dict[str, Any]) -> str:
    text = json.dumps(summary, sort_keys=True, default=str)
    return re.sub(r'"wall_time_s": [0-9.eE+-]+', "", text)


def difference(a: dict[str, Any], b: dict[str, Any]) -> str | None:
    """The first difference between two velocities' dumps, or None."""
    for name, table in a["history"].items():
        other = b["history"].get(name)
        if other is None or list(table.columns) != list(other.columns):
            return f"point {name}: columns differ"
        for column in table.columns:
            if not np.array_equal(table[column].to_numpy(), other[column].to_numpy(),
                                  equal_nan=True):
                return f"point {name}: {column}"
    for key, values in a["column"].items():
        if not np.array_equal(values, b["column"].get(key), equal_nan=True):
            return f"column cells: {key}"
    if _summary_text(a["summary"]) != _summary_text(b["summary"]):
        return "run summary"
    return None


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    d = sub.add_parser("dump")
    d.add_argument("path")
    d.add_argument("--params", default=None)
    d.add_argument("--velocities", default="3.0,4.135,4.5,6.0")
    d.add_argument("--cells", type=int, default=40)
    d.add_argument("--duration", type=float, default=300e-6)
    c = sub.add_parser("compare")
    c.add_argument("old")
    c.add_argument("new")
    args = parser.parse_args()
    if args.command == "dump":
        dump(args.path, args.params, [float(v) for v in args.velocities.split(",")],
             args.cells, args.duration)
        return 0
    with open(args.old, "rb") as stream:
        old = pickle.load(stream)
    with open(args.new, "rb") as stream:
        new = pickle.load(stream)
    differ = 0
    for v in old:
        why = "not in the new dump" if v not in new else difference(old[v], new[v])
        print(f"{v:g} m/s: " + ("bit for bit" if why is None else f"DIFFERENT ({why})"))
        differ += why is not None
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
