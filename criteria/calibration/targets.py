"""Calibration targets: the file format, its validation, and each target's violation
(docs/calibration.md sections 1 and 4).

A targets file is TOML: an optional ``[meta]`` table (``name``, ``description``) and one
``[targets.NAME]`` table per target::

    [targets.critical_velocity]
    quantity = "critical-velocity"          # criteria.calibration.quantities.QUANTITIES
    settings = { low = 1.0, high = 12.0, tol = 0.05 }   # the quantity's; defaults otherwise
    unit = "m/s"                            # the quantity's SI unit, never converted
    band = { low = 4.0, high = 4.5 }        # either end may be left out (open)
    weight = 1.0                            # > 0
    source = "[P] Duan et al. 2023 ..."     # starts with [P], [L], [D] or [C]
    description = "..."                     # optional

    [targets.no_ignition_1e3]
    quantity = "point-ignition"
    settings = { test = "uniaxial-stress", rate = 1.0e3, strain = 0.05 }
    expect = "no-ignition"                  # an expectation quantity: expect, not band/unit
    weight = 0.5
    source = "[L] ..."

``scale`` (> 0, in the unit) is the violation's scale; it is required when the band has an
open end or zero width and defaults to the band's width otherwise.  ``cells`` and ``duration``
of the drop-weight quantities default to the command's ``--cells`` and ``--duration``.

Violation of one target (dimensionless, >= 0):

- band: 0 inside ``[low, high]``, ``(low - x) / scale`` below, ``(x - high) / scale`` above
  (``scale`` the band's width unless given);
- expectation: the quantity's graded penalty in [0, 1] (0 as expected, 1 every clause missed);
- a target whose measurement is missing (a run failed in a solver, or the quantity has no
  value) counts as :data:`MISSING_VIOLATION`.

The score of a candidate set is ``sum_i weight_i violation_i`` over its targets.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from criteria.calibration.quantities import (
    FROM_COMMAND,
    MISSING,
    QUANTITIES,
    REQUIRED,
    TIERS,
    Experiment,
    Quantity,
)
from criteria.executor import Outcome
from pbxmat.errors import InputError
from pbxmat.parameters import SOURCE_TAGS, read_toml_file

#: the violation of a target without a value: ten scales beyond its band (docs/calibration.md
#: section 4), above the violations of the shipped targets on the shipped sets
MISSING_VIOLATION = 10.0
TARGET_KEYS = ("quantity", "settings", "unit", "band", "scale", "expect", "weight", "source",
               "description")
META_KEYS = ("name", "description")


def display(x: float, unit: str) -> str:
    """A value for the tables in a readable unit: Pa as MPa, s as us, else as it is."""
    if unit == "Pa":
        return f"{x / 1e6:.4g} MPa"
    if unit == "s":
        return f"{x * 1e6:.4g} us"
    return f"{x:.4g} {unit}".rstrip()


@dataclass(frozen=True)
class Band:
    """The values a band quantity should take; an end None is open."""

    low: float | None
    high: float | None

    @property
    def width(self) -> float:
        """high - low (inf with an open end)."""
        if self.low is None or self.high is None:
            return math.inf
        return self.high - self.low

    def miss(self, x: float) -> float:
        """How far ``x`` lies beyond the band, in its unit: negative below, positive above, 0
        inside."""
        if self.low is not None and x < self.low:
            return x - self.low
        if self.high is not None and x > self.high:
            return x - self.high
        return 0.0

    def describe(self, unit: str) -> str:
        """'4 - 4.5 m/s', '<= 0.3 m/s', '>= 2 MPa'."""
        if self.low is None:
            return f"<= {display(self.high, unit)}"
        if self.high is None:
            return f">= {display(self.low, unit)}"
        return f"{display(self.low, unit)} - {display(self.high, unit)}"

    def as_summary(self) -> dict[str, float | None]:
        return {"low": self.low, "high": self.high}


@dataclass(frozen=True)
class Assessment:
    """One target on one candidate set.

    Attributes
    ----------
    target : str
        The target's name.
    value : float or None
        Band targets: the value [unit] (a bound when ``status`` is "censored").
    text : str
        The measurement as it reads (value or categorical outcome).
    status : str
        "ok", "censored" or "missing".
    violation : float
        The dimensionless violation (module docstring).
    weight : float
    miss : float or None
        Band targets: how far the value lies beyond the band [unit] (negative below).
    """

    target: str
    value: float | None
    text: str
    status: str
    violation: float
    weight: float
    miss: float | None = None

    @property
    def contribution(self) -> float:
        """weight x violation: the target's share of the score."""
        return self.weight * self.violation

    @property
    def holds(self) -> bool:
        return self.violation == 0.0 and self.status != MISSING


