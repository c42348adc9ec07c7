"""The levers of a target calibration: the parameters it moves and their ranges
(docs/calibration.md section 3).

A levers file has the shape of a sensitivity ranges file (:mod:`criteria.sensitivity.ranges`),
one entry per parameter, values in the schema's SI unit::

    [crack]
    mu_s = { low = 0.2, high = 0.7, unit = "1", source = "[L] ..." }
    mu_d = { low = 0.1, high = "crack.mu_s", unit = "1", source = "[C] ..." }

    [plasticity]
    sigma0 = { low = 10.0e6, high = 300.0e6, unit = "Pa", scale = "log", source = "[C] ..." }

Two additions to the ranges format:

- **a dependent end**: ``low`` or ``high`` may name another lever of the file, whose value is
  then that end (``mu_d`` in ``0.1 - mu_s``).  The search works in the unit cube: every lever
  has a position u in [0, 1] and its value is ``lo + u (hi - lo)`` with the ends evaluated at
  the other levers' values, so every point of the cube is a valid set and the constraint
  ``mu_d <= mu_s`` holds by construction (a ratio parametrisation: u is the share of the
  dependent interval).  The named lever must have numeric ends of its own (no chains), and
  the interval must be non-empty over all of that lever's range (checked at its two ends: the
  interval's ends are linear in it).
- ``scale = "log"`` (default ``"linear"``): the value is ``lo (hi / lo)^u``, uniform in the
  logarithm, for a range over decades (both ends numeric and > 0).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from criteria.sensitivity.ranges import number, range_entries
from pbxmat.errors import InputError
from pbxmat.parameters import Parameters

SCALES = ("linear", "log")


@dataclass(frozen=True)
class Lever:
    """One parameter the calibration moves, and its range.

    Attributes
    ----------
    name : str
        Dotted parameter name, e.g. "crack.mu_d".
    low, high : float or str
        The range's ends in ``unit``, or the dotted name of another lever whose value is that
        end.
    unit : str
        The schema's SI unit.
    source : str
        Where the range comes from.
    scale : str
        "linear" or "log" (module docstring).
    """

    name: str
    low: float | str
    high: float | str
    unit: str
    source: str = ""
    scale: str = "linear"

    @property
    def reference(self) -> str | None:
        """The lever an end depends on, or None."""
        return next((e for e in (self.low, self.high) if isinstance(e, str)), None)

    def ends(self, values: Mapping[str, float]) -> tuple[float, float]:
        """(lo, hi) with a dependent end taken from ``values`` [unit]."""
        return tuple(float(values[e]) if isinstance(e, str) else float(e)  # type: ignore[return-value]
                     for e in (self.low, self.high))

    def value(self, u: float, values: Mapping[str, float]) -> float:
        """The lever's value at position ``u`` in [0, 1] [unit]."""
        lo, hi = self.ends(values)
        if self.scale == "log":
            return float(lo * (hi / lo) ** u)
        return float(lo + u * (hi - lo))

    def position(self, x: float, values: Mapping[str, float]) -> float:
        """The position u of the value ``x`` (the inverse of :meth:`value`; outside [0, 1]
        when ``x`` is outside the range)."""
        lo, hi = self.ends(values)
        if self.scale == "log":
            return math.log(x / lo) / math.log(hi / lo) if x > 0.0 else -math.inf
        return (x - lo) / (hi - lo)

    def describe(self) -> str:
        """'crack.mu_d = 0.1 - crack.mu_s [1]', with ', log' for a log scale."""
        def end(e: float | str) -> str:
            return e if isinstance(e, str) else f"{e:g}"
        log = ", log" if self.scale == "log" else ""
        return f"{self.name} = {end(self.low)} - {end(self.high)} [{self.unit}{log}]"


def _end(value: object, what: str, where: str) -> float | str:
    if isinstance(value, str):
        return value.strip()
    return number(value, what, where)


def read_levers(path: str | Path) -> list[Lever]:
    """The levers of a TOML file (module docstring), in the file's order.

    Raises
    ------
    InputError
        One line: a missing or invalid file, an unknown or non-scalar parameter, a missing
        ``low``, ``high`` or ``unit``, a unit other than the schema's, an unknown key, an end
        that is neither a number nor a name, or an unknown scale.
    """
    levers = []
    for name, field, entry, where in range_entries(path, "--levers", extra_keys=("scale",)):
        scale = entry.get("scale", "linear")
        if scale not in SCALES:
            raise InputError(f"{where}: scale = {scale!r}; allowed {', '.join(SCALES)}")
        levers.append(Lever(name, _end(entry["low"], "low", where),
                            _end(entry["high"], "high", where), field.unit,
                            str(entry.get("source", Path(path).name)), scale))
    return levers


