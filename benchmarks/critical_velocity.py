"""Benchmark: `pbxmat critical-velocity` end to end, this checkout beside a baseline environment,
and with 1, 2 and 4 workers (issue 14 items 4, 5).

What is measured: the wall time of the command as a user runs it, ``pbxmat critical-velocity
--out DIR --json`` on the shipped defaults (bracket 1-12 m/s, tol 0.05 m/s, 2 workers, 40
cells, 300 us), from the start of the process to its exit (interpreter start, imports, the
search, the outputs), with what it found: the number of drop-weight evaluations, the final
bracket, the critical velocity, the first ignition point and mechanism and the ignition time at
the upper bracket end (from its summary.json).

How: each environment's own ``pbxmat`` console script (beside its python) in a subprocess from
a neutral directory.  The new code first runs once on an empty numba cache (``NUMBA_CACHE_DIR``
on a fresh temporary directory, see ``pbxmat/kernel_cache.py``): the cold-cache run, reported
alone.  Then ``--repeat`` runs of the new code (on that now warm cache) alternate with runs of
the baseline, and the medians are compared (ratio baseline/new) and set against the 10 s
budget.  Last the new code with ``--workers`` 1 and 4 (the default runs stand for 2),
alternating between the counts; on a machine with fewer cores the command caps the count and
says so on stderr (the notice is shown in the table).

Each environment runs on its own shipped parameters (``--params FILE`` gives the new code
another file, e.g. data/pbx_hmx95_literature.toml, the set before the calibration of issue 13);
what each search found is in the table, since the number of evaluations and their cost depend
on where the threshold lies.

Usage::

    python benchmarks/critical_velocity.py [--repeat 3] [--workers-list 1,2,4]
        [--baseline-python PATH] [--skip-baseline] [--params FILE] [--csv PATH]

Quick check of the script itself (a cheap search, numbers not meaningful)::

    python benchmarks/critical_velocity.py --repeat 1 --skip-baseline --cells 20 \\
        --duration 60e-6 --tol 1
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
from pathlib import Path
from typing import Any

import pandas as pd
from environments import (
    Environment,
    add_baseline_option,
    baseline_environment,
    current_environment,
    median,
    print_table,
    ratio,
    run_pbxmat,
    write_csv,
)

BUDGET_S = 10.0  # issue 14 item 4: the search on the defaults on this 2-core machine [s]
DEFAULT_WORKERS = 2  # the command's default --workers


class Searches:
    """Runs of the command, each into its own output directory under ``root``."""

    def __init__(self, root: Path, options: list[str]) -> None:
        self.root = root
        self.options = options
        self.rows: list[dict[str, Any]] = []

    def run(self, env: Environment, label: str, workers: int | None = None) -> dict[str, Any]:
        out = self.root / f"run-{len(self.rows)}"
        args = ["critical-velocity", "--out", str(out), "--json", *self.options]
        if workers is not None:
            args += ["--workers", str(workers)]
        if env.params:
            args += ["--params", env.params]
        wall, _, stderr, code = run_pbxmat(env, args)
        if code != 0:
            raise SystemExit(f"{stderr}\nerror: {env.name}: pbxmat {' '.join(args)} exited with "
                             f"status {code}")
        summary = json.loads((out / "summary.json").read_text())
        lo, hi = summary["bracket_m_s"]
        upper = next(e for e in summary["evaluations"] if e["velocity_m_s"] == hi)
        notices = [line for line in stderr.splitlines() if line.startswith("notice")]
        row = {"environment": env.name, "run": label,
               "workers": DEFAULT_WORKERS if workers is None else workers,
               "wall [s]": wall, "evaluations": len(summary["evaluations"]),
               "bracket low [m/s]": lo, "bracket high [m/s]": hi,
               "critical velocity [m/s]": summary["critical_velocity_m_s"],
               "first ignition point": summary["first_ignition_point"],
               "mechanism": summary["mechanism"],
               "ignition time at high [us]": upper["ignition_time_s"] * 1e6,
               "notice": " ".join(notices) or "-"}
        self.rows.append(row)
        print(f"  {env.name} {label} (workers {row['workers']}): {wall:.1f} s, "
              f"{row['evaluations']} evaluations, bracket {lo:.4f}-{hi:.4f} m/s", flush=True)
        return row


def comparison_table(rows: pd.DataFrame) -> pd.DataFrame:
    """Median wall time of the default runs per environment and what they found."""
    cold = rows[rows["run"] == "cold cache"]
    default = rows[rows["run"].str.startswith("default")]
    runs = {name: default[default["environment"] == name] for name in ("new", "baseline")}
    wall = {name: median(list(r["wall [s]"])) for name, r in runs.items()}

    def found(frame: pd.DataFrame) -> str:
        if not len(frame):
            return "-"
        one = frame.iloc[0]
        text = (f"{one['bracket low [m/s]']:.4f}-{one['bracket high [m/s]']:.4f} m/s, "
                f"{one['evaluations']} evaluations, first ignition {one['first ignition point']} "
                f"({one['mechanism']}) at {one['ignition time at high [us]']:.2f} us")
        columns = ["bracket low [m/s]", "bracket high [m/s]", "evaluations"]
        return text if (frame[columns].nunique() == 1).all() else text + " (runs differ!)"

    def seconds(value: float) -> str:
        return "-" if math.isnan(value) else f"{value:.2f}"

    per_evaluation = {name: wall[name] / r["evaluations"].iloc[0] if len(r) else math.nan
                      for name, r in runs.items()}
    out = [
        ("search, median wall [s]", seconds(wall["new"]), seconds(wall["baseline"]),
         seconds(ratio(wall["baseline"], wall["new"]))),
        ("search, cold numba cache, once [s]", seconds(cold["wall [s]"].iloc[0]), "-", "-"),
        ("median wall / evaluations [s]", seconds(per_evaluation["new"]),
         seconds(per_evaluation["baseline"]),
         seconds(ratio(per_evaluation["baseline"], per_evaluation["new"]))),
        ("found", found(runs["new"]), found(runs["baseline"]), "-"),
        (f"budget {BUDGET_S:g} s", "met" if wall["new"] < BUDGET_S else "NOT met", "-", "-"),
    ]
    return pd.DataFrame(out, columns=["quantity", "new", "baseline", "ratio baseline/new"])


def workers_table(rows: pd.DataFrame) -> pd.DataFrame:
    new = rows[(rows["environment"] == "new") & (rows["run"] != "cold cache")]
    out = []
    for workers, runs in new.groupby("workers"):
        out.append({"--workers": workers, "median wall [s]": median(list(runs["wall [s]"])),
                    "runs": len(runs), "evaluations": runs["evaluations"].iloc[0],
                    "bracket high [m/s]": runs["bracket high [m/s]"].iloc[0],
                    "notice": runs["notice"].iloc[0]})
    return pd.DataFrame(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs per setting (median)")
    parser.add_argument("--workers-list", default="1,2,4", help="worker counts of the new code")
    add_baseline_option(parser)
    parser.add_argument("--skip-baseline", action="store_true", help="time the new code only")
    parser.add_argument("--params", default=None, metavar="FILE",
                        help="parameter file of the new code (default: its shipped one; the "
                             "baseline always runs on its own shipped parameters)")
    parser.add_argument("--csv", default=None, metavar="PATH", help="write the tables as CSV")
    cheap = parser.add_argument_group("cheaper searches for checking this script (the "
                                      "defaults are the command's shipped ones)")
    for option in ("--cells", "--duration", "--tol", "--low", "--high"):
        cheap.add_argument(option, default=None, help=f"passed to the command as {option}")
    args = parser.parse_args()
    if args.repeat < 1:
        parser.error("--repeat must be >= 1")
    options = [item for option in ("cells", "duration", "tol", "low", "high")
               if getattr(args, option) is not None
               for item in (f"--{option}", getattr(args, option))]
    counts = sorted({int(w) for w in args.workers_list.split(",")} - {DEFAULT_WORKERS})

    new = current_environment().with_params(args.params)
    base = (None if args.skip_baseline
            else baseline_environment(args.baseline_python, args.baseline_root))
    print(new.source())
    if base is not None:
        print(base.source())
    with tempfile.TemporaryDirectory(prefix="pbxmat-bench-") as scratch:
        root = Path(scratch)
        new = new.with_env(NUMBA_CACHE_DIR=str(root / "numba-cache"))
        searches = Searches(root, options)
        searches.run(new, "cold cache")
        for r in range(args.repeat):
            searches.run(new, f"default #{r + 1}")
            if base is not None:
                searches.run(base, f"default #{r + 1}")
        for r in range(args.repeat):
            for workers in counts:
                searches.run(new, f"workers #{r + 1}", workers)
    rows = pd.DataFrame(searches.rows)
    tables = {"runs": rows, "comparison": comparison_table(rows), "workers": workers_table(rows)}
    setting = " ".join(options) or "the shipped defaults"
    if new.params:
        setting += f" (new code: --params {new.params})"
    print_table(rows, f"pbxmat critical-velocity --out DIR --json {setting}: every run")
    print_table(tables["comparison"], f"The search on {setting}: median of {args.repeat}, "
                                      "alternating new and baseline")
    print_table(tables["workers"], "The new code's search with --workers (cold-cache run "
                                   "excluded)")
    write_csv(tables, args.csv)


if __name__ == "__main__":
    main()
