"""Least-squares calibration of [C] parameters against multi-rate compression data.

scipy.optimize.least_squares (trust-region reflective, bounded) over scaled variables
z_j = x_j / |x0_j| (x0: the starting parameter file), on the normalised residuals of
:class:`pbxmat.calibration.objective.MultiRateObjective`.  Uncertainty from the Jacobian J at
the solution (in z, mapped back to x):

    s^2 = 2 cost / (m - p),     cov = s^2 (J^T J)^-1,     se_j = sqrt(cov_jj),
    corr_jk = cov_jk / (se_j se_k)

(m residuals, p parameters; the usual linearised, residual-variance-scaled estimate).
Directions whose singular value is below ``1e-8`` times the largest are reported as not
identifiable (standard error infinite) instead of being inverted.  A parameter whose finite
standard error exceeds its fitted value (``UNDETERMINED_RSE``) is reported as not determined by
the data: the rank test alone cannot see a single weak parameter, whose one singular value is
always the largest.  See docs/data.md.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from datetime import datetime, timezone
from typing import Any, TextIO

import numpy as np
import pandas as pd
from scipy.optimize import least_squares

from pbxmat.calibration.data import Dataset
from pbxmat.calibration.objective import ForwardModel, MultiRateObjective, driver_forward
from pbxmat.errors import InputError
from pbxmat.parameters import SCHEMA, Parameters
from pbxmat.progress import ProgressBar

SHORT_NAMES: dict[str, str] = {
    "sigma0": "plasticity.sigma0",
    "h": "plasticity.h",
    "n": "plasticity.n_JC",
    "C": "plasticity.C_JC",
    "K0": "crack.K0",
    "c0": "crack.c_init",
    "f0": "plasticity.f0",
    "mu_s": "crack.mu_s",
}
"""Short names accepted by ``--fit`` (dotted ``section.name`` are accepted too)."""

PHYSICAL_BOUNDS: dict[str, tuple[float, float]] = {
    "plasticity.sigma0": (1.0e6, 2.0e9),
    "plasticity.h": (0.0, 2.0e9),
    "plasticity.n_JC": (0.05, 1.0),
    "plasticity.C_JC": (1.0e-4, 0.5),
    "crack.K0": (1.0e4, 5.0e6),
    "crack.c_init": (1.0e-6, math.inf),
    "plasticity.f0": (0.0, 0.2),
    "crack.mu_s": (0.0, 1.0),
}
"""Search bounds intersected with the schema ranges (SI units; reasons in docs/data.md).
crack.c_init is also capped at 0.99 a_cr (the schema's cross-check c_init < a_cr)."""

IDENTIFIABILITY_RCOND = 1.0e-8
"""Singular values of J below this fraction of the largest count as non-identifiable."""

UNDETERMINED_RSE = 1.0
"""A parameter off its bounds whose standard error exceeds this multiple of its fitted value's
magnitude is not determined by the data (its one-standard-error interval reaches zero or twice
the value: not even its order of magnitude is fixed)."""

AT_BOUND_RTOL = 1.0e-4
"""A fitted value closer to a bound than this fraction of its search interval is on the bound
(the trust-region-reflective iterates stay strictly inside and approach a bound asymptotically)."""


def resolve_names(names: Sequence[str]) -> list[str]:
    """Map short names (sigma0, h, n, C, K0, c0, f0, mu_s) or dotted names to dotted names.

    Raises
    ------
    InputError
        Unknown name, a non-scalar parameter, thermal.T0 (set per test), or a repeat.
    """
    out: list[str] = []
    for raw in names:
        name = raw.strip()
        dotted = SHORT_NAMES.get(name, name)
        section, _, key = dotted.partition(".")
        fieldspec = SCHEMA.get(section, {}).get(key)
        if fieldspec is None:
            raise InputError(f"--fit: unknown parameter '{name}': use a short name "
                             f"({', '.join(SHORT_NAMES)}) or section.name, e.g. crack.K0")
        if fieldspec.kind != "float":
            raise InputError(f"--fit: {dotted} is not a scalar number and cannot be fitted")
        if dotted == "thermal.T0":
            raise InputError("--fit: thermal.T0 is set to each test's temperature; "
                             "it cannot be fitted")
        if dotted in out:
            raise InputError(f"--fit: {dotted} is named twice")
        out.append(dotted)
    if not out:
        raise InputError("--fit: name at least one parameter, e.g. --fit sigma0,h,n,C")
    return out


def parse_bound(text: str) -> tuple[str, tuple[float, float]]:
    """Parse ``NAME=LO:HI`` (short or dotted name, SI values) from the command line."""
    name, sep, rest = text.partition("=")
    lo_text, sep2, hi_text = rest.partition(":")
    try:
        if not (sep and sep2):
            raise ValueError
        bounds = (float(lo_text), float(hi_text))
        if not all(math.isfinite(b) for b in bounds):
            raise ValueError
    except ValueError:
        raise InputError(f"--bound '{text}': expected NAME=LO:HI, finite numbers in SI units, "
                         "e.g. --bound sigma0=1e7:5e8") from None
    return resolve_names([name])[0], bounds


def parameter_bounds(params: Parameters, names: Sequence[str],
                     overrides: Mapping[str, tuple[float, float]] | None = None,
                     ) -> dict[str, tuple[float, float]]:
    """Bounds [SI] of each fitted parameter: schema range (finite for every number),
    physical bounds and overrides.

    Parameters
    ----------
    params : Parameters
        The starting parameter set (its values must lie inside the bounds).
    names : sequence of str
        Dotted names.
    overrides : mapping, optional
        ``{dotted: (lo, hi)}`` given by the user; intersected with the schema range.

    Raises
    ------
    InputError
        Empty or infinite interval, or a starting value outside it.
    """
    overrides = dict(overrides or {})
    for name in overrides:
        if name not in names:
            raise InputError(f"--bound {name}: not among the fitted parameters {list(names)}")
    bounds = {}
    for name in names:
        section, key = name.split(".")
        spec = SCHEMA[section][key]
        lo, hi = overrides.get(name, PHYSICAL_BOUNDS.get(name, (-math.inf, math.inf)))
        if name == "crack.c_init":
            hi = min(hi, 0.99 * params.crack.a_cr)
        lo, hi = max(lo, spec.lo), min(hi, spec.hi)
        if spec.lo_open and lo == spec.lo:
            lo = float(np.nextafter(lo, math.inf))
        if spec.hi_open and hi == spec.hi:
            hi = float(np.nextafter(hi, -math.inf))
        if not lo < hi:
            raise InputError(f"{name}: empty search interval [{lo:g}, {hi:g}] [{spec.unit}]")
        x0 = float(params.get(name))
        if not lo <= x0 <= hi:
            raise InputError(f"{name} = {x0:g} (starting value) is outside its search bounds "
                             f"[{lo:g}, {hi:g}] [{spec.unit}]")
        bounds[name] = (lo, hi)
    return bounds


@dataclass
class Progress:
    """The fit's evaluations (count, first and best cost), shown on a stream as they come
    (:class:`pbxmat.progress.ProgressBar`: a bar on a terminal, one line per evaluation in a
    log)."""

    stream: TextIO | None = None
    evaluations: int = 0
    best: float = math.inf
    first: float = math.nan
    _bar: ProgressBar | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        self._bar = ProgressBar("calibrate", None, self.stream, unit="evaluations")

    def update(self, cost: float, runs: int) -> None:
        """Record one objective evaluation of the given cost (0.5 sum r^2)."""
        self.evaluations += 1
        if self.evaluations == 1:
            self.first = cost
        self.best = min(self.best, cost)
        self._bar.advance(f"model runs {runs}, cost {cost:.4e}, best {self.best:.4e}")

    def close(self) -> None:
        """End the progress display."""
        self._bar.close()


@dataclass(frozen=True)
class FitResult:
    """Outcome of :func:`calibrate` (SI units).

    Attributes
    ----------
    names : tuple of str
        Fitted dotted names.
    initial, values : dict
        Starting and fitted values.
    bounds : dict
        Search bounds (lo, hi) per name.
    standard_errors : dict
        Linearised standard errors (inf where not identifiable).
    covariance, correlation : numpy.ndarray
        p x p, in the order of ``names`` (correlation NaN where not identifiable).
    initial_cost, cost : float
        0.5 sum r^2 at the start and at the solution.
    n_residuals : int
        m.
    evaluations, model_runs : int
        Objective evaluations (including finite-difference Jacobians) and forward-model runs.
    status : int
        least_squares status (> 0 converged, 0 evaluation budget exhausted, -1 failure).
    message : str
        least_squares message.
    converged : bool
        status > 0.
    at_bound : tuple of str
        Parameters that ended on a bound (their standard error is not meaningful).
    undetermined : tuple of str
        Parameters off their bounds whose standard error exceeds ``UNDETERMINED_RSE`` times
        their fitted value's magnitude (infinite ones included).
    identifiable : bool
        J has full rank at the solution and no parameter is undetermined.
    params : Parameters
        The full parameter set with the fitted values and their [C] sources.
    residuals : pandas.DataFrame
        Residual rows at the solution (see MultiRateObjective.residual_table).
    curves_initial, curves_fitted : list of (strain, stress)
        Finely resolved model curves of every test at the start and at the solution.
    dataset : Dataset
    elapsed_s : float
        Wall time of the fit [s].
    """

    names: tuple[str, ...]
    initial: dict[str, float]
    values: dict[str, float]
    bounds: dict[str, tuple[float, float]]
    standard_errors: dict[str, float]
    covariance: np.ndarray
    correlation: np.ndarray
    initial_cost: float
    cost: float
    n_residuals: int
    evaluations: int
    model_runs: int
    status: int
    message: str
    converged: bool
    at_bound: tuple[str, ...]
    undetermined: tuple[str, ...]
    identifiable: bool
    params: Parameters
    residuals: pd.DataFrame
    curves_initial: list[tuple[np.ndarray, np.ndarray]]
    curves_fitted: list[tuple[np.ndarray, np.ndarray]]
    dataset: Dataset
    elapsed_s: float

    def statement(self) -> str:
        """One line: converged or not, with the optimiser's message."""
        head = "fit converged" if self.converged else "fit did NOT converge"
        extra = []
        if self.at_bound:
            extra.append(f"on a bound: {', '.join(self.at_bound)}")
        if not self.identifiable:
            weak = (f": standard error above {UNDETERMINED_RSE:g} x the value for "
                    f"{', '.join(self.undetermined)}" if self.undetermined else "")
            extra.append(f"not all parameters identifiable from these data{weak}")
        tail = f" ({'; '.join(extra)})" if extra else ""
        return f"{head} (status {self.status}: {self.message}){tail}"

    def table(self) -> str:
        """Plain-text table: name, start, fitted value, standard error, unit; then the cost."""
        lines = [f"{'parameter':22s} {'start':>12s} {'fitted':>12s} {'std error':>10s}  unit"]
        for n in self.names:
            flag = "  (on bound)" if n in self.at_bound else ""
            lines.append(f"{n:22s} {self.initial[n]:12.5g} {self.values[n]:12.5g} "
                         f"{self.standard_errors[n]:10.3g}  {self.params.unit(n)}{flag}")
        lines.append(f"cost {self.initial_cost:.5g} -> {self.cost:.5g}; {self.evaluations} "
                     f"evaluations, {self.model_runs} model runs, {self.elapsed_s:.1f} s")
        lines.append(self.statement())
        return "\n".join(lines)

    def header(self) -> str:
        """Comment header of the fitted parameter file: data, fitted names, cost, status."""
        return "\n".join([
            "Parameter set written by `pbxmat calibrate`.",
            f"Data: {self.dataset.path.name} ({self.dataset.data_kind}); source: "
            f"{self.dataset.source}",
            f"Tests: {', '.join(t.meta.name for t in self.dataset.tests)}",
            f"Fitted: {', '.join(self.names)}; objective 0.5 sum r^2 = {self.cost:.6g} "
            f"(start {self.initial_cost:.6g})",
            self.statement(),
        ])

    def summary(self) -> dict[str, Any]:
        """JSON-ready summary: values, standard errors, correlations, cost, evaluations."""
        return {
            "converged": self.converged,
            "status": self.status,
            "message": self.message,
            "statement": self.statement(),
            "parameters": {
                n: {"value": self.values[n], "initial": self.initial[n],
                    "standard_error": self.standard_errors[n],
                    "bounds": list(self.bounds[n]), "unit": self.params.unit(n),
                    "at_bound": n in self.at_bound}
                for n in self.names},
            "correlation": {"names": list(self.names), "matrix": self.correlation},
            "initial_cost": self.initial_cost,
            "cost": self.cost,
            "n_residuals": self.n_residuals,
            "evaluations": self.evaluations,
            "model_runs": self.model_runs,
            "identifiable": self.identifiable,
            "undetermined": list(self.undetermined),
            "elapsed_s": self.elapsed_s,
            "data": {"file": str(self.dataset.path), "source": self.dataset.source,
                     "data_kind": self.dataset.data_kind, "location": self.dataset.location,
                     "tests": [t.meta.name for t in self.dataset.tests]},
        }


def calibrate(dataset: Dataset, params: Parameters, fit: Sequence[str], *,
              forward: ForwardModel = driver_forward,
              bounds: Mapping[str, tuple[float, float]] | None = None,
              n_out: int = 40, n_out_plot: int = 150, diff_step: float = 1.0e-3,
              max_evaluations: int = 40, tol: float = 1.0e-8,
              progress: TextIO | None = None, date: str | None = None) -> FitResult:
    """Fit the named parameters to every test of a data set at once.

    Parameters
    ----------
    dataset : Dataset
        Validated compression data (see :func:`pbxmat.calibration.data.load_dataset`).
    params : Parameters
        Starting parameter set; its values are the initial guess.
    fit : sequence of str
        Short or dotted names (:data:`SHORT_NAMES`).
    forward : ForwardModel, optional
        Forward model; the material-point driver by default.
    bounds : mapping, optional
        ``{dotted: (lo, hi)}`` overriding :data:`PHYSICAL_BOUNDS`.
    n_out, n_out_plot : int, optional
        Output times per model run during the fit and for the figure curves.
    diff_step : float, optional
        Relative finite-difference step of the Jacobian in the scaled variables (well above
        the forward model's relative integration error).
    max_evaluations : int, optional
        Budget of least_squares function evaluations (each Jacobian costs p more).
    tol : float, optional
        ftol = xtol = gtol of least_squares.
    progress : text stream, optional
        Where to draw the progress line (e.g. sys.stderr); silent when None.
    date : str, optional
        Date written into the fitted sources (ISO, UTC today when omitted).

    Returns
    -------
    FitResult

    Raises
    ------
    InputError
        Bad names or bounds, or fewer residuals than parameters.
    SolverError
        The forward model failed at a trial parameter set.
    """
    if isinstance(max_evaluations, bool) or not (isinstance(max_evaluations, int)
                                                 and max_evaluations >= 1):
        raise InputError(f"--max-evals = {max_evaluations!r}: allowed an integer >= 1")
    names = resolve_names(fit)
    box = parameter_bounds(params, names, {resolve_names([k])[0]: v
                                           for k, v in (bounds or {}).items()})
    objective = MultiRateObjective(dataset, params, forward, n_out=n_out)
    m, p = objective.size, len(names)
    if m <= p:
        raise InputError(f"{m} data values cannot determine {p} parameters: "
                         "give more points or fit fewer parameters")
    x0 = np.array([float(params.get(n)) for n in names])
    scale = np.where(x0 != 0.0, np.abs(x0), np.array([box[n][1] - box[n][0] for n in names]))
    lo = np.array([box[n][0] for n in names]) / scale
    hi = np.array([box[n][1] for n in names]) / scale
    z0 = np.clip(x0 / scale, lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo))
    bar = Progress(progress)

    def values_of(z: np.ndarray) -> dict[str, float]:
        return {n: float(v) for n, v in zip(names, z * scale, strict=True)}

    def fun(z: np.ndarray) -> np.ndarray:
        r = objective.residuals(values_of(z))
        bar.update(0.5 * float(r @ r), objective.n_runs)
        return r

    start = time.perf_counter()
    try:
        res = least_squares(fun, z0, bounds=(lo, hi), method="trf", x_scale=1.0,
                            diff_step=diff_step, ftol=tol, xtol=tol, gtol=tol,
                            max_nfev=max_evaluations)
    finally:
        bar.close()
    values = values_of(res.x)
    cov, se, corr, full_rank = _uncertainty(res.jac, 2.0 * res.cost / (m - p), scale, names)
    at_bound = tuple(n for n in names if min(values[n] - box[n][0], box[n][1] - values[n])
                     <= AT_BOUND_RTOL * (box[n][1] - box[n][0]))
    undetermined = tuple(n for n in names if n not in at_bound
                         and not se[n] <= UNDETERMINED_RSE * abs(values[n]))
    date = date or datetime.now(timezone.utc).date().isoformat()
    sources = {n: (f"[C] fitted by pbxmat calibrate to {dataset.source} on {date}, objective "
                   f"{res.cost:.6g}, standard error {se[n]:.3g}") for n in names}
    fitted = params.with_values(values, sources)
    residuals = objective.residual_table(values)
    curves_initial = objective.curves(values_of(x0 / scale), n_out_plot)
    curves_fitted = objective.curves(values, n_out_plot)
    return FitResult(
        names=tuple(names), initial=values_of(x0 / scale), values=values, bounds=box,
        standard_errors=se, covariance=cov, correlation=corr, initial_cost=bar.first,
        cost=float(res.cost), n_residuals=m, evaluations=bar.evaluations,
        model_runs=objective.n_runs, status=int(res.status), message=str(res.message),
        converged=bool(res.status > 0), at_bound=at_bound, undetermined=undetermined,
        identifiable=full_rank and not undetermined,
        params=fitted, residuals=residuals, curves_initial=curves_initial,
        curves_fitted=curves_fitted, dataset=dataset, elapsed_s=time.perf_counter() - start)


def _uncertainty(jac: np.ndarray, s2: float, scale: np.ndarray, names: Sequence[str],
                 ) -> tuple[np.ndarray, dict[str, float], np.ndarray, bool]:
    """Covariance, standard errors and correlations from the Jacobian in scaled variables."""
    _, sv, vt = np.linalg.svd(np.asarray(jac, float), full_matrices=False)
    keep = sv > IDENTIFIABILITY_RCOND * sv.max() if sv.max() > 0.0 else np.zeros(sv.size, bool)
    inv = np.zeros_like(sv)
    inv[keep] = 1.0 / sv[keep] ** 2
    cov_z = (vt.T * inv) @ vt * s2
    cov = cov_z * np.outer(scale, scale)
    se_arr = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    null = vt[~keep]
    unidentified = (np.any(np.abs(null) > 1e-3, axis=0) if null.size
                    else np.zeros(len(names), bool))
    se_arr[unidentified] = np.inf
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se_arr, se_arr)
    corr[unidentified, :] = np.nan
    corr[:, unidentified] = np.nan
    np.fill_diagonal(corr, np.where(unidentified, np.nan, 1.0))
    se = {n: float(s) for n, s in zip(names, se_arr, strict=True)}
    return cov, se, corr, bool(np.all(keep))