@dataclass(frozen=True)
class Target:
    """One validated target (module docstring)."""

    name: str
    quantity: Quantity
    settings: Mapping[str, Any]
    weight: float
    source: str
    band: Band | None = None
    scale: float | None = None
    expect: Any = None
    description: str = ""

    @property
    def unit(self) -> str:
        return self.quantity.unit

    @property
    def tier(self) -> str:
        return self.quantity.tier

    @property
    def experiments(self) -> tuple[Experiment, ...]:
        return self.quantity.experiments(self.settings)

    def describe(self) -> str:
        """The band or the expectation, e.g. '4 - 4.5 m/s' or "expect 'no-ignition'"."""
        if self.band is not None:
            return self.band.describe(self.unit)
        return f"expect {self.expect!r}"

    def assess(self, results: Mapping[Any, Outcome]) -> Assessment:
        """The target's value and violation from the records of its experiments."""
        m = self.quantity.measure(self.settings, results, self.expect)
        if m.status == MISSING:
            return Assessment(self.name, None, m.text, MISSING, MISSING_VIOLATION, self.weight)
        if self.band is None:
            return Assessment(self.name, None, m.text, m.status, float(m.penalty), self.weight)
        miss = self.band.miss(m.value)
        scale = self.scale if self.scale is not None else self.band.width
        return Assessment(self.name, m.value, m.text, m.status, abs(miss) / scale,
                          self.weight, miss)

    def as_summary(self) -> dict[str, Any]:
        """JSON-ready definition: quantity, settings, band or expectation, scale, weight,
        tier, the commands that measure it, source."""
        return {"quantity": self.quantity.name, "definition": self.quantity.definition,
                "unit": self.unit, "settings": dict(self.settings),
                "band": None if self.band is None else self.band.as_summary(),
                "expect": self.expect,
                "scale": self.scale if self.scale is not None or self.band is None
                else self.band.width,
                "weight": self.weight, "tier": self.tier,
                "commands": [e.describe() for e in self.experiments],
                "source": self.source, "description": self.description}


@dataclass(frozen=True)
class TargetSet:
    """The targets of a file, in its order."""

    targets: tuple[Target, ...]
    name: str = ""
    description: str = ""
    path: Path | None = None

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(t.name for t in self.targets)

    def of_tiers(self, tiers: Iterable[str]) -> tuple[Target, ...]:
        """The targets of the given tiers, in the file's order."""
        tiers = set(tiers)
        return tuple(t for t in self.targets if t.tier in tiers)

    def experiments(self, tiers: Iterable[str] = TIERS) -> tuple[Experiment, ...]:
        """The distinct experiments of the targets of ``tiers``, in first-use order."""
        return tuple(dict.fromkeys(e for t in self.of_tiers(tiers) for e in t.experiments))


def score(assessments: Iterable[Assessment]) -> float:
    """sum of weight x violation."""
    return float(sum(a.contribution for a in assessments))


def _number(value: Any, where: str, what: str, allowed: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value):
        raise InputError(f"{where}: {what} = {value!r}; {allowed}")
    return float(value)


def _settings(quantity: Quantity, raw: Any, where: str, cells: int,
              duration_s: float) -> dict[str, Any]:
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise InputError(f"{where}: settings must be a table of {', '.join(quantity.settings)}")
    for key in raw:
        if key not in quantity.settings:
            raise InputError(f"{where}: unknown setting '{key}' of {quantity.name}; allowed "
                             f"{', '.join(quantity.settings)}")
    out = {}
    command = {"cells": cells, "duration": duration_s}
    for key, spec in quantity.settings.items():
        if key in raw:
            out[key] = spec.check(key, raw[key], where)
        elif spec.default is REQUIRED:
            raise InputError(f"{where}: settings.{key} is required for {quantity.name}; "
                             f"{spec.allowed(key)}")
        else:
            out[key] = command[key] if spec.default is FROM_COMMAND else spec.default
    quantity.check_settings(out, where)
    return out


