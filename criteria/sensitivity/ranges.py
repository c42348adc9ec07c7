"""Ranges of the parameters a sensitivity study varies (docs/sensitivity.md section 2).

A range names a parameter like a ``-p`` override (``section.name``) and gives the interval its
value is sampled from, ``low < high``, in the schema's SI unit.  Ranges come from the command line
(``--vary crack.mu_s=0.2:0.5``) or from a TOML file of the same shape as a parameter file::

    [crack]
    mu_s = { low = 0.15, high = 0.5, unit = "1", source = "[C] docs/model.md 12.2" }

(``unit`` is required and must be the schema's: values are SI and never converted; ``source``
is optional and kept in summary.json).  :func:`check_ranges` validates a set of ranges against a
parameter set: a scalar parameter, ``low < high``, both ends inside the field's validated range
(checked by building ``params.with_values`` at each end, so the cross-checks of the parameter
file apply too).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

from pbxmat.errors import InputError
from pbxmat.parameters import SCHEMA, Field, Parameters, read_toml_file

#: parameter kinds a range can vary (vectors and switches cannot be sampled from an interval)
SCALAR_KINDS = ("float", "float_or_derived")
ENTRY_KEYS = ("low", "high", "unit", "source")


@dataclass(frozen=True)
class ParameterRange:
    """The interval one parameter is sampled from.

    Attributes
    ----------
    name : str
        Dotted parameter name, e.g. "crack.mu_s".
    low, high : float
        Ends of the interval, low < high, in ``unit``.
    unit : str
        The schema's SI unit of the parameter.
    source : str
        Where the interval comes from (the file's ``source`` entry; "--vary" on the command
        line).
    origin : str
        The option that gave it ("--vary" or "--ranges FILE"), for error messages.
    """

    name: str
    low: float
    high: float
    unit: str
    source: str = "--vary"
    origin: str = "--vary"

    @property
    def width(self) -> float:
        """high - low, in ``unit``."""
        return self.high - self.low

    def describe(self) -> str:
        """'crack.mu_s = 0.2 - 0.5 [1]'."""
        return f"{self.name} = {self.low:g} - {self.high:g} [{self.unit}]"


def _field(name: str, where: str) -> Field:
    section, _, key = name.partition(".")
    if section not in SCHEMA or key not in SCHEMA[section]:
        raise InputError(f"{where}: unknown parameter '{name}': expected section.name, e.g. "
                         f"crack.mu_s (sections: {', '.join(SCHEMA)})")
    field = SCHEMA[section][key]
    if field.kind not in SCALAR_KINDS:
        raise InputError(f"{where}: {name} is a {field.kind} parameter; allowed: scalar "
                         "parameters (a vector or a switch has no interval to sample)")
    return field


def number(text: object, what: str, where: str) -> float:
    """``text`` as a finite float; else one InputError line "WHERE: WHAT = TEXT ..."."""
    if isinstance(text, bool):
        raise InputError(f"{where}: {what} = {text!r} is not a number")
    try:
        value = float(text)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"{where}: {what} = {text!r} is not a number") from None
    if not math.isfinite(value):
        raise InputError(f"{where}: {what} = {text!r}; allowed a finite number")
    return value


def parse_vary(text: str) -> ParameterRange:
    """One ``--vary section.name=LOW:HIGH`` (values in the schema's SI unit).

    Raises
    ------
    InputError
        On a malformed text, an unknown or non-scalar parameter, or a non-number end (the
        ends' order and bounds are checked by :func:`check_ranges`).
    """
    where = f"--vary {text}"
    name, eq, interval = (s.strip() for s in text.partition("="))
    low_text, colon, high_text = interval.partition(":")
    if not (eq and colon and name and low_text.strip() and high_text.strip()):
        raise InputError(f"{where}: expected section.name=LOW:HIGH, e.g. crack.mu_s=0.2:0.5")
    field = _field(name, where)
    return ParameterRange(name, number(low_text.strip(), "low", where),
                          number(high_text.strip(), "high", where), field.unit)


def range_entries(path: str | Path, option: str = "--ranges",
                  extra_keys: tuple[str, ...] = ()) -> Iterator[tuple[str, Field, dict, str]]:
    """``(name, field, entry, where)`` of every entry of a ranges file (module docstring), in
    the file's order, ``where`` the prefix of its error lines ("OPTION FILE: section.name").

    Checked here: the file reads as TOML, every top-level key is a section of scalar schema
    fields, every entry is a table with ``low``, ``high`` and ``unit`` and no key beyond
    :data:`ENTRY_KEYS` and ``extra_keys``, and its unit is the schema's.  The ends are the
    caller's to read (:func:`read_ranges`: numbers).

    Raises
    ------
    InputError
        One line naming the file, the entry and what is wrong.
    """
    file = Path(path)
    raw = read_toml_file(file, f"{option}: file")
    allowed = (*ENTRY_KEYS, *extra_keys)
    for section, entries in raw.items():
        if not isinstance(entries, dict):
            raise InputError(f"{option} {file.name}: '{section}' must be a section [{section}] "
                             "of ranges")
        for key, entry in entries.items():
            name = f"{section}.{key}"
            where = f"{option} {file.name}: {name}"
            field = _field(name, f"{option} {file.name}")
            if not isinstance(entry, dict) or not {"low", "high", "unit"} <= entry.keys():
                optional = "".join(f", {k}" for k in allowed if k not in ("low", "high",
                                                                          "unit"))
                raise InputError(f"{where}: must be a table {{ low, high, unit[{optional}] }}")
            unknown = sorted(set(entry) - set(allowed))
            if unknown:
                raise InputError(f"{where}: unknown key '{unknown[0]}'; allowed "
                                 f"{', '.join(allowed)}")
            if entry["unit"] != field.unit:
                raise InputError(f"{where} has unit {entry['unit']!r}; the schema's unit is "
                                 f"{field.unit!r} (values are SI and never converted)")
            yield name, field, entry, where


def read_ranges(path: str | Path) -> list[ParameterRange]:
    """The ranges of a TOML file (module docstring), in the file's order.

    Raises
    ------
    InputError
        On a missing or invalid file, an unknown or non-scalar parameter, a missing ``low``,
        ``high`` or ``unit``, a unit other than the schema's, or an unknown key.
    """
    origin = f"--ranges {Path(path).name}"
    return [ParameterRange(name, number(entry["low"], "low", where),
                           number(entry["high"], "high", where), field.unit,
                           str(entry.get("source", Path(path).name)), origin)
            for name, field, entry, where in range_entries(path)]


def check_ranges(ranges: Iterable[ParameterRange],
                 params: Parameters) -> tuple[ParameterRange, ...]:
    """Validate the ranges of a study against the parameter set they vary.

    Parameters
    ----------
    ranges : iterable of ParameterRange
        From :func:`parse_vary` and :func:`read_ranges`.
    params : Parameters
        The base parameter set (the parameters not varied keep its values).

    Returns
    -------
    tuple of ParameterRange
        The ranges, in the order given.

    Raises
    ------
    InputError
        Fewer than two ranges, a parameter given twice, ``low >= high``, or an end outside the
        parameter's validated range (the line names the field and its range).
    """
    ranges = tuple(ranges)
    if len(ranges) < 2:
        raise InputError(f"--vary/--ranges: {len(ranges)} parameter(s) given; allowed at least "
                         "two (a global sensitivity ranks parameters; for one, run a sweep)")
    seen: set[str] = set()
    for r in ranges:
        if r.name in seen:
            raise InputError(f"{r.origin}: {r.name} is given twice")
        seen.add(r.name)
        where = f"{r.origin}: {r.name}={r.low:g}:{r.high:g}"
        if not r.low < r.high:
            raise InputError(f"{where}: low must be below high")
        for end in (r.low, r.high):
            try:
                params.with_values({r.name: end})
            except InputError as exc:
                why = str(exc).splitlines()[0].removeprefix("override: ")
                raise InputError(f"{where}: {why}") from None
    return ranges
