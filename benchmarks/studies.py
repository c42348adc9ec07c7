"""Benchmark: the throughput of studies, this checkout beside a baseline environment: a 30-shot
Bruceton campaign and the Sobol' example of docs/sensitivity.md (section 9.2) at a reduced n.

What is measured: the wall time of each command as a user runs it (interpreter start, imports,
the work, the outputs) and what it found, new and baseline alternately, ``--repeat`` times each
(median):

- ``pbxmat campaign --design bruceton --shots 30 --start 2.09 --step 0.01 --seed 1`` (the
  README's example on the v4 default: one replicate on the default 2 workers), with its H50
  and shot count;
- ``pbxmat sensitivity --ranges data/sensitivity/calibrated_top4.toml --method sobol --n N
  --no-second-order --quantity critical-velocity --low 1 --high 12 --tol 0.1 --seed 1`` with
  ``--n`` = ``--sobol-n`` (default 4: 4 x 6 = 24 searches, against the docs' 64: 384), with its
  searches, drop-weight runs and the first indices.  The full study's time scales with the
  searches (docs/sensitivity.md 9.3: 5.3 s per search at n = 64).

Both environments use their usual kernel caches (run a command once in each before, or expect
the first repetition to include a compile).  Each runs on its own parameters (``--baseline-root``
passes the baseline checkout's own data/pbx_hmx95.toml); ``--params FILE`` gives the new code
another file.  The shipped set of 1b2f049 is this checkout's data/pbx_hmx95_v3.toml (the same
values, with the v4 sliding off), so ``--params data/pbx_hmx95_v3.toml`` compares the code on the
same material; without it the new code runs the v4 default, whose searches and shots differ.

Usage::

    python benchmarks/studies.py --baseline-root /tmp/pbxmat-base-1b2f049 [--repeat 3]
        [--sobol-n 4] [--skip-campaign] [--skip-sobol] [--params FILE] [--csv PATH]
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path
from typing import Any

import pandas as pd
from environments import (
    HERE,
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

CAMPAIGN = ["campaign", "--design", "bruceton", "--shots", "30", "--start", "2.09", "--step",
            "0.01", "--seed", "1"]
TOP4 = HERE.parent / "data" / "sensitivity" / "calibrated_top4.toml"
CAMPAIGN_BUDGET_S = 30.0  # the 30-shot Bruceton campaign on 2 cores [s]


def sobol(n: int) -> list[str]:
    return ["sensitivity", "--ranges", str(TOP4), "--method", "sobol", "--n", str(n),
            "--no-second-order", "--quantity", "critical-velocity", "--low", "1", "--high",
            "12", "--tol", "0.1", "--seed", "1"]


def run(env: Environment, args: list[str], out: Path) -> tuple[float, dict[str, Any]]:
    command = [*args, "--out", str(out), "--json"]
    if env.params:
        command += ["--params", env.params]
    wall, stdout, stderr, code = run_pbxmat(env, command)
    if code not in (0, 1):
        raise SystemExit(f"{stderr}\nerror: {env.name}: pbxmat {' '.join(command)} exited "
                         f"with status {code}")
    return wall, json.loads(stdout)


def campaign_row(env: Environment, out: Path) -> dict[str, Any]:
    wall, s = run(env, CAMPAIGN, out)
    return {"environment": env.name, "study": "campaign", "wall [s]": wall,
            "found": f"H50 {s.get('H50_m')} m, {s.get('evaluations')} shots, "
                     f"{s.get('goes')} goes"}


def sobol_row(env: Environment, out: Path, n: int) -> dict[str, Any]:
    wall, s = run(env, sobol(n), out)
    table = pd.read_csv(out / "samples.csv") if (out / "samples.csv").is_file() else None
    runs = int(table["evaluations"].sum()) if table is not None and "evaluations" in table \
        else None
    searches = len(table) if table is not None else None
    return {"environment": env.name, "study": f"sobol n={n}", "wall [s]": wall,
            "searches": searches, "drop-weight runs": runs,
            "found": json.dumps(s.get("indices", {}).get("ST", s.get("indices")))[:160]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs per study and environment")
    parser.add_argument("--sobol-n", type=int, default=4, help="Saltelli n of the Sobol' study")
    parser.add_argument("--skip-campaign", action="store_true")
    parser.add_argument("--skip-sobol", action="store_true")
    parser.add_argument("--skip-baseline", action="store_true", help="time the new code only")
    parser.add_argument("--params", default=None, metavar="FILE",
                        help="parameter file of the new code's runs [default: its shipped set]")
    add_baseline_option(parser)
    parser.add_argument("--csv", default=None, metavar="PATH", help="write the tables as CSV")
    args = parser.parse_args()
    new = current_environment().with_params(args.params)
    base = (None if args.skip_baseline
            else baseline_environment(args.baseline_python, args.baseline_root))
    envs = [new] if base is None else [new, base]
    for env in envs:
        print(env.source())
    rows = []
    with tempfile.TemporaryDirectory(prefix="pbxmat-studies-") as scratch:
        root = Path(scratch)
        for r in range(args.repeat):
            for env in envs:
                if not args.skip_campaign:
                    rows.append(campaign_row(env, root / f"campaign-{env.name}-{r}"))
                    print(f"  {env.name} campaign #{r + 1}: {rows[-1]['wall [s]']:.1f} s",
                          flush=True)
                if not args.skip_sobol:
                    rows.append(sobol_row(env, root / f"sobol-{env.name}-{r}", args.sobol_n))
                    print(f"  {env.name} sobol #{r + 1}: {rows[-1]['wall [s]']:.1f} s, "
                          f"{rows[-1]['drop-weight runs']} runs", flush=True)
    every = pd.DataFrame(rows)
    summary = []
    for study, frame in every.groupby("study", sort=False):
        wall = {e: median(list(frame[frame["environment"] == e]["wall [s]"]))
                for e in ("new", "baseline")}
        summary.append({"study": study, "new median [s]": wall["new"],
                        "baseline median [s]": wall["baseline"],
                        "ratio baseline/new": ratio(wall["baseline"], wall["new"])})
    table = pd.DataFrame(summary)
    print_table(every, "every run")
    print_table(table, f"Studies: median of {args.repeat}, alternating new and baseline")
    if not args.skip_campaign:
        wall = table[table["study"] == "campaign"]["new median [s]"].iloc[0]
        print(f"campaign budget: {wall:.1f} s against {CAMPAIGN_BUDGET_S:g} s "
              f"({'met' if wall < CAMPAIGN_BUDGET_S else 'NOT met'})")
    write_csv({"runs": every, "studies": table}, args.csv)


if __name__ == "__main__":
    main()
