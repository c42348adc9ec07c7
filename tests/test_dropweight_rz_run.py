"""The r-z model through the point driver, the run, the criteria and the command line."""

import json

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.io import netcdf_file

from cli import main
from criteria.dropweight import DropWeightEvaluator
from pbxmat.dropweight.run import model_options, run_dropweight
from pbxmat.errors import InputError
from pbxmat.parameters import load_parameters, shipped_file


@pytest.fixture(scope="module")
def run():
    return run_dropweight(load_parameters(), 6.0, model="rz", element_size=1e-3,
                          duration=60e-6, burn=False)


@pytest.fixture(scope="module")
def run_v3():
    # the v3 set's strong matrix: the v4 default's weak one swings its von Mises stress between
    # about 3 and 30 MPa within 1 us at B near 7 us, which the 1 us strain sampling cannot
    # follow (9.2 % of the peak at one sample, median 1.1 %; docs/rz.md, "Verification")
    return run_dropweight(load_parameters(shipped_file("pbx_hmx95_v3.toml")), 6.0, model="rz",
                          element_size=1e-3, duration=60e-6, burn=False)


def test_the_driver_reproduces_the_elements_stress(run_v3):
    """Each point's driver is strain driven by its element's full strain history, with the
    same material: it gives back the element's pressure and von Mises stress (the element
    takes forward-Euler multirate steps, the driver CVODE on the PCHIP path of the strain
    sampled every 1 us) within 2 % (pressure) and 4 % (von Mises, which the 1 us sampling of
    the ringing wave front moves most) of their peaks, on the axis (B) and at the wall (F)."""
    run = run_v3
    for name in ("B", "F"):
        h = run.histories[name]
        drv = run.points[name].history
        t = drv["time [s]"].to_numpy()
        for key, mine, tol in (("pressure [Pa]", h.pressure, 0.02),
                               ("von_mises [Pa]", h.von_mises, 0.04)):
            ours = np.interp(t, h.time, mine)
            assert np.abs(drv[key].to_numpy() - ours).max() < tol * np.abs(ours).max()
    assert run.summary["model"] == "rz" and run.summary["tablet_elements"] == [10, 5]
    assert run.histories["F"].tau_wall.max() > 0.0 and run.histories["A"].tau_wall.max() == 0.0


def test_evaluator_runs_the_rz_model():
    ev = DropWeightEvaluator.from_parameters(load_parameters(), model="rz", element_size_m=1e-3,
                                             duration_s=20e-6)
    assert ev.settings == {"model": "rz", "element_size_m": 1e-3}
    e = ev(4.0)
    assert not e.ignited and len(e.payload["points"]) == 7


def test_model_options_refuse_the_other_models_setting():
    assert model_options("column") == {"cells": 40}
    assert model_options("rz") == {"element_size": 0.5e-3}
    with pytest.raises(InputError, match="element_size"):
        model_options("column", element_size=1e-3)
    with pytest.raises(InputError, match="cells"):
        model_options("rz", cells=20)
    with pytest.raises(InputError, match="model"):
        model_options("2d")


def test_dropweight_rz_writes_fields_and_maps(tmp_path):
    out = tmp_path / "rz"
    r = CliRunner().invoke(main, ["dropweight", "--velocity", "4.5", "--model", "rz",
                                  "--element-size", "1e-3", "--duration", "32e-6",
                                  "--no-points", "--out", str(out), "--json"])
    assert r.exit_code == 0, r.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["model"] == "rz" and summary["ledger_closure"] < 0.01
    with netcdf_file(out / "fields.nc", "r", mmap=False) as nc:
        assert nc.variables["pressure"].shape == (65, 5, 10)  # every 0.5 us, z, r
        assert nc.variables["pressure"].units == b"Pa"
        assert np.asarray(nc.variables["pressure"][:]).max() > 1e8
    assert (out / "fields_030us.png").stat().st_size > 1000
    assert not (out / "fields_050us.png").exists()  # beyond the run


@pytest.mark.parametrize("args, word", [(["--model", "column", "--element-size", "1e-3"],
                                         "element_size"),
                                        (["--model", "rz", "--cells", "20"], "cells"),
                                        (["--model", "rz", "--element-size", "5e-3"],
                                         "element-size"),
                                        (["--model", "3d"], "model")])
def test_bad_model_options_are_one_line_exit_2(tmp_path, args, word):
    r = CliRunner().invoke(main, ["dropweight", "--velocity", "4.5", "--out",
                                  str(tmp_path / "x"), *args])
    assert r.exit_code == 2
    assert word in r.output and len(r.output.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()
