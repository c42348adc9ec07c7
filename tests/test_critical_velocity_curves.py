"""The critical-velocity search replayed on margin curves: recorded from the drop-weight model
(tests/data/margin_curves, written by benchmarks/margin_curves.py) and synthetic ones with kinks,
jumps and non-monotone bands.  Against plain bisection on the same curve: the same bracket to
within tol, a verified bracket (one evaluated no-go, one evaluated go), the non-monotone report.
The recorded curves are the model of commit 1b2f049 (before the v4 crack-face friction); they
test the search, not the physics, and stay valid until benchmarks/margin_curves.py rewrites
them."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from criteria.critical_velocity import Evaluation, critical_velocity
from pbxmat.errors import InputError

CURVES = Path(__file__).parent / "data" / "margin_curves"
RECORDED = sorted(CURVES.glob("*.csv"))
M = 5.0
TOL = 0.05


@dataclass(frozen=True)
class Curve:
    """An evaluator on a sampled curve: the verdict of the nearest sample, the margin
    interpolated between the samples of that verdict (None with ``margins`` off: the search
    then bisects).  Picklable for the worker pool."""

    v: tuple[float, ...]
    ignited: tuple[bool, ...]
    margin: tuple[float, ...]
    margins: bool = True

    @classmethod
    def read(cls, path: Path, margins: bool = True) -> Curve:
        t = pd.read_csv(path)
        return cls(tuple(t["velocity_m_s"]), tuple(bool(x) for x in t["ignited"]),
                   tuple(t["margin"]), margins)

    def __call__(self, v: float) -> Evaluation:
        grid = np.asarray(self.v)
        lit = bool(self.ignited[int(np.argmin(np.abs(grid - v)))])
        same = np.asarray(self.ignited) == lit
        m = float(np.interp(v, grid[same], np.asarray(self.margin)[same]))
        return Evaluation(v, lit, 1e-5 if lit else None, "G" if lit else None,
                          margin=m if self.margins else None)

    def thresholds(self) -> list[float]:
        """Midpoints between neighbouring samples of different verdicts."""
        return [0.5 * (a + b) for a, b, x, y in zip(self.v, self.v[1:], self.ignited,
                                                     self.ignited[1:], strict=False) if x != y]

    def without_margins(self) -> Curve:
        return Curve(self.v, self.ignited, self.margin, False)


def _search(curve: Curve, workers: int):
    return critical_velocity(curve, 1.0, 12.0, TOL, M, workers=workers, progress=False)


def _verified(r) -> None:
    known = {e.velocity_m_s: e for e in r.evaluations}
    assert r.high_m_s - r.low_m_s <= TOL
    assert not known[r.low_m_s].ignited and known[r.high_m_s].ignited


@pytest.mark.parametrize("path", RECORDED, ids=lambda p: p.stem)
def test_recorded_margins_have_the_sign_of_the_verdict(path):
    t = pd.read_csv(path)
    assert len(t) >= 40 and t["margin"].notna().all()
    assert ((t["margin"] > 0) == t["ignited"]).all()


def _outcome(curve: Curve, workers: int):
    """The search's result, or the one line of its bracket error."""
    try:
        return _search(curve, workers)
    except InputError as exc:
        return str(exc)


@pytest.mark.parametrize("workers", [1, 2, 4])
@pytest.mark.parametrize("path", RECORDED, ids=lambda p: p.stem)
def test_the_search_on_a_recorded_curve_agrees_with_bisection(path, workers):
    """The same bracket as plain bisection to within tol on a monotone curve.  On the high
    corner of calibrated_top4.toml, which ignites at 1 m/s inside a mixed band (0.77-1.75
    m/s), bisection ends with the bracket error; a search whose interior verdicts straddle
    another transition of the band first ends there, on a verified bracket (docs/validation_v3.md,
    "Commands")."""
    curve = Curve.read(path)
    found, plain = _outcome(curve, workers), _outcome(curve.without_margins(), 1)
    if isinstance(plain, str):
        assert plain.startswith("low = 1 m/s ignites")
        if not isinstance(found, str):
            _verified(found)
            assert any(found.low_m_s < x < found.high_m_s for x in curve.thresholds())
        else:
            assert found == plain
        return
    _verified(found)
    _verified(plain)
    if len(curve.thresholds()) == 1:  # monotone: both brackets hold the one threshold
        assert found.low_m_s < curve.thresholds()[0] < found.high_m_s
        assert abs(found.low_m_s - plain.low_m_s) <= TOL
    assert _search(curve, workers) == found  # deterministic


def test_the_recorded_sets_cover_a_monotone_threshold_and_a_mixed_band():
    kinds = {p.stem: len(Curve.read(p).thresholds()) for p in RECORDED}
    assert kinds["shipped"] == kinds["literature"] == kinds["top4_low"] == 1
    assert kinds["top4_high"] > 1


def _synthetic(kind: str) -> Curve:
    v = np.round(np.arange(1.0, 12.0 + 1e-9, 0.01), 6)
    if kind == "kink":  # slope changes by 10x at 3 m/s, threshold 5.437
        m = np.where(v < 3.0, -40.0 + 2.0 * (v - 1.0), -36.0 + 20.0 * (v - 3.0))
        m = np.where(v >= 5.437, 2.0 + 0.1 * (v - 5.437), np.minimum(m, -0.5))
    elif kind == "jump":  # no-go margins far below zero up to the threshold 7.21
        m = np.where(v < 7.21, -30.0 + 2.0 * (v - 1.0), 0.3 + 0.05 * (v - 7.21))
    else:  # "band": ignites at 3.40-3.61, not at 3.62-4.80, from 4.81 on
        m = np.where(v < 3.4, -20.0 + 5.0 * (v - 1.0), 1.0)
        m = np.where((v >= 3.62) & (v < 4.81), -3.0, m)
        m = np.where(v >= 4.81, 2.0 + 0.2 * (v - 4.81), m)
    return Curve(tuple(v), tuple(bool(x) for x in m > 0.0), tuple(m))


@pytest.mark.parametrize("workers", [1, 2, 4])
@pytest.mark.parametrize("kind", ["kink", "jump"])
def test_kinked_and_jumping_margins_give_the_bisection_bracket(kind, workers):
    curve = _synthetic(kind)
    (threshold,) = curve.thresholds()
    guided, plain = _search(curve, workers), _search(curve.without_margins(), workers)
    for r in (guided, plain):
        _verified(r)
        assert r.low_m_s < threshold < r.high_m_s
    assert abs(guided.low_m_s - plain.low_m_s) <= TOL


@pytest.mark.parametrize("workers", [1, 2, 4])
def test_a_non_monotone_band_is_reported(workers):
    """Whichever transition the search lands on, its bracket is verified, and once it has
    evaluated a no-go above a go the summary says the verdict is not monotone."""
    curve = _synthetic("band")
    r = _search(curve, workers)
    _verified(r)
    assert any(lo < 0.5 * (r.low_m_s + r.high_m_s) < hi for lo, hi in
               zip(curve.thresholds(), curve.thresholds()[1:] + [12.0], strict=True)) or \
        r.low_m_s < curve.thresholds()[0] < r.high_m_s
    goes = [e.velocity_m_s for e in r.evaluations if e.ignited]
    contradicted = any(not e.ignited and e.velocity_m_s > min(goes) for e in r.evaluations)
    assert r.monotonicity.monotone == (not contradicted)
    s = r.as_summary()
    assert s["monotone"] == r.monotonicity.monotone
