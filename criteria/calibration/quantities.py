"""What a calibration target measures, and the runs that measure it (docs/calibration.md
section 2).

An **experiment** is one deterministic run of the model on a parameter set, made by the same
code as the command named beside it; it is a frozen (hashable, picklable) callable
``experiment(params) -> record``, so the calibration can hand it to the shared executor, run
each one once per candidate set, and let several targets read the same run:

- :class:`PointTest`: one ready-made material-point test (``pbxmat point --test ...``), with
  or without the hot spots;
- :class:`criteria.dropweight.DropWeightSearch`: one critical-velocity search on the
  drop-weight model (``pbxmat critical-velocity``:
  :func:`criteria.critical_velocity.critical_velocity` with
  :class:`criteria.dropweight.DropWeightEvaluator`, one worker: a bisection);
- :class:`Shot`: one drop-weight run at one velocity (``pbxmat sweep``'s verdict), a scan's
  point.

A **quantity** turns a target's settings into the experiments it needs and reduces their
records to a :class:`Measurement`: a number in the quantity's unit (band quantities) or a
categorical outcome with a graded penalty in [0, 1] (expectation quantities).  The quantities
(:data:`QUANTITIES`) and their tiers (the cost staging of docs/calibration.md section 5):

===================== ========= ====================================================== =========
quantity              unit      value                                                  tier
===================== ========= ====================================================== =========
critical-velocity     m/s       the search's critical velocity (bracket midpoint)      medium
first-ignition        -         where and how the lowest igniting velocity ignites     medium
ignition-time         s         the first Tc time at the lowest igniting velocity      medium
unconfined-strength   Pa        peak compressive stress of ``uniaxial-stress``         cheap
tensile-strength      Pa        peak tensile stress of ``uniaxial-tension``            cheap
point-ignition        -         whether a ready-made test's hot spots reach Tc         cheap
threshold-spread      m/s       max - min of the critical velocities at several cells  expensive
mixed-band-width      m/s       widest mixed-verdict band of velocity scans            expensive
===================== ========= ====================================================== =========

A search whose bracket does not hold gives the bracket end as a **censored** value (the
critical velocity lies beyond it: below ``low`` when ``low`` ignites, above ``high`` when
``high`` does not), so the violation computed from it is a lower bound of the true one.  A run
that fails in a solver leaves the quantities that need it **missing**.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from criteria.critical_velocity import MIN_TOL, Evaluation
from criteria.dropweight import DropWeightEvaluator, DropWeightSearch, SearchRecord
from criteria.executor import Outcome
from criteria.monotone import monotonicity
from pbxmat.dropweight.column import MAX_DURATION, MAX_VELOCITY
from pbxmat.dropweight.points import LINES
from pbxmat.errors import InputError
from pbxmat.parameters import Parameters
from pbxmat.point.driver import DEFAULT_N_OUT, TEST_AXIS, run_test
from pbxmat.point.hotspots import SITES
from pbxmat.point.loading import MAX_CONFINEMENT, RATE_RANGE, TESTS

OK, CENSORED, MISSING = "ok", "censored", "missing"
CHEAP, MEDIUM, EXPENSIVE = "cheap", "medium", "expensive"
#: the tiers in the order the staged evaluation runs them (docs/calibration.md section 5)
TIERS = (CHEAP, MEDIUM, EXPENSIVE)
#: the axis line: the clause "axis later or never" of :class:`FirstIgnition` is about it
AXIS_LINE = "L1"


# -- experiments --------------------------------------------------------------------------------

@dataclass(frozen=True)
class PointRecord:
    """What a :class:`PointTest` keeps of its run.

    Attributes
    ----------
    peak_compression_Pa, peak_tension_Pa : float
        The largest compressive (-sigma) and tensile (+sigma) stress of the test's loading
        component over the run [Pa] (0 when it never has that sign).
    ignition : dict or None
        The first hot-spot critical event (``time_s`` [s], ``mechanism``), or None (also when
        the test ran without hot spots).
    """

    peak_compression_Pa: float
    peak_tension_Pa: float
    ignition: dict[str, Any] | None


@dataclass(frozen=True)
class PointTest:
    """One ready-made material-point test (``pbxmat point --test TEST --rate R --strain S``).

    Attributes
    ----------
    test : str
        One of :data:`pbxmat.point.loading.TESTS`.
    rate : float
        Strain rate magnitude [1/s].
    strain : float
        Final strain magnitude [-].
    confinement : float
        Lateral pressure of the triaxial test [Pa] (0 otherwise).
    hotspots : bool
        Integrate the hot spots (their first critical event is the test's ignition; the burn
        after it is not integrated: it changes nothing before the event).
    n_out : int
        Output times, also the hot spots' forcing grid (the command's default 201).
    """

    test: str
    rate: float
    strain: float
    confinement: float = 0.0
    hotspots: bool = False
    n_out: int = DEFAULT_N_OUT

    def describe(self) -> str:
        extra = f" --confinement {self.confinement:g}" if self.test == "triaxial" else ""
        hot = "" if self.hotspots else " --no-hotspots"
        return (f"pbxmat point --test {self.test} --rate {self.rate:g} --strain "
                f"{self.strain:g}{extra} --n-out {self.n_out}{hot}")

    def __call__(self, params: Parameters) -> PointRecord:
        result = run_test(params, self.test, rate=self.rate, strain=self.strain,
                          confinement=self.confinement, n_out=self.n_out,
                          hotspots=self.hotspots, burn=False)
        stress = result.history[f"stress_{TEST_AXIS[self.test]} [Pa]"].to_numpy(float)
        event = result.summary.get("hotspot_ignition")
        return PointRecord(max(float(np.max(-stress)), 0.0), max(float(np.max(stress)), 0.0),
                           None if event is None else {"time_s": float(event["time_s"]),
                                                       "mechanism": str(event["mechanism"])})


@dataclass(frozen=True)
class Shot:
    """One drop-weight run and its verdict at ``velocity_m_s`` (``pbxmat sweep --velocities
    V --cells C``), a point of a velocity scan."""

    cells: int
    duration_s: float
    velocity_m_s: float

    def describe(self) -> str:
        return (f"pbxmat sweep --velocities {self.velocity_m_s:g} --cells {self.cells} "
                f"--duration {self.duration_s:g}")

    def __call__(self, params: Parameters) -> Evaluation:
        evaluate = DropWeightEvaluator.from_parameters(params, cells=self.cells,
                                                       duration_s=self.duration_s)
        return evaluate(self.velocity_m_s)


Experiment = PointTest | DropWeightSearch | Shot


# -- settings -----------------------------------------------------------------------------------

REQUIRED = object()
#: a setting whose default is the command's option (--cells, --duration)
FROM_COMMAND = object()


@dataclass(frozen=True)
class Setting:
    """One key of a target's ``settings`` table: its kind, default and allowed values.

    ``kind`` is "number" (``lo``/``hi``, ``lo_open``/``hi_open``), "integer", "integers" (a
    list of at least two distinct integers), or "choice" (one of ``choices``).  ``default`` is
    a value, :data:`REQUIRED` or :data:`FROM_COMMAND`.
    """

    kind: str
    default: Any = REQUIRED
    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[str, ...] = ()
    unit: str = ""

    def allowed(self, key: str) -> str:
        """'allowed 0 < key <= 50 [m/s]' and the like."""
        unit = f" [{self.unit}]" if self.unit else ""
        if self.kind == "choice":
            return f"allowed {', '.join(self.choices)}"
        ends = (f"{self.lo:g} {'<' if self.lo_open else '<='} {key} "
                f"{'<' if self.hi_open else '<='} {self.hi:g}")
        if self.kind == "integers":
            return f"allowed a list of at least two distinct integers, each {ends}"
        return f"allowed {'integer ' if self.kind == 'integer' else ''}{ends}{unit}"

    def check(self, key: str, value: Any, where: str) -> Any:
        """``value`` normalised (float, int, tuple of int or str); else one InputError line."""
        bad = InputError(f"{where}: settings.{key} = {value!r}; {self.allowed(key)}")
        if self.kind == "choice":
            if value not in self.choices:
                raise bad
            return value
        if self.kind == "integers":
            if (not isinstance(value, list) or len(value) < 2 or len(set(value)) != len(value)
                    or not all(self._in(v, integer=True) for v in value)):
                raise bad
            return tuple(int(v) for v in value)
        if not self._in(value, integer=self.kind == "integer"):
            raise bad
        return int(value) if self.kind == "integer" else float(value)

    def _in(self, value: Any, integer: bool) -> bool:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return False
        if integer and not isinstance(value, int):
            return False
        x = float(value)
        return (math.isfinite(x) and (x > self.lo if self.lo_open else x >= self.lo)
                and (x < self.hi if self.hi_open else x <= self.hi))


_CELLS = (4, 2000)  # the column's limits (pbxmat.dropweight.column)
CELLS = Setting("integer", FROM_COMMAND, *_CELLS)
CELL_LIST = Setting("integers", REQUIRED, *_CELLS)
DURATION = Setting("number", FROM_COMMAND, 1e-6, MAX_DURATION, unit="s")
RATE = Setting("number", REQUIRED, *RATE_RANGE, unit="1/s")
N_OUT = Setting("integer", DEFAULT_N_OUT, 2, 10_001)


def _velocity(default: float) -> Setting:
    return Setting("number", default, 0.0, MAX_VELOCITY, lo_open=True, unit="m/s")


def _strain(default: Any) -> Setting:
    return Setting("number", default, 0.0, 1.0, lo_open=True, hi_open=True, unit="-")


#: the settings of a critical-velocity search and their defaults: the command's
SEARCH_SETTINGS = {"cells": CELLS, "duration": DURATION, "low": _velocity(1.0),
                   "high": _velocity(12.0), "tol": Setting("number", 0.05, MIN_TOL, 10.0,
                                                           unit="m/s")}


def _search(settings: Mapping[str, Any], cells: int | None = None) -> DropWeightSearch:
    return DropWeightSearch(settings["cells"] if cells is None else cells,
                            settings["duration"], settings["low"], settings["high"],
                            settings["tol"])


def check_search_bracket(settings: Mapping[str, Any], where: str) -> None:
    """low < high and tol < high - low, one InputError line otherwise."""
    low, high, tol = settings["low"], settings["high"], settings["tol"]
    if not low < high:
        raise InputError(f"{where}: settings.low = {low:g} must be below settings.high = "
                         f"{high:g} [m/s]")
    if not tol < high - low:
        raise InputError(f"{where}: settings.tol = {tol:g}; allowed {MIN_TOL:g} <= tol < high "
                         f"- low = {high - low:g} [m/s]")


# -- measurements -------------------------------------------------------------------------------

@dataclass(frozen=True)
class Measurement:
    """A quantity's value on one candidate set.

    Attributes
    ----------
    value : float or None
        Band quantities: the value in the quantity's unit (a bound when ``status`` is
        "censored"); None for an expectation or when missing.
    text : str
        How it reads in the tables, e.g. "4.135 m/s" or "G crack 37.7 us at 4.146 m/s".
    status : str
        "ok", "censored" or "missing".
    penalty : float or None
        Expectation quantities: the graded penalty in [0, 1] (0: as expected).
    """

    value: float | None
    text: str
    status: str = OK
    penalty: float | None = None


class _Missing(Exception):
    """An experiment a quantity needs has no record (a solver failure)."""


def _record(results: Mapping[Any, Outcome], experiment: Experiment) -> Any:
    outcome = results[experiment]
    if not outcome.ok:
        raise _Missing(outcome.error)
    return outcome.value


def _us(t: float | None) -> str:
    return "-" if t is None else f"{t * 1e6:.4g} us"


def _bracket_text(record: SearchRecord) -> str:
    lo, hi = record.bracket_m_s
    return f"below {lo:g} m/s (low ignites)" if record.status == "low ignites" \
        else f"above {hi:g} m/s (high does not ignite)"


def _censored_velocity(record: SearchRecord) -> float:
    lo, hi = record.bracket_m_s
    return lo if record.status == "low ignites" else hi


class Quantity(ABC):
    """A quantity (module docstring): its unit, kind, tier, settings and reduction.

    Subclasses set ``name``, ``unit`` ("" for an expectation), ``kind`` ("band" or
    "expect"), ``tier``, ``settings`` (key -> :class:`Setting`), ``definition`` and implement
    :meth:`experiments` and :meth:`reduce`; expectation quantities also :meth:`check_expect`.
    """

    name = ""
    unit = ""
    kind = "band"
    tier = CHEAP
    definition = ""
    settings: Mapping[str, Setting] = {}

    def check_settings(self, settings: Mapping[str, Any], where: str) -> None:  # noqa: B027
        """Cross-checks of the settings beyond each key's own range (none by default)."""

    def check_expect(self, expect: Any, where: str) -> Any:
        """The normalised expectation of an expectation quantity (one InputError line); the
        expectation quantities define it (the loader asks only them)."""
        raise TypeError(f"{self.name} is a band quantity: it has no expectation")

    @abstractmethod
    def experiments(self, settings: Mapping[str, Any]) -> tuple[Experiment, ...]:
        """The runs the quantity needs, for its (validated) settings."""

    @abstractmethod
    def reduce(self, settings: Mapping[str, Any], results: Mapping[Any, Outcome],
               expect: Any) -> Measurement:
        """The measurement from the records (raises _Missing through :func:`_record`)."""

    def measure(self, settings: Mapping[str, Any], results: Mapping[Any, Outcome],
                expect: Any = None) -> Measurement:
        """The measurement from the records of :meth:`experiments` (``results`` maps each
        experiment to its :class:`criteria.executor.Outcome`); missing when one failed."""
        try:
            return self.reduce(settings, results, expect)
        except _Missing as exc:
            return Measurement(None, f"solver failure: {exc}", MISSING)


