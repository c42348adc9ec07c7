"""Calibration fit: parameter recovery within uncertainty, closed-form least squares, bounds,
non-convergence and non-identifiability statements (cheap analytic forward models)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pbxmat.calibration.data import Dataset, default_meta_path, load_dataset
from pbxmat.calibration.fit import calibrate, parameter_bounds, resolve_names
from pbxmat.calibration.synthetic import SyntheticTest, write_synthetic
from pbxmat.errors import InputError
from pbxmat.output import dumps
from pbxmat.parameters import Parameters, load_parameters, shipped_file

RATES = {"qs": 1.0e-3, "mid": 1.0e2, "hop": 2.0e3}
TRUE = {"plasticity.sigma0": 120.0e6, "plasticity.h": 80.0e6, "plasticity.C_JC": 0.08}


def jc_forward(params: Parameters, test_type: str, rate: float, strain: float,
               n_out: int) -> tuple[np.ndarray, np.ndarray]:
    """Analytic stand-in: harmonic blend of E eps and the Johnson-Cook strength of docs/model.md
    section 4."""
    eps = np.linspace(0.0, strain, n_out)
    pl = params.plasticity
    y = (pl.sigma0 + pl.h * eps ** pl.n_JC) * (1.0 + pl.C_JC * np.log(max(rate / pl.eps_dot0,
                                                                             1.0)))
    return eps, params.E * eps * y / (params.E * eps + y)


def softening_forward(params: Parameters, test_type: str, rate: float, strain: float,
                      n_out: int) -> tuple[np.ndarray, np.ndarray]:
    """jc_forward times exp(-eps / 0.02): a curve with a peak, for key-point tests."""
    eps, sig = jc_forward(params, test_type, rate, strain, n_out)
    return eps, sig * np.exp(-eps / 0.02)


def write_curves(tmp_path: Path, params: Parameters, forward, noise: float, seed: int,
                 n_points: int = 25, strain: float = 0.05) -> Dataset:
    """Synthetic curves made by ``forward`` at TRUE plus seeded noise (fraction of peak)."""
    tests = [SyntheticTest(name, rate, 293.0, "uniaxial-stress", strain)
             for name, rate in RATES.items()]
    return write_synthetic(tmp_path / f"curves{seed}.csv", params, tests, truth=TRUE,
                           forward=forward, n_points=n_points, noise=noise, seed=seed)


@pytest.fixture(scope="module")
def base() -> Parameters:
    # the fitter's truths (TRUE) and bounds are sized around the v3 set's strong matrix
    return load_parameters(shipped_file("pbx_hmx95_v3.toml"))


def test_recovers_known_parameters_within_their_uncertainty(tmp_path: Path,
                                                            base: Parameters) -> None:
    data = write_curves(tmp_path, base, jc_forward, noise=0.01, seed=3)
    fit = calibrate(data, base, ["sigma0", "h", "C"], forward=jc_forward)
    assert fit.converged and fit.identifiable and not fit.at_bound
    # the residual variance estimate recovers the noise put in: r_i = 0.01 P / (P sqrt(25))
    s2 = 2.0 * fit.cost / (fit.n_residuals - 3)
    assert 0.5 < s2 / (0.01 ** 2 / 25) < 2.0
    assert fit.cost < 0.05 * fit.initial_cost
    for name, true in TRUE.items():
        assert abs(fit.values[name] - true) < 3.0 * fit.standard_errors[name], name
        assert fit.standard_errors[name] < 0.2 * true
    # sigma0 and h trade off along each curve: strongly anti-correlated
    assert fit.correlation[0, 1] < -0.5
    np.testing.assert_allclose(np.diag(fit.correlation), 1.0)
    again = calibrate(data, base, ["sigma0", "h", "C"], forward=jc_forward)
    assert again.values == fit.values and again.cost == fit.cost  # deterministic


def test_standard_errors_match_the_scatter_over_noise_seeds(tmp_path: Path,
                                                           base: Parameters) -> None:
    fits = [calibrate(write_curves(tmp_path, base, jc_forward, 0.02, seed), base,
                      ["sigma0", "C"], forward=jc_forward, bounds=None) for seed in range(40)]
    for name in ("plasticity.sigma0", "plasticity.C_JC"):
        values = np.array([f.values[name] for f in fits])
        se = np.array([f.standard_errors[name] for f in fits])
        # h is held at its (wrong) start value, so compare scatter, not bias
        ratio = values.std(ddof=1) / se.mean()
        assert 0.7 < ratio < 1.4, (name, ratio)


def test_linear_model_gives_the_closed_form_least_squares(tmp_path: Path,
                                                         base: Parameters) -> None:
    def linear(params, test_type, rate, strain, n_out):
        eps = np.linspace(0.0, strain, n_out)
        return eps, params.plasticity.sigma0 * eps / (eps + 0.01) + params.plasticity.h * eps

    data = write_curves(tmp_path, base, linear, noise=0.03, seed=7)
    # n_out = 26: the model grid is the data grid, so no interpolation error enters
    fit = calibrate(data, base, ["sigma0", "h"], forward=linear, n_out=26, tol=1e-12,
                    max_evaluations=100)
    # brute force: the same weighted residuals written as a linear system A x = b
    a_rows, b_rows = [], []
    for test in data.tests:
        w = 1.0 / (test.peak_stress * np.sqrt(test.strain.size))
        a_rows.append(np.column_stack([test.strain / (test.strain + 0.01), test.strain]) * w)
        b_rows.append(test.stress * w)
    a, b = np.vstack(a_rows), np.concatenate(b_rows)
    x, res, *_ = np.linalg.lstsq(a, b, rcond=None)
    np.testing.assert_allclose([fit.values["plasticity.sigma0"], fit.values["plasticity.h"]], x,
                               rtol=1e-6)
    cov = res[0] / (b.size - 2) * np.linalg.inv(a.T @ a)
    np.testing.assert_allclose(fit.covariance, cov, rtol=1e-3)
    assert fit.cost == pytest.approx(0.5 * res[0], rel=1e-8)


def test_bounds_are_honoured_at_every_evaluation(tmp_path: Path, base: Parameters) -> None:
    data = write_curves(tmp_path, base, jc_forward, noise=0.0, seed=1)
    seen = []

    def spy(params, *args):
        seen.append(params.plasticity.sigma0)
        return jc_forward(params, *args)

    fit = calibrate(data, base, ["sigma0", "h"], forward=spy,
                    bounds={"sigma0": (130.0e6, 200.0e6)})
    assert min(seen) >= 130.0e6 and max(seen) <= 200.0e6
    assert fit.values["plasticity.sigma0"] == pytest.approx(130.0e6, rel=1e-6)
    assert fit.converged
    assert fit.at_bound == ("plasticity.sigma0",)
    assert "on a bound: plasticity.sigma0" in fit.statement()


def test_budget_exhausted_says_not_converged(tmp_path: Path, base: Parameters) -> None:
    data = write_curves(tmp_path, base, jc_forward, noise=0.01, seed=2)
    fit = calibrate(data, base, ["sigma0", "h", "C"], forward=jc_forward, max_evaluations=2)
    assert not fit.converged and fit.status == 0
    assert fit.statement().startswith("fit did NOT converge (status 0:")
    assert json.loads(dumps(fit.summary()))["converged"] is False


def test_unidentifiable_pair_is_reported_not_inverted(tmp_path: Path, base: Parameters) -> None:
    def sum_only(params, test_type, rate, strain, n_out):
        eps = np.linspace(0.0, strain, n_out)
        return eps, (params.plasticity.sigma0 + params.plasticity.h) * eps / (eps + 0.01)

    data = write_curves(tmp_path, base, sum_only, noise=0.01, seed=4)
    fit = calibrate(data, base, ["sigma0", "h"], forward=sum_only)
    assert not fit.identifiable
    assert all(np.isinf(s) for s in fit.standard_errors.values())
    assert fit.values["plasticity.sigma0"] + fit.values["plasticity.h"] == pytest.approx(
        200.0e6, rel=0.02)
    summary = json.loads(dumps(fit.summary()))
    assert summary["parameters"]["plasticity.h"]["standard_error"] is None
    assert "not all parameters identifiable" in fit.statement()


def test_key_points_fit_back_exactly(tmp_path: Path, base: Parameters) -> None:
    base = base.with_values({"plasticity.h": TRUE["plasticity.h"]})
    truth = base.with_values(TRUE)
    lines = ["test,peak stress [MPa],strain at peak [-],modulus [MPa]"]
    meta = ['[dataset]\nsource = "synthetic"\ndata_kind = "synthetic"\nlocation = "tests"\n'
            'description = ""\n']
    for name, rate in RATES.items():
        eps, sig = softening_forward(truth, "uniaxial-stress", rate, 0.08, 801)
        i = int(np.argmax(sig))
        lines.append(f"{name},{float(sig[i]) / 1e6!r},{float(eps[i])!r},")
        meta.append(f'[tests.{name}]\nstrain_rate = {rate!r}\ntemperature = 293.0\n'
                    'type = "uniaxial-stress"\nsource = "synthetic"\n')
    path = tmp_path / "keys.csv"
    path.write_text("\n".join(lines) + "\n")
    default_meta_path(path).write_text("\n".join(meta))
    data = load_dataset(path)
    fit = calibrate(data, base, ["sigma0", "C"], forward=softening_forward, n_out=801,
                    n_out_plot=50, tol=1e-10, max_evaluations=60)
    assert fit.converged
    assert fit.values["plasticity.sigma0"] == pytest.approx(120.0e6, rel=2e-3)
    assert fit.values["plasticity.C_JC"] == pytest.approx(0.08, rel=2e-3)
    assert set(fit.residuals["quantity"]) == {"peak stress [Pa]", "strain at peak [-]"}


def test_names_map_and_bad_names_are_rejected(base: Parameters) -> None:
    assert resolve_names(["sigma0", "h", "n", "C", "K0", "c0", "f0"]) == [
        "plasticity.sigma0", "plasticity.h", "plasticity.n_JC", "plasticity.C_JC", "crack.K0",
        "crack.c_init", "plasticity.f0"]
    assert resolve_names(["crack.mu_s", "plasticity.k_omega"]) == ["crack.mu_s",
                                                                   "plasticity.k_omega"]
    for bad, message in ((["sigma"], "unknown parameter 'sigma'"),
                         (["thermal.T0"], "set to each test's temperature"),
                         (["viscoelastic.G_n"], "not a scalar"),
                         (["h", "plasticity.h"], "named twice"), ([], "name at least one")):
        with pytest.raises(InputError, match=message):
            resolve_names(bad)


def test_bounds_intersect_schema_and_physics(base: Parameters) -> None:
    box = parameter_bounds(base, ["plasticity.C_JC", "crack.c_init", "plasticity.f0"])
    assert box["plasticity.C_JC"] == (1.0e-4, 0.5)
    assert box["crack.c_init"] == (1.0e-6, 0.99 * base.crack.a_cr)
    assert box["plasticity.f0"] == (0.0, 0.2)
    # no physical search bounds: the schema's (finite for every number)
    assert parameter_bounds(base, ["plasticity.k_omega"]) == {"plasticity.k_omega": (0.0, 10.0)}
    with pytest.raises(InputError, match="outside its search bounds"):
        parameter_bounds(base, ["plasticity.sigma0"], {"plasticity.sigma0": (1e6, 2e6)})
    assert parameter_bounds(base, ["plasticity.k_omega"], {"plasticity.k_omega": (-1.0, 5.0)}) \
        == {"plasticity.k_omega": (0.0, 5.0)}


def test_too_few_data_for_the_parameters(tmp_path: Path, base: Parameters) -> None:
    path = tmp_path / "one.csv"
    path.write_text("test,peak stress [MPa],strain at peak [-]\nqs,10.0,0.01\n")
    default_meta_path(path).write_text(
        '[dataset]\nsource = "s"\ndata_kind = "synthetic"\nlocation = "l"\n'
        '[tests.qs]\nstrain_rate = 1.0\ntemperature = 293.0\ntype = "uniaxial-stress"\n'
        'source = "s"\n')
    with pytest.raises(InputError, match="2 data values cannot determine 3 parameters"):
        calibrate(load_dataset(path), base, ["sigma0", "h", "C"], forward=jc_forward)


def test_fitted_parameter_file_round_trips_with_c_sources(tmp_path: Path,
                                                          base: Parameters) -> None:
    data = write_curves(tmp_path, base, jc_forward, noise=0.01, seed=5)
    fit = calibrate(data, base, ["sigma0"], forward=jc_forward, date="2026-12-13")
    out = tmp_path / "fitted.toml"
    out.write_text(fit.params.to_toml("fitted"))
    again = load_parameters(out)
    assert again.plasticity.sigma0 == fit.values["plasticity.sigma0"]
    source = again.source("plasticity.sigma0")
    assert source.startswith("[C] fitted by pbxmat calibrate to synthetic: made by "
                             "pbxmat.calibration.synthetic with forward model jc_forward at "
                             "plasticity.sigma0 = 1.2e+08")
    assert "NOT measured data on 2026-12-13, objective " in source
    assert again.plasticity.h == base.plasticity.h


def test_figure_has_one_panel_per_strain_rate(tmp_path: Path, base: Parameters) -> None:
    from matplotlib.image import imread

    from pbxmat.calibration.report import plot_fit

    data = write_curves(tmp_path, base, jc_forward, noise=0.01, seed=6)
    fit = calibrate(data, base, ["sigma0"], forward=jc_forward)
    image = imread(plot_fit(fit, tmp_path / "fit.png"))
    assert image.shape[1] == round(4.2 * len(RATES) * 120)  # 4.2 in per panel at 120 dpi
    assert image.shape[0] == round(3.8 * 120)


K0_BASE = 2.8e5  # [Pa m^0.5] the v3 set's K0, the data's truth


def _crack_forward(weight: float, power: int):
    """jc_forward times 1 + weight (K0 / K0_base - 1)^power: the data's dependence on K0."""
    def forward(params: Parameters, test_type: str, rate: float, strain: float,
                n_out: int) -> tuple[np.ndarray, np.ndarray]:
        eps, sig = jc_forward(params, test_type, rate, strain, n_out)
        return eps, sig * (1.0 + weight * (params.crack.K0 / K0_BASE - 1.0) ** power)
    return forward


