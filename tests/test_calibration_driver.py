"""Calibration with the real material-point driver: recovery of a crack parameter from
synthetic unconfined curves, end to end through `pbxmat calibrate`."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner

from cli import main
from pbxmat.calibration.synthetic import SyntheticTest, write_synthetic
from pbxmat.parameters import load_parameters, shipped_file

TRUE_K0 = 2.0e5  # Pa m^0.5; the v3 start value is 2.8e5
V3 = shipped_file("pbx_hmx95_v3.toml")


@pytest.mark.slow
def test_driver_fit_recovers_k0_through_the_command(tmp_path: Path) -> None:
    """On the v3 set, whose unconfined curves the cracks shape; under the shipped v4 matrix
    the cracks grow little before 6 % strain and K0 hardly moves the curves."""
    base = load_parameters(V3)
    tests = [SyntheticTest("u200", 2.0e2, 293.0, "uniaxial-stress", 0.06),
             SyntheticTest("u2000", 2.0e3, 293.0, "uniaxial-stress", 0.06)]
    # 12 points + origin: with --n-out 13 the model grid is the data grid (no interpolation)
    write_synthetic(tmp_path / "d.csv", base, tests, truth={"crack.K0": TRUE_K0},
                    n_points=12, noise=0.01, seed=0)
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["calibrate", str(tmp_path / "d.csv"), "--params", str(V3),
                                       "--fit", "K0",
                                       "--out", str(out), "--n-out", "13", "--max-evals", "20",
                                       "--json"])
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())
    k0 = summary["parameters"]["crack.K0"]
    assert summary["converged"] and summary["identifiable"]
    assert abs(k0["value"] - TRUE_K0) < 3.0 * k0["standard_error"]
    assert k0["standard_error"] < 0.05 * TRUE_K0
    assert summary["cost"] < 0.1 * summary["initial_cost"]
    fitted = load_parameters(out / "fitted.toml")
    assert fitted.crack.K0 == k0["value"]
    assert fitted.source("crack.K0").startswith("[C] fitted by pbxmat calibrate to synthetic")
    residuals = pd.read_csv(out / "residuals.csv")
    assert set(residuals["test"]) == {"u200", "u2000"} and len(residuals) == 24
    assert (out / "fit.png").stat().st_size > 10_000