class CriticalVelocity(Quantity):
    name, unit, tier = "critical-velocity", "m/s", MEDIUM
    definition = "the critical velocity of a search (final bracket midpoint)"
    settings = SEARCH_SETTINGS

    def check_settings(self, settings: Mapping[str, Any], where: str) -> None:
        check_search_bracket(settings, where)

    def experiments(self, settings: Mapping[str, Any]) -> tuple[Experiment, ...]:
        return (_search(settings),)

    def reduce(self, settings: Mapping[str, Any], results: Mapping[Any, Outcome],
               expect: Any) -> Measurement:
        record: SearchRecord = _record(results, _search(settings))
        if record.status != "ok":
            return Measurement(_censored_velocity(record), _bracket_text(record), CENSORED)
        lo, hi = record.bracket_m_s
        return Measurement(record.critical_m_s, f"{record.critical_m_s:.4g} m/s "
                           f"({lo:.4g}-{hi:.4g})")


class IgnitionTime(CriticalVelocity):
    name, unit = "ignition-time", "s"
    definition = ("the first Tc time after impact at the lowest igniting velocity the search "
                  "evaluated")

    def reduce(self, settings: Mapping[str, Any], results: Mapping[Any, Outcome],
               expect: Any) -> Measurement:
        record: SearchRecord = _record(results, _search(settings))
        first = record.lowest_igniting()
        if first is None or first.ignition_time_s is None:
            return Measurement(None, "no velocity of the search ignites", MISSING)
        return Measurement(first.ignition_time_s, f"{_us(first.ignition_time_s)} at "
                           f"{first.velocity_m_s:.4g} m/s")