@dataclass(frozen=True)
class LeverBox:
    """Checked levers (:func:`check_levers`): the map between the unit cube and parameter values.

    Attributes
    ----------
    levers : tuple of Lever
        In the file's order (the order of the cube's coordinates and of the output columns).
    origin : str
        Where they come from, for messages.
    """

    levers: tuple[Lever, ...]
    origin: str = "--levers"

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(lever.name for lever in self.levers)

    @property
    def dimension(self) -> int:
        return len(self.levers)

    def _order(self) -> list[int]:
        """Independent levers first, so a dependent end is known when its lever is mapped."""
        return sorted(range(len(self.levers)), key=lambda i: self.levers[i].reference is not None)

    def values(self, u: Sequence[float]) -> dict[str, float]:
        """The lever values [SI] at the cube point ``u`` (each coordinate in [0, 1]), in lever
        order."""
        if len(u) != len(self.levers):
            raise ValueError(f"{len(u)} coordinates for {len(self.levers)} levers")
        out: dict[str, float] = {}
        for i in self._order():
            out[self.levers[i].name] = self.levers[i].value(float(u[i]), out)
        return {name: out[name] for name in self.names}

    def position(self, values: Mapping[str, float]) -> np.ndarray:
        """The cube point of the lever ``values`` (the inverse of :meth:`values`; coordinates
        outside [0, 1] for values outside the ranges)."""
        return np.array([lever.position(float(values[lever.name]), values)
                         for lever in self.levers])


def check_levers(levers: Sequence[Lever], params: Parameters,
                 origin: str = "--levers") -> LeverBox:
    """Validate levers against the parameter set they move.

    Checks: at least one lever, no parameter twice, a dependent end names another lever with
    numeric ends, every interval non-empty (a dependent one over the whole range of the lever it
    names), a log scale on numeric ends > 0, and every end inside the parameter's validated
    range (``params.with_values`` at each end, so the file's cross-checks apply).

    Raises
    ------
    InputError
        One line naming the lever and what is wrong.
    """
    levers = tuple(levers)
    if not levers:
        raise InputError(f"{origin}: no levers given; allowed at least one")
    by_name: dict[str, Lever] = {}
    for lever in levers:
        if lever.name in by_name:
            raise InputError(f"{origin}: {lever.name} is given twice")
        by_name[lever.name] = lever
    for lever in levers:
        where = f"{origin}: {lever.describe()}"
        if isinstance(lever.low, str) and isinstance(lever.high, str):
            raise InputError(f"{where}: at most one end may name another lever")
        ref = lever.reference
        corners: list[dict[str, float]]
        if ref is None:
            corners = [{}]
        else:
            other = by_name.get(ref)
            if other is None or other is lever:
                others = ", ".join(n for n in by_name if n != lever.name)
                raise InputError(f"{where}: '{ref}' is not another lever of the file; allowed "
                                 f"a number or one of {others}")
            if other.reference is not None:
                raise InputError(f"{where}: {ref} has a dependent end itself; allowed a lever "
                                 "with numeric ends")
            if lever.scale == "log":
                raise InputError(f"{where}: a log scale needs numeric ends")
            corners = [{ref: float(other.low)}, {ref: float(other.high)}]  # type: ignore[arg-type]
        for corner in corners:
            lo, hi = lever.ends(corner)
            at = "".join(f" at {k} = {v:g}" for k, v in corner.items())
            if not lo < hi:
                raise InputError(f"{where}: low must be below high{at} ({lo:g} >= {hi:g})")
            if lever.scale == "log" and not lo > 0.0:
                raise InputError(f"{where}: a log scale needs low > 0")
            for end in (lo, hi):
                try:
                    params.with_values({**corner, lever.name: end})
                except InputError as exc:
                    why = str(exc).splitlines()[0].removeprefix("override: ")
                    raise InputError(f"{where}: {why}") from None
    return LeverBox(levers, origin)