def test_a_single_weak_parameter_is_reported_undetermined(tmp_path: Path,
                                                          base: Parameters) -> None:
    # one parameter: its single singular value is always the largest, so the rank test passes;
    # at the minimum of a weak quadratic the data fix K0 to nothing like its value
    assert base.crack.K0 == K0_BASE
    weak = _crack_forward(1e-3, 2)
    data = write_curves(tmp_path, base, weak, noise=0.01, seed=5)
    fit = calibrate(data, base.with_values(TRUE), ["K0"], forward=weak)
    se, value = fit.standard_errors["crack.K0"], fit.values["crack.K0"]
    assert fit.converged and not fit.at_bound
    assert np.isfinite(se) and se > value
    assert fit.undetermined == ("crack.K0",) and not fit.identifiable
    assert "standard error above 1 x the value for crack.K0" in fit.statement()
    assert json.loads(dumps(fit.summary()))["undetermined"] == ["crack.K0"]
    # the same parameter with a strong linear dependence is determined
    strong = _crack_forward(0.5, 1)
    data = write_curves(tmp_path, base, strong, noise=0.01, seed=6)
    fit = calibrate(data, base.with_values({**TRUE, "crack.K0": 3.0e5}), ["K0"], forward=strong)
    assert fit.identifiable and fit.undetermined == ()
    assert fit.standard_errors["crack.K0"] < 0.05 * fit.values["crack.K0"]
    assert abs(fit.values["crack.K0"] - K0_BASE) < 3.0 * fit.standard_errors["crack.K0"]