class FirstIgnition(CriticalVelocity):
    """Where and how the lowest igniting velocity of a search ignites.

    The expectation is a table of clauses, each optional, each an equal share of the penalty:
    ``line`` (the first ignition point lies on this line of
    :data:`pbxmat.dropweight.points.LINES`), ``mechanism`` (its hot spot: crack, void or
    wall) and ``axis``: "later-or-never" (at every igniting velocity the search evaluated, no
    point of the axis line L1 ignites at or before the first ignition off the axis) or "never"
    (no L1 point ignites at any evaluated velocity).
    """

    name, unit, kind = "first-ignition", "", "expect"
    definition = ("first ignition point, mechanism and the axis's order at the lowest "
                  "igniting velocity")
    AXIS = ("later-or-never", "never")

    def check_expect(self, expect: Any, where: str) -> Any:
        allowed = (f"allowed a table with line ({', '.join(LINES)}), mechanism "
                   f"({', '.join(SITES)}) and/or axis ({', '.join(self.AXIS)})")
        if not isinstance(expect, dict) or not expect or \
                set(expect) - {"line", "mechanism", "axis"}:
            raise InputError(f"{where}: expect = {expect!r}; {allowed}")
        for key, options in (("line", tuple(LINES)), ("mechanism", SITES), ("axis", self.AXIS)):
            if key in expect and expect[key] not in options:
                raise InputError(f"{where}: expect.{key} = {expect[key]!r}; allowed "
                                 f"{', '.join(options)}")
        return dict(expect)

    def reduce(self, settings: Mapping[str, Any], results: Mapping[Any, Outcome],
               expect: Any) -> Measurement:
        record: SearchRecord = _record(results, _search(settings))
        first = record.lowest_igniting()
        if first is None:
            return Measurement(None, "no velocity of the search ignites", OK, 1.0)
        point, mechanism = first.first_ignition_point, first.mechanism
        axis_first = _axis_order(record.evaluations)
        missed = 0
        if "line" in expect:
            missed += point not in LINES[expect["line"]]
        if "mechanism" in expect:
            missed += mechanism != expect["mechanism"]
        if "axis" in expect:
            missed += (axis_first["first"] is not None if expect["axis"] == "later-or-never"
                       else axis_first["any"] is not None)
        axis = ("axis first at " + axis_first["first"] if axis_first["first"] else
                "axis later at " + axis_first["any"] if axis_first["any"] else "axis never")
        text = (f"{point} {mechanism} {_us(first.ignition_time_s)} at "
                f"{first.velocity_m_s:.4g} m/s; {axis}")
        return Measurement(None, text, OK, missed / len(expect))


