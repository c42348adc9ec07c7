"""What a sensitivity study measures at each sample (docs/sensitivity.md section 3).

A quantity is a picklable callable ``quantity(params) -> SampleValue``: it runs the model on one
sample's parameter set and reduces the result to one number.  The command line offers

- ``critical-velocity`` [m/s]: a full critical-velocity search per sample (bisection, one
  worker inside the sample, :func:`criteria.critical_velocity.critical_velocity`) between
  ``low`` and ``high`` to ``tol``; a sample whose bracket does not hold (``low`` ignites or
  ``high`` does not) has no value (status "outside bracket");
- ``peak-T-crack@V`` [K]: the highest crack-face hot-spot temperature reached at any of the
  monitored points A-G in one drop-weight run at V m/s (the maximum over the points of
  ``peak_T_crack_K`` of :func:`criteria.dropweight.point_records`; after a hot spot runs away
  its temperature stays at the runaway value);
- ``peak-pressure@V`` [Pa]: the highest pressure at any monitored point in one run at V m/s;
- ``ignition-time@V`` [s]: the tablet's first ignition (Tc) time in one run at V m/s.  A sample
  that does not ignite within the simulated duration enters as that duration (right-censored:
  its ignition time is later; status "censored"), so that every sample keeps a value and the
  plan stays whole; the count of censored samples is reported beside the indices.

Any other picklable callable with the same attributes (``name``, ``unit``, ``definition``,
``detail_columns``) plugs into :func:`criteria.sensitivity.run.run_study` the same way; the tests
use analytic functions with known indices.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol

from criteria.critical_velocity import Evaluation
from criteria.dropweight import DropWeightEvaluator, DropWeightSearch
from pbxmat.dropweight.column import MAX_VELOCITY
from pbxmat.errors import InputError, require_positive
from pbxmat.parameters import Parameters

OK, CENSORED, OUTSIDE_BRACKET, SOLVER_FAILURE = ("ok", "censored", "outside bracket",
                                                 "solver failure")
#: statuses of a sample that has a value (the others are missing from the indices)
HAS_VALUE = (OK, CENSORED)
#: the bracket of ``critical-velocity`` unless given: the critical-velocity command's [m/s]
DEFAULT_BRACKET = (1.0, 12.0, 0.05)

VERDICT_COLUMNS = ("ignited", "ignition_time [s]", "first_ignition_point", "mechanism")


@dataclass(frozen=True)
class SampleValue:
    """What one sample gave.

    Attributes
    ----------
    value : float or None
        The quantity, in the quantity's unit; None when the sample has none.
    status : str
        "ok", "censored" (a value that bounds the quantity, see ``ignition-time``), "outside
        bracket" or "solver failure" (no value).
    message : str or None
        Why there is no value or why it is censored (a solver failure's message).
    detail : dict
        The quantity's ``detail_columns`` for samples.csv (verdict, point, evaluations).
    """

    value: float | None
    status: str = OK
    message: str | None = None
    detail: dict[str, Any] = field(default_factory=dict)

    @property
    def has_value(self) -> bool:
        return self.status in HAS_VALUE


class Quantity(Protocol):
    """A picklable ``quantity(params) -> SampleValue`` with its name, unit and definition."""

    @property
    def name(self) -> str: ...

    @property
    def unit(self) -> str: ...

    @property
    def definition(self) -> str: ...

    @property
    def detail_columns(self) -> tuple[str, ...]: ...

    def __call__(self, params: Parameters) -> SampleValue: ...


def _verdict(ev: Evaluation) -> dict[str, Any]:
    return {"ignited": ev.ignited, "ignition_time [s]": ev.ignition_time_s,
            "first_ignition_point": ev.first_ignition_point, "mechanism": ev.mechanism}


@dataclass(frozen=True)
class PointPeak:
    """The largest of one peak over the monitored points A-G in one run at ``velocity_m_s``.

    Attributes
    ----------
    label : str
        "peak-T-crack" or "peak-pressure" (see :data:`POINT_PEAKS`).
    velocity_m_s : float
        Impact velocity [m/s].
    cells, duration_s : int, float
        The column's tablet cells and simulated time [s].
    """

    label: str
    velocity_m_s: float
    cells: int = 40
    duration_s: float = 300e-6

    @property
    def name(self) -> str:
        return f"{self.label}@{self.velocity_m_s:g}"

    @property
    def unit(self) -> str:
        return POINT_PEAKS[self.label][1]

    @property
    def definition(self) -> str:
        what = POINT_PEAKS[self.label][2]
        return (f"{what} at any of the monitored points A-G in one drop-weight run at "
                f"{self.velocity_m_s:g} m/s ({self.cells} cells, {self.duration_s:g} s) "
                f"[{self.unit}]")

    @property
    def detail_columns(self) -> tuple[str, ...]:
        return ("point", *VERDICT_COLUMNS, "evaluations")

    def __call__(self, params: Parameters) -> SampleValue:
        evaluate = DropWeightEvaluator.from_parameters(params, cells=self.cells,
                                                       duration_s=self.duration_s)
        ev = evaluate(self.velocity_m_s)
        key = POINT_PEAKS[self.label][0]
        top = max(ev.payload["points"], key=lambda r: r[key])  # first of equals: A..G order
        return SampleValue(float(top[key]), detail={"point": top["point"], **_verdict(ev),
                                                    "evaluations": 1})


#: label -> (point_records key, unit, what it is)
POINT_PEAKS = {
    "peak-T-crack": ("peak_T_crack_K", "K", "the highest crack-face hot-spot temperature"),
    "peak-pressure": ("peak_pressure_Pa", "Pa", "the highest pressure"),
}


@dataclass(frozen=True)
class IgnitionTime:
    """The tablet's first ignition (Tc) time in one run at ``velocity_m_s``, right-censored at
    the simulated duration (module docstring).  Attributes as :class:`PointPeak`."""

    velocity_m_s: float
    cells: int = 40
    duration_s: float = 300e-6
    unit = "s"

    @property
    def name(self) -> str:
        return f"ignition-time@{self.velocity_m_s:g}"

    @property
    def definition(self) -> str:
        return (f"the tablet's first ignition (Tc) time in one drop-weight run at "
                f"{self.velocity_m_s:g} m/s ({self.cells} cells, {self.duration_s:g} s) [s]; "
                f"a sample that does not ignite enters as {self.duration_s:g} s (censored)")

    @property
    def detail_columns(self) -> tuple[str, ...]:
        return (*VERDICT_COLUMNS, "evaluations")

    def __call__(self, params: Parameters) -> SampleValue:
        evaluate = DropWeightEvaluator.from_parameters(params, cells=self.cells,
                                                       duration_s=self.duration_s)
        ev = evaluate(self.velocity_m_s)
        detail = {**_verdict(ev), "evaluations": 1}
        if not ev.ignited:
            return SampleValue(self.duration_s, CENSORED,
                               f"does not ignite within {self.duration_s:g} s", detail)
        return SampleValue(float(ev.ignition_time_s), detail=detail)


@dataclass(frozen=True)
class CriticalVelocity:
    """The critical impact velocity of a full search per sample (module docstring).

    Attributes
    ----------
    low, high, tol : float
        Bracket and final width [m/s].
    cells, duration_s : int, float
        The column's tablet cells and simulated time [s].
    """

    low: float = DEFAULT_BRACKET[0]
    high: float = DEFAULT_BRACKET[1]
    tol: float = DEFAULT_BRACKET[2]
    cells: int = 40
    duration_s: float = 300e-6
    name = "critical-velocity"
    unit = "m/s"

    @property
    def definition(self) -> str:
        return (f"the critical impact velocity of a bisection between {self.low:g} and "
                f"{self.high:g} m/s to {self.tol:g} m/s ({self.cells} cells, "
                f"{self.duration_s:g} s) [m/s]; a sample whose bracket does not hold has no "
                "value")

    @property
    def detail_columns(self) -> tuple[str, ...]:
        return ("bracket_low [m/s]", "bracket_high [m/s]", "first_ignition_point", "mechanism",
                "evaluations")

    def __call__(self, params: Parameters) -> SampleValue:
        r = DropWeightSearch(self.cells, self.duration_s, self.low, self.high, self.tol)(params)
        if r.status != "ok":
            return SampleValue(None, OUTSIDE_BRACKET, r.message)
        first = r.lowest_igniting()  # the final bracket's upper end
        return SampleValue(r.critical_m_s, detail={
            "bracket_low [m/s]": r.bracket_m_s[0], "bracket_high [m/s]": r.bracket_m_s[1],
            "first_ignition_point": first.first_ignition_point, "mechanism": first.mechanism,
            "evaluations": len(r.evaluations)})


def _velocity(text: str, where: str) -> float:
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not (math.isfinite(v) and 0.0 < v <= MAX_VELOCITY):
        raise InputError(f"{where}: V = {text!r}; allowed 0 < V <= {MAX_VELOCITY:g} [m/s]")
    return v


def parse_quantity(text: str, *, cells: int = 40, duration_s: float = 300e-6,
                   low: float | None = None, high: float | None = None,
                   tol: float | None = None) -> Quantity:
    """The quantity named ``text`` (module docstring).

    Parameters
    ----------
    text : str
        "critical-velocity", "peak-T-crack@V", "peak-pressure@V" or "ignition-time@V" with the
        impact velocity V [m/s].
    cells, duration_s : int, float
        The column's tablet cells and simulated time [s].
    low, high, tol : float or None
        The bracket of ``critical-velocity`` [m/s] (only with it); None: the end's value in
        :data:`DEFAULT_BRACKET`.

    Raises
    ------
    InputError
        An unknown quantity, a velocity outside 0 < V <= MAX_VELOCITY, a bracket with another
        quantity than ``critical-velocity``, or an invalid bracket.
    """
    where = f"--quantity {text}"
    given = (low, high, tol)
    if text == CriticalVelocity.name:
        low, high, tol = (d if x is None else x
                          for x, d in zip(given, DEFAULT_BRACKET, strict=True))
        for name, x in (("--low", low), ("--high", high), ("--tol", tol)):
            require_positive(name, x, "m/s")
        if not low < high <= MAX_VELOCITY:
            raise InputError(f"--low {low:g}, --high {high:g}: allowed 0 < low < high <= "
                             f"{MAX_VELOCITY:g} [m/s]")
        return CriticalVelocity(low, high, tol, cells, duration_s)
    label, at, velocity = text.partition("@")
    if at and label in (*POINT_PEAKS, "ignition-time"):
        if given != (None, None, None):
            raise InputError(f"--low/--high/--tol: only with --quantity critical-velocity, not "
                             f"{text}")
        v = _velocity(velocity, where)
        if label == "ignition-time":
            return IgnitionTime(v, cells, duration_s)
        return PointPeak(label, v, cells, duration_s)
    raise InputError(f"{where}: unknown; allowed critical-velocity, peak-T-crack@V, "
                     f"peak-pressure@V or ignition-time@V (V in m/s, 0 < V <= "
                     f"{MAX_VELOCITY:g})")
