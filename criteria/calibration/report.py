"""The outputs of a target calibration (docs/calibration.md section 6): calibration.csv,
report.json, score.png and calibrated.toml, and the printed block."""

from __future__ import annotations

from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import pandas as pd
from matplotlib.figure import Figure

from criteria.calibration.search import CalibrationResult, Candidate
from criteria.calibration.targets import display
from pbxmat.parameters import Parameters


def _value_column(target: Any) -> str:
    return f"{target.name} [{target.unit}]" if target.band is not None else target.name


def candidates_table(result: CalibrationResult) -> pd.DataFrame:
    """One row per candidate, in the order made: candidate, phase, complete, score (a lower bound
    when not complete), stage_a_score (its cheap and medium targets), the lever values [SI],
    each target's value (band targets: the number in its unit, empty when missing; expectation
    targets: the outcome's text) and violation, and notes (censored and missing targets, solver
    failures)."""
    rows = []
    for c in result.candidates:
        row: dict[str, Any] = {"candidate": c.index, "phase": c.phase, "complete": c.complete,
                               "score": c.score, "stage_a_score": c.stage_a}
        for lever in result.box.levers:
            row[f"{lever.name} [{lever.unit}]"] = c.values[lever.name]
        notes = []
        for t in result.targets.targets:
            a = c.assessments.get(t.name)
            if a is None:
                row[_value_column(t)] = row[f"{t.name} violation"] = None
                continue
            row[_value_column(t)] = a.value if t.band is not None else a.text
            row[f"{t.name} violation"] = a.violation
            if a.status != "ok":
                notes.append(f"{t.name} {a.status}: {a.text}")
        notes += [f"failed: {f}" for f in c.failures]
        row["notes"] = "; ".join(notes)
        rows.append(row)
    return pd.DataFrame(rows)


def _assessment_record(result: CalibrationResult, c: Candidate, name: str) -> dict[str, Any]:
    t = next(t for t in result.targets.targets if t.name == name)
    a = c.assessments[name]
    return {**t.as_summary(), "value": a.value, "text": a.text, "status": a.status,
            "target": t.describe(), "holds": a.holds, "miss": a.miss,
            "miss_text": None if not a.miss else display(a.miss, t.unit),
            "violation": a.violation, "contribution": a.contribution}


def moved_values(result: CalibrationResult) -> dict[str, dict[str, Any]]:
    """The levers whose best value differs from the starting set's: start, value, unit, the
    lever's range and its source."""
    out = {}
    for lever in result.box.levers:
        start, value = float(result.params.get(lever.name)), result.best.values[lever.name]
        if value != start:
            out[lever.name] = {"start": start, "value": value, "unit": lever.unit,
                               "range": lever.describe(), "source": lever.source}
    return out


def calibration_report(result: CalibrationResult, model: dict[str, Any]) -> dict[str, Any]:
    """report.json: per target of the best set its value, target, whether it holds and by how
    much it misses; the score; the moved values; the search's settings and counts."""
    best = result.best
    targets = {t.name: _assessment_record(result, best, t.name) for t in result.targets.targets}
    complete = [c for c in result.candidates if c.complete]
    return {
        "targets_file": str(result.targets.path), "name": result.targets.name,
        "score": best.score,
        "best_candidate": {"candidate": best.index, "phase": best.phase},
        "holds": [n for n, r in targets.items() if r["holds"]],
        "misses": [n for n, r in targets.items() if not r["holds"]],
        "targets": targets,
        "moved": moved_values(result),
        "levers": [{"name": lv.name, "range": lv.describe(), "source": lv.source,
                    "value": best.values[lv.name]} for lv in result.box.levers],
        "search": {**result.settings.as_summary(),
                   "candidates": len(result.candidates), "complete": len(complete),
                   "model_runs": result.runs, "failed_runs": result.failed_runs,
                   "local_runs": [r.__dict__ for r in result.local_runs]},
        "model": model,
        "wall_time_s": result.wall_time_s,
    }