def _axis_order(evaluations: Sequence[Evaluation]) -> dict[str, str | None]:
    """Over the igniting evaluations: ``first``, the first velocity (and point) where an axis
    point ignites at or before every point off the axis; ``any``, the first where an axis point
    ignites at all (texts like "8.33 m/s (C)"; None when there is none)."""
    axis = set(LINES[AXIS_LINE])
    first = any_ = None
    for ev in sorted((e for e in evaluations if e.ignited), key=lambda e: e.velocity_m_s):
        lit = [(r["ignition_time_s"], r["point"]) for r in ev.payload.get("points", [])
               if r["ignited"]]
        on = [(t, p) for t, p in lit if p in axis]
        off = [t for t, p in lit if p not in axis]
        if on and any_ is None:
            any_ = f"{ev.velocity_m_s:.4g} m/s ({min(on)[1]})"
        if on and first is None and (not off or min(on)[0] <= min(off)):
            first = f"{ev.velocity_m_s:.4g} m/s ({min(on)[1]})"
    return {"first": first, "any": any_}


class _PointStrength(Quantity):
    test = ""
    tier = CHEAP
    unit = "Pa"
    settings = {"rate": RATE, "strain": _strain(REQUIRED), "n_out": N_OUT}

    def experiments(self, settings: Mapping[str, Any]) -> tuple[Experiment, ...]:
        return (PointTest(self.test, settings["rate"], settings["strain"],
                          n_out=settings["n_out"]),)

    @abstractmethod
    def peak(self, record: PointRecord) -> float:
        """The strength the record gives [Pa]."""

    def reduce(self, settings: Mapping[str, Any], results: Mapping[Any, Outcome],
               expect: Any) -> Measurement:
        value = self.peak(_record(results, self.experiments(settings)[0]))
        return Measurement(value, f"{value / 1e6:.4g} MPa")


