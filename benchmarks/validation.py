"""Measure a parameter set the way docs/validation.md reports it, with the commands a user runs.

For one parameter file this runs, each through the ``pbxmat`` command line (so the numbers are
those a user gets):

- the critical-velocity search (1-12 m/s, tol 0.05 m/s) at each ``--cells`` count: the
  resolution table (docs/validation.md, "Resolution");
- a sweep over ``--velocities`` at the first cell count: verdict, first point, mechanism and
  time against velocity;
- the unconfined compression tests at 1e-3, 1e3 and 3e3 1/s and the triaxial test at
  ``--confinement`` (with hot spots: strength and ignition), the uniaxial tension test at
  1e-3 1/s (strength);
- one drop-weight run at ``--velocity`` (its crack_friction.png is the mechanism figure).

It prints the markdown tables and writes ``validation.json`` and every command's output into
``--out``.  A run takes about 10-20 minutes on 2 cores (the 160-cell search dominates).

    python benchmarks/validation.py --params data/pbx_hmx95.toml --out runs/validation
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

POINT_TESTS = (
    ("uniaxial-stress", 1.0e-3, 0.05, None),
    ("uniaxial-stress", 1.0e3, 0.05, None),
    ("uniaxial-stress", 3.0e3, 0.05, None),
    ("uniaxial-tension", 1.0e-3, 0.03, None),
)


def run(args: list[str], out: Path) -> tuple[dict, float]:
    """Run ``pbxmat ARGS --out OUT --json``; return its JSON summary and wall time [s]."""
    t0 = time.perf_counter()
    proc = subprocess.run(["pbxmat", *args, "--out", str(out), "--json"], capture_output=True,
                          text=True)
    wall = time.perf_counter() - t0
    if proc.returncode not in (0, 1):
        sys.exit(f"pbxmat {' '.join(args)} failed ({proc.returncode}): {proc.stderr.strip()}")
    return json.loads(proc.stdout), wall


def first_event(ev: dict) -> str:
    """'G crack 37.7 us' for an igniting evaluation, 'no' otherwise."""
    if not ev["ignited"]:
        return "no"
    return (f"{ev['first_ignition_point']} {ev['mechanism']} "
            f"{ev['ignition_time_s'] * 1e6:.1f} us")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default="data/pbx_hmx95.toml")
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--cells", default="40,20,80,160",
                    help="cell counts of the searches; the first is the sweep's")
    ap.add_argument("--velocities", default="3.0,3.5,4.0,4.5,5.0,6.3,7.7,8.9,11.0")
    ap.add_argument("--velocity", type=float, default=4.5, help="the single drop-weight run")
    ap.add_argument("--confinement", type=float, default=50e6,
                    help="lateral pressure of the triaxial test [Pa]")
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    try:
        a.out.mkdir(parents=True)
    except OSError as exc:  # an existing directory is never written into
        print(f"error: --out {a.out}: {exc.strerror}; allowed a new directory", file=sys.stderr)
        sys.exit(2)
    common = ["--params", a.params]
    cells = [int(c) for c in a.cells.split(",")]
    result: dict = {"params": a.params, "searches": {}, "points": []}

    print("| cells | critical velocity [m/s] | bracket [m/s] | first ignition | evaluations |"
          " wall [s] |\n|---|---|---|---|---|---|")
    for n in cells:
        s, wall = run(["critical-velocity", "--cells", str(n), "--workers", str(a.workers),
                       *common], a.out / f"critical_velocity_{n}")
        lowest = min((e for e in s["evaluations"] if e["ignited"]),
                     key=lambda e: e["velocity_m_s"], default=None)
        result["searches"][n] = {**s, "wall_s": wall}
        lo, hi = s["bracket_m_s"]
        print(f"| {n} | {s['critical_velocity_m_s']:.3f} | {lo:.3f}-{hi:.3f} | "
              f"{first_event(lowest) if lowest else '-'} | {s['n_evaluated']} | {wall:.0f} |",
              flush=True)

    s, wall = run(["sweep", "--velocities", a.velocities, "--cells", str(cells[0]),
                   "--workers", str(a.workers), *common], a.out / "sweep")
    result["sweep"] = s
    print("\n| v [m/s] | first ignition |\n|---|---|")
    for ev in s["evaluations"]:
        print(f"| {ev['velocity_m_s']:g} | {first_event(ev)} |")

    print("\n| test | rate [1/s] | peak stress [MPa] | strain at peak | hot-spot ignition |\n"
          "|---|---|---|---|---|")
    tests = [*POINT_TESTS, ("triaxial", 1.0e3, 0.05, a.confinement)]
    for test, rate, strain, conf in tests:
        args = ["point", "--test", test, "--rate", f"{rate:g}", "--strain", f"{strain:g}",
                *common]
        if conf is not None:
            args += ["--confinement", f"{conf:g}"]
        if test == "uniaxial-tension":
            args.append("--no-hotspots")
        name = f"{test}_{rate:g}" + (f"_{conf:g}" if conf is not None else "")
        p, _ = run(args, a.out / name)
        ign = p.get("hotspot_ignition")
        result["points"].append({"test": test, "rate_1_s": rate, "confinement_Pa": conf, **p})
        label = test + (f" ({conf / 1e6:g} MPa)" if conf is not None else "")
        ign_text = ("-" if test == "uniaxial-tension" else
                    "no" if ign is None else f"{ign['mechanism']} at {ign['time_s'] * 1e6:.1f} us")
        print(f"| {label} | {rate:g} | {abs(p['peak_stress_Pa']) / 1e6:.1f} | "
              f"{abs(p['strain_at_peak']):.4f} | {ign_text} |")

    d, _ = run(["dropweight", "--velocity", f"{a.velocity:g}", "--cells", str(cells[0]),
                *common], a.out / "dropweight")
    result["dropweight"] = d
    (a.out / "validation.json").write_text(json.dumps(result, indent=1, default=str) + "\n")
    print(f"\nwrote {a.out}/validation.json")


if __name__ == "__main__":
    main()