def _band(quantity: Quantity, entry: Mapping[str, Any], where: str) -> tuple[Band, float | None]:
    raw = entry.get("band")
    if "expect" in entry:
        raise InputError(f"{where}: {quantity.name} is a band quantity: give band, not expect")
    if entry.get("unit") != quantity.unit:
        raise InputError(f"{where}: unit = {entry.get('unit')!r}; the quantity's unit is "
                         f"{quantity.unit!r} (values are SI and never converted)")
    allowed = "allowed a table { low, high } of numbers, either end left out (open)"
    if not isinstance(raw, dict) or not raw or set(raw) - {"low", "high"}:
        raise InputError(f"{where}: band = {raw!r}; {allowed}")
    low, high = (None if raw.get(k) is None else _number(raw[k], where, f"band.{k}", allowed)
                 for k in ("low", "high"))
    if low is not None and high is not None and low > high:
        raise InputError(f"{where}: band.low = {low:g} is above band.high = {high:g}")
    band = Band(low, high)
    scale = entry.get("scale")
    if scale is not None:
        scale = _number(scale, where, "scale", f"allowed a number > 0 [{quantity.unit}]")
        if not scale > 0.0:
            raise InputError(f"{where}: scale = {scale:g}; allowed a number > 0 "
                             f"[{quantity.unit}]")
    elif not 0.0 < band.width < math.inf:
        raise InputError(f"{where}: scale is required for a band with an open end or zero "
                         f"width; allowed a number > 0 [{quantity.unit}]")
    return band, scale


def _target(name: str, entry: Any, origin: str, cells: int, duration_s: float) -> Target:
    where = f"{origin}: [targets.{name}]"
    if not isinstance(entry, dict):
        raise InputError(f"{where} must be a table")
    for key in entry:
        if key not in TARGET_KEYS:
            raise InputError(f"{where}: unknown key '{key}'; allowed {', '.join(TARGET_KEYS)}")
    quantity = QUANTITIES.get(entry.get("quantity"))  # type: ignore[arg-type]
    if quantity is None:
        raise InputError(f"{where}: quantity = {entry.get('quantity')!r}; allowed "
                         f"{', '.join(QUANTITIES)}")
    weight = _number(entry.get("weight"), where, "weight", "allowed a number > 0")
    if not weight > 0.0:
        raise InputError(f"{where}: weight = {weight:g}; allowed a number > 0")
    source = entry.get("source")
    if not isinstance(source, str) or not source.strip().startswith(SOURCE_TAGS):
        raise InputError(f"{where}: source = {source!r}; allowed a citation starting with one "
                         f"of {', '.join(SOURCE_TAGS)}")
    description = entry.get("description", "")
    if not isinstance(description, str):
        raise InputError(f"{where}: description must be text")
    settings = _settings(quantity, entry.get("settings"), where, cells, duration_s)
    common = dict(name=name, quantity=quantity, settings=settings, weight=weight,
                  source=source.strip(), description=description.strip())
    if quantity.kind == "expect":
        for key in ("band", "scale", "unit"):
            if key in entry:
                raise InputError(f"{where}: {quantity.name} is an expectation quantity: give "
                                 f"expect, not {key}")
        if "expect" not in entry:
            raise InputError(f"{where}: expect is required for {quantity.name}")
        return Target(**common, expect=quantity.check_expect(entry["expect"], where))
    band, scale = _band(quantity, entry, where)
    return Target(**common, band=band, scale=scale)


def load_targets(path: str | Path, *, cells: int = 40, duration_s: float = 300e-6) -> TargetSet:
    """Load and validate a targets file (module docstring).

    Parameters
    ----------
    path : path-like
        The TOML file.
    cells, duration_s : int, float
        The column's cells and simulated time [s] of the drop-weight targets that do not set
        their own (the command's ``--cells`` and ``--duration``).

    Raises
    ------
    InputError
        One line naming the file, the target, the key and what is allowed.
    """
    file = Path(path)
    raw = read_toml_file(file, "--targets: file")
    origin = file.name
    for key in raw:
        if key not in ("meta", "targets"):
            raise InputError(f"{origin}: unknown table [{key}]; allowed [meta], [targets.NAME]")
    meta = raw.get("meta", {})
    if not isinstance(meta, dict) or set(meta) - set(META_KEYS) or \
            not all(isinstance(v, str) for v in meta.values()):
        raise InputError(f"{origin}: [meta] allows the texts {', '.join(META_KEYS)}")
    entries = raw.get("targets")
    if not isinstance(entries, dict) or not entries:
        raise InputError(f"{origin}: no [targets.NAME] tables; allowed at least one target")
    targets = tuple(_target(str(name), entry, origin, cells, duration_s)
                    for name, entry in entries.items())
    return TargetSet(targets, meta.get("name", ""), meta.get("description", ""), file)