class UnconfinedStrength(_PointStrength):
    name, test = "unconfined-strength", "uniaxial-stress"
    definition = "the peak compressive stress of the uniaxial-stress test (hot spots off)"

    def peak(self, record: PointRecord) -> float:
        return record.peak_compression_Pa


class TensileStrength(_PointStrength):
    name, test = "tensile-strength", "uniaxial-tension"
    definition = "the peak tensile stress of the uniaxial-tension test (hot spots off)"

    def peak(self, record: PointRecord) -> float:
        return record.peak_tension_Pa


class PointIgnition(Quantity):
    """Whether a ready-made test's hot spots reach their critical temperature.  Expectation
    "no-ignition" or "ignition"; penalty 0 or 1."""

    name, kind, tier = "point-ignition", "expect", CHEAP
    definition = "whether the hot spots of a ready-made test reach Tc (the first critical event)"
    settings = {"test": Setting("choice", REQUIRED, choices=TESTS), "rate": RATE,
                "strain": _strain(REQUIRED),
                "confinement": Setting("number", 0.0, 0.0, MAX_CONFINEMENT, unit="Pa"),
                "n_out": N_OUT}
    EXPECT = ("no-ignition", "ignition")

    def check_settings(self, settings: Mapping[str, Any], where: str) -> None:
        if (settings["test"] == "triaxial") != (settings["confinement"] > 0.0):
            raise InputError(f"{where}: settings.confinement: > 0 with test = 'triaxial' and "
                             f"only there; allowed 0 < confinement <= {MAX_CONFINEMENT:g} [Pa]")

    def check_expect(self, expect: Any, where: str) -> Any:
        if expect not in self.EXPECT:
            raise InputError(f"{where}: expect = {expect!r}; allowed {', '.join(self.EXPECT)}")
        return expect

    def experiments(self, settings: Mapping[str, Any]) -> tuple[Experiment, ...]:
        return (PointTest(settings["test"], settings["rate"], settings["strain"],
                          settings["confinement"], hotspots=True, n_out=settings["n_out"]),)

    def reduce(self, settings: Mapping[str, Any], results: Mapping[Any, Outcome],
               expect: Any) -> Measurement:
        event = _record(results, self.experiments(settings)[0]).ignition
        text = "no ignition" if event is None else \
            f"ignites: {event['mechanism']} at {_us(event['time_s'])}"
        return Measurement(None, text, OK, float((event is not None) != (expect == "ignition")))


