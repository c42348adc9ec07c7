"""Cost of one candidate of a target calibration, and of a whole calibration
(docs/calibration.md section 5).

What is measured: every experiment of every target of a targets file (the shipped
``data/calibration/targets_pbx_hmx95.toml`` by default) run once on one parameter set (the
shipped one by default), serially in this process, each timed, with its drop-weight
evaluations counted.  A reference drop-weight evaluation (40 cells, 300 us, 4.5 m/s) is timed
before every experiment, so each cost is also given in reference evaluations (the ratio is
what survives a loaded machine: both are measured alternately in one process).  With several
``--cells`` (the command's --cells of the medium search) the experiments of every
configuration are run once and summed per configuration.

Then, per configuration: the value of every target on the set and its score, the CPU time
of stage A (cheap + medium tiers) and stage B (expensive), the longest single run of each,
and the wall time of a calibration with the given design sizes on ``--workers`` cores,
estimated as

- design, stage A: (n_design + 1) x A_cpu / W (one batch, the runs packed on W workers);
- design, stage B: full_budget x max(B_longest, B_cpu / W) (one candidate at a time; at most);
- optimiser: the local runs go side by side, so max_evals x (max(A_longest, starts x A_cpu / W)
  + f x max(B_longest, starts x B_cpu / W)), for a share f of the optimiser's candidates taken
  through stage B (0, 0.25 and 1 shown).

Usage::

    python benchmarks/calibration_targets.py [--cells 40,80] [--params FILE]
        [--targets FILE] [--workers 2] [--n-design 64] [--starts 2] [--max-evals 100]
        [--full-budget 8] [--csv PATH]
"""

from __future__ import annotations

import argparse
import time

import pandas as pd

from criteria.calibration.quantities import Shot
from criteria.calibration.search import STAGE_A, STAGE_B
from criteria.calibration.targets import load_targets, score
from criteria.dropweight import DropWeightEvaluator, DropWeightSearch
from criteria.executor import Outcome
from pbxmat.errors import SolverError
from pbxmat.parameters import load_parameters, shipped_file

#: one 40-cell evaluation on the shipped set on an idle 2-core machine, as the README states
#: it (benchmarks/readme.py) [s]: the hours of a calibration at that speed
README_EVALUATION_S = 0.876


def reference_time(params) -> float:
    """Wall time of one drop-weight evaluation at 40 cells, 300 us, 4.5 m/s [s]."""
    evaluate = DropWeightEvaluator.from_parameters(params, cells=40, duration_s=300e-6)
    start = time.perf_counter()
    evaluate(4.5)
    return time.perf_counter() - start


def measure(experiment, params) -> tuple[dict, Outcome]:
    """One experiment's wall time [s], its drop-weight evaluations and what it gave, and its
    outcome."""
    ref = reference_time(params)
    start = time.perf_counter()
    try:
        record = experiment(params)
        outcome, note = Outcome(record), ""
    except SolverError as exc:
        record, note = None, f"solver failure: {exc}"
        outcome = Outcome(None, str(exc))
    wall = time.perf_counter() - start
    if isinstance(experiment, DropWeightSearch):
        evaluations = len(record.evaluations) if record else None
        note = note or f"{record.status}, critical {record.critical_m_s}"
    else:
        evaluations = 1 if isinstance(experiment, Shot) else 0
    return {"experiment": experiment.describe(), "wall_s": wall, "reference_s": ref,
            "in_reference": wall / ref, "evaluations": evaluations, "note": note}, outcome


def stages(targets) -> dict[str, tuple]:
    """The experiments stage A runs, and those stage B adds (a run of both is made once)."""
    a = targets.experiments(STAGE_A)
    return {"A": a, "B": tuple(e for e in targets.experiments(STAGE_B) if e not in a)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cells", default="40,80")
    parser.add_argument("--params", default=None)
    parser.add_argument("--targets", default=str(shipped_file("calibration")
                                                 / "targets_pbx_hmx95.toml"))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--n-design", type=int, default=64)
    parser.add_argument("--starts", type=int, default=2)
    parser.add_argument("--max-evals", type=int, default=100)
    parser.add_argument("--full-budget", type=int, default=8)
    parser.add_argument("--csv", default=None)
    args = parser.parse_args()
    params = load_parameters(args.params)
    configs = {int(c): load_targets(args.targets, cells=int(c)) for c in args.cells.split(",")}
    stage_of: dict = {}
    for cells, targets in configs.items():
        for stage, runs in stages(targets).items():
            for e in runs:
                stage_of.setdefault(e, set()).add((cells, stage))
    reference_time(params)  # compiled kernels loaded before anything is timed
    rows, results = [], {}
    for k, (experiment, uses) in enumerate(stage_of.items(), start=1):
        row, results[experiment] = measure(experiment, params)
        row["used_by"] = ", ".join(f"{c} cells stage {s}" for c, s in sorted(uses))
        rows.append(row)
        print(f"[{k}/{len(stage_of)}] {row['experiment']}: {row['wall_s']:.2f} s "
              f"({row['in_reference']:.2f} reference evaluations) {row['note']}", flush=True)
    table = pd.DataFrame(rows)
    if args.csv:
        table.to_csv(args.csv, index=False)
    ref = table["reference_s"].median()
    print(f"\nreference evaluation (40 cells, 4.5 m/s): median {ref:.3f} s over {len(table)}")
    W = args.workers
    for cells, targets in configs.items():
        print(f"\n--cells {cells}: the targets on this set")
        assessments = [t.assess(results) for t in targets.targets]
        for t, a in zip(targets.targets, assessments, strict=True):
            verdict = "holds" if a.holds else f"violation {a.violation:.3g}"
            print(f"  {t.name}: {a.text} [target {t.describe()}] {verdict}")
        print(f"  score {score(assessments):.4g}")
        costs = {}
        for stage, runs in stages(targets).items():
            own = table[[e in runs for e in stage_of]]  # the rows of this stage
            cpu, longest = own["in_reference"].sum(), own["in_reference"].max()
            evals = int(own["evaluations"].fillna(0).sum())
            costs[stage] = (cpu, longest)
            print(f"  stage {stage}: {len(own)} runs, {evals} drop-weight evaluations, "
                  f"CPU {cpu:.1f} reference evaluations ({cpu * ref:.0f} s here), longest run "
                  f"{longest:.1f} ({longest * ref:.0f} s)")
        (a_cpu, a_long), (b_cpu, b_long) = costs["A"], costs["B"]
        a_one, b_one = max(a_long, a_cpu / W), max(b_long, b_cpu / W)
        design = (args.n_design + 1) * a_cpu / W + args.full_budget * b_one
        print(f"  one candidate on {W} workers: stage A {a_one:.1f}, stage B {b_one:.1f}, "
              f"both {a_one + b_one:.1f} reference evaluations")
        print(f"  design ({args.n_design} + 1 points, {args.full_budget} through stage B): "
              f"{design:.0f} reference evaluations = {design * ref / 3600:.2f} h here")
        a_step = max(a_long, args.starts * a_cpu / W)
        b_step = max(b_long, args.starts * b_cpu / W)
        for f in (0.0, 0.25, 1.0):
            opt = args.max_evals * (a_step + f * b_step)
            total = design + opt
            print(f"  + optimiser ({args.starts} x {args.max_evals}, share {f:g} through stage "
                  f"B): {opt:.0f}; total {total:.0f} reference evaluations = "
                  f"{total * ref / 3600:.2f} h here, {total * README_EVALUATION_S / 3600:.2f} h "
                  f"at {README_EVALUATION_S} s per reference evaluation")


if __name__ == "__main__":
    main()
