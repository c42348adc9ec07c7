"""The ready-made direct tension test ``uniaxial-tension`` (pbxmat/point/loading.py): the mirror
of the unconfined compression test in the linear range, lateral faces free, and its peak
stress set by the spall cutoff when the cracks cannot grow; the command prints it."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from cli import main
from pbxmat.parameters import load_parameters
from pbxmat.point.driver import run_test
from pbxmat.point.loading import ready_made

PARAMS = load_parameters()


def test_tension_path_is_the_compression_path_reversed():
    tension, compression = (ready_made(t, 1e3, 0.02) for t in ("uniaxial-tension",
                                                               "uniaxial-stress"))
    assert tension.controls.keys() == compression.controls.keys() == {"zz"}
    np.testing.assert_array_equal(tension.time, compression.time)
    np.testing.assert_array_equal(tension.controls["zz"][1], -compression.controls["zz"][1])
    assert tension.controls["zz"][1][-1] == 0.02


def test_small_strain_tension_mirrors_compression():
    """At 1e-4 strain (1.4 MPa, no crack growth, no yield) the response is linear
    viscoelastic up to the EOS's curvature, so tension is compression with its sign flipped to
    about s_H times the strain."""
    up = run_test(PARAMS, "uniaxial-tension", rate=1e3, strain=1e-4, n_out=11).history
    down = run_test(PARAMS, "uniaxial-stress", rate=1e3, strain=1e-4, n_out=11).history
    peak = up["stress_zz [Pa]"].max()
    assert peak > 1e6
    np.testing.assert_allclose(up["stress_zz [Pa]"], -down["stress_zz [Pa]"], rtol=0,
                               atol=1e-3 * peak)
    for c in ("xx", "yy", "yz", "xz", "xy"):
        assert np.abs(up[f"stress_{c} [Pa]"]).max() < 1e-4 * peak


@pytest.mark.parametrize("p_spall", [1.0e6, 5.0e6])
def test_peak_tension_is_three_spall_pressures_when_the_cracks_cannot_grow(p_spall):
    """Uniaxial stress: p = -sigma_zz / 3, so the spall cutoff p >= -p_spall caps the axial
    stress at 3 p_spall (docs/model.md section 5); with K0 at the schema's maximum no crack
    grows before it."""
    params = PARAMS.with_values({"eos.p_spall": p_spall, "crack.K0": 1e8})
    result = run_test(params, "uniaxial-tension", rate=1e4, strain=0.01, n_out=21)
    stress = result.history["stress_zz [Pa]"].to_numpy()
    assert stress.max() == pytest.approx(3.0 * p_spall, rel=1e-4)
    assert result.summary["peak_stress_Pa"] == pytest.approx(stress.max(), rel=1e-12)
    assert result.history["crack_radius [m]"].iloc[-1] == pytest.approx(params.crack.c_init)


def test_point_command_runs_the_tension_test(tmp_path):
    # cracks that cannot grow and a matrix that cannot yield (the schema maxima): the peak is
    # the spall cap (the shipped weak matrix flows at 20.5 MPa, below it)
    out = tmp_path / "run"
    result = CliRunner().invoke(main, ["point", "--test", "uniaxial-tension", "--rate", "1e4",
                                       "--strain", "0.01", "--n-out", "21", "--no-hotspots",
                                       "-p", "crack.K0=1e8", "-p", "plasticity.sigma0=1e10",
                                       "--out", str(out), "--json"])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["loading_component"] == "zz"
    assert summary["peak_stress_Pa"] == pytest.approx(3.0 * PARAMS.eos.p_spall, rel=1e-4)