class ThresholdSpread(Quantity):
    name, unit, tier = "threshold-spread", "m/s", EXPENSIVE
    definition = "max - min of the critical velocities of the same search at several cell counts"
    settings = {**SEARCH_SETTINGS, "cells": CELL_LIST}

    def check_settings(self, settings: Mapping[str, Any], where: str) -> None:
        check_search_bracket(settings, where)

    def experiments(self, settings: Mapping[str, Any]) -> tuple[Experiment, ...]:
        return tuple(_search(settings, cells) for cells in settings["cells"])

    def reduce(self, settings: Mapping[str, Any], results: Mapping[Any, Outcome],
               expect: Any) -> Measurement:
        values, texts, censored = [], [], False
        for search in self.experiments(settings):
            record: SearchRecord = _record(results, search)
            if record.status == "ok":
                values.append(record.critical_m_s)
                texts.append(f"{search.cells}: {record.critical_m_s:.4g}")
            else:  # a bracket end lies beyond every value inside the bracket: a lower bound
                censored = True
                values.append(_censored_velocity(record))
                texts.append(f"{search.cells}: {_bracket_text(record)}")
        spread = max(values) - min(values)
        return Measurement(spread, f"{spread:.3g} m/s ({'; '.join(texts)} m/s)",
                           CENSORED if censored else OK)