def score_figure(result: CalibrationResult, path: str | Path) -> None:
    """score.png: the score of every candidate in the order made (filled: complete; open: stage
    A only, a lower bound) with the running best, and the weighted violation of each target of
    the best set."""
    fig = Figure(figsize=(12, 4.5))
    ax, bars = fig.subplots(1, 2, gridspec_kw={"width_ratios": [3, 2]})
    phases = list(dict.fromkeys(c.phase for c in result.candidates))
    for k, phase in enumerate(phases):
        own = [c for c in result.candidates if c.phase == phase]
        for complete, style in ((True, {}), (False, {"facecolors": "none"})):
            sel = [c for c in own if c.complete == complete]
            if sel:
                ax.scatter([c.index for c in sel], [c.score for c in sel], s=18,
                           edgecolors=f"C{k}", color=f"C{k}", **style,
                           label=f"{phase}{'' if complete else ' (stage A: lower bound)'}")
    running, best = [], float("inf")
    for c in result.candidates:
        best = min(best, c.score) if c.complete else best
        running.append(best)
    ax.step(range(len(running)), running, where="post", color="k", lw=1, label="best complete")
    scores = [c.score for c in result.candidates]
    if max(scores) > 10.0 * max(min(scores), 0.1):  # scores over decades
        ax.set_yscale("symlog", linthresh=0.1)
    ax.set_xlabel("candidate (order evaluated)")
    ax.set_ylabel("score: sum of weight x violation")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    names = list(result.targets.names)[::-1]
    contributions = [result.best.assessments[n].contribution for n in names]
    colors = ["tab:green" if result.best.assessments[n].holds else "tab:red" for n in names]
    bars.barh(names, contributions, color=colors)
    for k, n in enumerate(names):
        if result.best.assessments[n].holds:
            bars.annotate("holds", (0.0, k), xytext=(3, 0), textcoords="offset points",
                          va="center", fontsize=7, color="tab:green")
    bars.set_xlabel("weight x violation of the best set (green: holds)")
    bars.tick_params(axis="y", labelsize=7)
    fig.suptitle(f"target calibration: best score {result.best.score:.4g} (candidate "
                 f"#{result.best.index}, {result.best.phase}); {len(result.candidates)} "
                 "candidates", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def calibrated_parameters(result: CalibrationResult, date: str | None = None,
                          ) -> tuple[Parameters, str]:
    """The full parameter set with the best lever values, each moved value tagged [C] with the
    targets it was calibrated to, and the file's comment header (per target: holds or misses).
    """
    date = date or datetime.now(timezone.utc).date().isoformat()
    file = result.targets.path.name if result.targets.path else "targets"
    best = result.best
    moved = moved_values(result)
    targets = ", ".join(result.targets.names)
    sources = {n: (f"[C] calibrated by pbxmat calibrate --targets {file} on {date} within "
                   f"{m['range']}: best of {len(result.candidates)} candidates, score "
                   f"{best.score:.6g}, jointly to the targets {targets}")
               for n, m in moved.items()}
    calibrated = result.params.with_values({n: m["value"] for n, m in moved.items()}, sources)
    lines = ["Parameter set written by `pbxmat calibrate --targets`.",
             f"Targets: {file}" + (f" ({result.targets.name})" if result.targets.name else ""),
             f"Best of {len(result.candidates)} candidates (#{best.index}, {best.phase}); "
             f"score {best.score:.6g}",
             "Moved: " + (", ".join(moved) or "nothing")]
    for t in result.targets.targets:
        a = best.assessments[t.name]
        verdict = "holds" if a.holds else (f"misses by {display(a.miss, t.unit)}" if a.miss
                                           else f"misses (violation {a.violation:.3g})")
        lines.append(f"  {t.name}: {a.text}; target {t.describe()}: {verdict}")
    return calibrated, "\n".join(lines)


def write_outputs(result: CalibrationResult, directory: str | Path, summary_json: str,
                  date: str | None = None) -> list[str]:
    """Write calibration.csv, report.json (the given text), score.png and calibrated.toml into
    an existing directory; returns the names."""
    directory = Path(directory)
    candidates_table(result).to_csv(directory / "calibration.csv", index=False)
    (directory / "report.json").write_text(summary_json + "\n")
    score_figure(result, directory / "score.png")
    calibrated, header = calibrated_parameters(result, date)
    (directory / "calibrated.toml").write_text(calibrated.to_toml(header))
    return ["calibration.csv", "report.json", "score.png", "calibrated.toml"]


def report_text(report: dict[str, Any]) -> str:
    """The printed block: per target of the best set its value, target and verdict; the score;
    the moved values."""
    lines = [f"best set: candidate #{report['best_candidate']['candidate']} "
             f"({report['best_candidate']['phase']}), score {report['score']:.4g}; "
             f"{len(report['holds'])} of {len(report['targets'])} targets hold"]
    width = max(len(n) for n in report["targets"])
    for name, r in report["targets"].items():
        verdict = "holds" if r["holds"] else (f"misses by {r['miss_text']}" if r["miss_text"]
                                              else f"misses ({r['violation']:.3g})")
        lines.append(f"  {name:<{width}}  {r['text']}  [target {r['target']}]  {verdict}")
    lines.append("moved values:" if report["moved"] else "moved values: none")
    for name, m in report["moved"].items():
        lines.append(f"  {name} = {m['value']:.6g} {m['unit']} (start {m['start']:.6g}; "
                     f"{m['range']})")
    s = report["search"]
    lines.append(f"{s['candidates']} candidates ({s['complete']} complete), {s['model_runs']} "
                 f"model runs ({s['failed_runs']} failed), {report['wall_time_s']:.1f} s")
    return "\n".join(lines)