class MixedBandWidth(Quantity):
    """The widest velocity band in which the verdict is mixed (a velocity that does not ignite
    above one that does: :func:`criteria.monotone.monotonicity`) over scans from ``low`` to
    ``high`` in steps of ``step`` at each of ``cells``; 0 when every scan is monotone.  A shot
    that fails in a solver is left out of its scan; a scan left with fewer than two shots makes
    the quantity missing."""

    name, unit, tier = "mixed-band-width", "m/s", EXPENSIVE
    definition = ("the widest mixed-verdict band of velocity scans at several cell counts "
                  "(0: monotone)")
    settings = {"cells": CELL_LIST, "duration": DURATION, "low": _velocity(REQUIRED),
                "high": _velocity(REQUIRED),
                "step": Setting("number", REQUIRED, MIN_TOL, 10.0, unit="m/s")}
    MAX_SHOTS = 1000

    def check_settings(self, settings: Mapping[str, Any], where: str) -> None:
        low, high, step = settings["low"], settings["high"], settings["step"]
        if not low < high:
            raise InputError(f"{where}: settings.low = {low:g} must be below settings.high = "
                             f"{high:g} [m/s]")
        n = (high - low) / step
        if not 1.0 <= n <= self.MAX_SHOTS:
            raise InputError(f"{where}: settings.step = {step:g} m/s gives {n:.3g} steps from "
                             f"low to high; allowed 1 to {self.MAX_SHOTS}")

    @staticmethod
    def velocities(settings: Mapping[str, Any]) -> list[float]:
        """low, low + step, ... up to high (within a millionth of a step) [m/s]."""
        low, high, step = settings["low"], settings["high"], settings["step"]
        n = int(math.floor((high - low) / step + 1e-6))
        return [round(low + i * step, 9) for i in range(n + 1)]

    def experiments(self, settings: Mapping[str, Any]) -> tuple[Experiment, ...]:
        return tuple(Shot(cells, settings["duration"], v) for cells in settings["cells"]
                     for v in self.velocities(settings))

    def reduce(self, settings: Mapping[str, Any], results: Mapping[Any, Outcome],
               expect: Any) -> Measurement:
        widths, texts = [], []
        for cells in settings["cells"]:
            shots = [results[Shot(cells, settings["duration"], v)]
                     for v in self.velocities(settings)]
            verdicts = [s.value for s in shots if s.ok]
            if len(verdicts) < 2:
                raise _Missing(f"{len(shots) - len(verdicts)} of {len(shots)} shots at "
                               f"{cells} cells failed: {next(s.error for s in shots if not s.ok)}")
            order = monotonicity(verdicts)
            failed = len(shots) - len(verdicts)
            note = f", {failed} shots failed" if failed else ""
            if order.monotone:
                widths.append(0.0)
                texts.append(f"{cells}: monotone{note}")
            else:
                lo, hi = order.mixed_band_m_s
                widths.append(hi - lo)
                texts.append(f"{cells}: mixed {lo:.4g}-{hi:.4g} m/s{note}")
        width = max(widths)
        return Measurement(width, f"{width:.3g} m/s ({'; '.join(texts)})")


QUANTITIES: dict[str, Quantity] = {q.name: q for q in (
    CriticalVelocity(), FirstIgnition(), IgnitionTime(), UnconfinedStrength(),
    TensileStrength(), PointIgnition(), ThresholdSpread(), MixedBandWidth())}
"""The quantities a target may name (module docstring)."""
