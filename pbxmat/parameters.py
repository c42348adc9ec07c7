"""Parameter files: loading, validation, overrides and writing (docs/model.md section 11).

A parameter file is TOML with one table per section; each entry is an inline table
``{ value = ..., unit = "...", source = "[P|L|D|C] ..." }``.  The schema below fixes, for every
entry, its unit (SI, never converted), its kind and its physical range.  Loading checks every
field and reports every problem, one line each.

>>> params = load_parameters()                      # the shipped defaults
>>> params.crack.mu_s
0.35
>>> params = load_parameters(overrides=["crack.mu_s=0.3"])
"""

from __future__ import annotations

import math
import sys
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path
from types import MappingProxyType
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from pbxmat.errors import InputError


def shipped_file(name: str) -> Path:
    """A file of the shipped data (the repository's data/ folder, installed as the package
    ``pbxmat.data``), wherever pbxmat is installed, e.g. ``shipped_file("pbx_hmx95.toml")``;
    in a checkout (pbxmat/ beside data/ and pyproject.toml), that checkout's data/ folder, so
    that a second checkout on the path is not served the data of the one installed in
    editable mode."""
    root = Path(__file__).resolve().parents[1]
    if (root / "pyproject.toml").is_file() and (root / "data" / name).is_file():
        return root / "data" / name
    try:
        return Path(str(files("pbxmat.data").joinpath(name)))
    except ModuleNotFoundError:  # not installed, and not a file of the checkout either
        return root / "data" / name


DEFAULT_PARAMETER_FILE = shipped_file("pbx_hmx95.toml")

SOURCE_TAGS = ("[P]", "[L]", "[D]", "[C]")


@dataclass(frozen=True)
class Field:
    """Schema of one parameter: unit, kind and allowed range.

    ``kind`` is ``"float"``, ``"bool"``, ``"vector"`` (list of floats of length ``size``) or
    ``"float_or_derived"`` (a float, or the string ``"derived"``).  ``lo``/``hi`` bound the value
    (or every element of a vector); ``lo_open``/``hi_open`` make a bound strict.  Every number
    of the schema has both bounds finite, physical limits named in ``doc`` or beside the
    constants of the module (a test keeps it so for the fields added later).
    """

    unit: str
    kind: str = "float"
    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False
    size: int = 0
    doc: str = ""

    def range_text(self, name: str) -> str:
        left = "" if self.lo == -math.inf else f"{self.lo:g} {'<' if self.lo_open else '<='} "
        right = "" if self.hi == math.inf else f" {'<' if self.hi_open else '<='} {self.hi:g}"
        return f"{left}{name}{right}"

    def in_range(self, x: float) -> bool:
        if not math.isfinite(x):
            return False
        if x < self.lo or (self.lo_open and x == self.lo):
            return False
        return not (x > self.hi or (self.hi_open and x == self.hi))


def _pos(unit: str, hi: float, doc: str = "") -> Field:
    return Field(unit, lo=0.0, lo_open=True, hi=hi, doc=doc)


def _nonneg(unit: str, hi: float, doc: str = "") -> Field:
    return Field(unit, lo=0.0, hi=hi, doc=doc)


def _frac(doc: str = "", hi_open: bool = True) -> Field:
    return Field("1", lo=0.0, hi=1.0, hi_open=hi_open, doc=doc)


# Physical limits of the bounds below, named once [SI]: every field has a lower and an upper
# bound, generous against any PBX but far inside what double precision and the model survive
# (a prefactor of 1e300 overflows rho Q_r Z; issue 17).
DENSITY_MAX = 25_000.0     # kg/m^3, above the densest element (osmium, 22 590)
MODULUS_MAX = 1e12         # Pa, above diamond's moduli
STRESS_MAX = 1e10          # Pa, a quarter of HMX's detonation pressure, far above PBX strengths
RATE_MAX = 1e12            # 1/s, a relaxation faster than a picosecond: beyond a continuum
SPEED_MAX = 1e4            # m/s, above any solid's sound speed and any detonation velocity
HEAT_CAPACITY_MAX = 1e5    # J/(kg K), above any substance's (hydrogen gas: 1.4e4)
CONDUCTIVITY_MAX = 1e4     # W/(m K), above diamond's (2.2e3)
ENERGY_MAX = 1e8           # J/kg, above any heat of reaction (hydrogen: 1.4e8) bar nuclear
VISCOSITY_MAX = 1e12       # Pa s, a glass at its transition
MICRO_LENGTH_MAX = 1e-3    # m, a micro-structural length (void cell, melt layer) under 1 mm
LENGTH_MAX = 0.1           # m, ten times the drop-weight tablet
APPARATUS_LENGTH_MAX = 1.0  # m, a laboratory apparatus
TIME_MAX = 5e-3            # s, the longest drop-weight run (pbxmat.dropweight.column)

SCHEMA: dict[str, dict[str, Field]] = {
    "elastic": {
        "rho0": _pos("kg/m^3", DENSITY_MAX, "initial (porous) density"),
        "nu": Field("1", lo=0.0, hi=0.5, hi_open=True, doc="Poisson's ratio"),
    },
    "viscoelastic": {
        "G_n": Field("Pa", kind="vector", lo=0.0, lo_open=True, hi=MODULUS_MAX, size=5,
                     doc="Maxwell element shear moduli"),
        "r_n": Field("1/s", kind="vector", lo=0.0, hi=RATE_MAX, size=5,
                     doc="Maxwell element relaxation rates 1/tau_n"),
    },
    "crack": {
        "a_cr": _pos("m", LENGTH_MAX, "Visco-SCRAM crack parameter"),
        "c_init": _pos("m", LENGTH_MAX, "initial mean crack radius"),
        "m": Field("1", lo=1.0, hi=50.0, doc="growth-law exponent"),
        "v_max": _pos("m/s", SPEED_MAX, "terminal crack speed (below the Rayleigh speed)"),
        "beta_v": _pos("m/s", SPEED_MAX, "crack-speed prefactor"),
        "alpha_v": Field("1", lo=0.0, hi=2.0, doc="crack-speed rate exponent"),
        "K0": _pos("Pa m^0.5", 1e8,
                   "crack-growth threshold stress intensity (bound: the toughest metals, "
                   "about 1e8 Pa m^0.5; a PBX is near 1e5-1e6)"),
        "mu_s": Field("1", lo=0.0, hi=2.0, doc="static crack-face friction (until it slides)"),
        "mu_d": Field("1", lo=0.0, hi=2.0, doc="kinetic crack-face friction (while it slides)"),
        "tau_rate": Field("s", lo=0.0, lo_open=True, hi=1e-5,
                          doc="lag of the strain rate seen by the crack-speed law"),
    },
    "plasticity": {
        "q1": Field("1", lo=0.0, lo_open=True, hi=3.0),
        "q2": Field("1", lo=0.0, lo_open=True, hi=3.0),
        "q3": Field("1", lo=0.0, lo_open=True, hi=9.0),
        "sigma0": _pos("Pa", STRESS_MAX, "matrix yield strength at eps_dot0"),
        "h": _nonneg("Pa", MODULUS_MAX, "hardening modulus (bound: an elastic modulus)"),
        "n_JC": Field("1", lo=0.0, lo_open=True, hi=2.0, doc="hardening exponent"),
        "C_JC": Field("1", lo=0.0, lo_open=True, hi=1.0,
                      doc="rate coefficient (> 0: viscoplastic)"),
        "eps_dot0": _pos("1/s", 1e8, "reference strain rate (bound: the fastest loading "
                                     "pbxmat.point.loading.RATE_RANGE admits)"),
        "f0": _frac("initial porosity"),
        "k_omega": _nonneg("1", 10.0, "shear-porosity coefficient (Nahshon-Hutchinson use "
                                      "0-3)"),
        "alpha_p": Field("1", lo=0.0, hi=1.0,
                         doc="pressure sensitivity of the shear term of the yield surface "
                             "(bound: a strength that doubles per unit pressure)"),
    },
    "eos": {
        "c_B": Field("m/s", kind="float_or_derived", lo=0.0, lo_open=True, hi=SPEED_MAX,
                     doc="bulk sound speed"),
        "s_H": Field("1", lo=0.0, hi=5.0, doc="Hugoniot slope"),
        "Gamma_s": Field("1", lo=0.0, hi=5.0, doc="Grueneisen coefficient"),
        "p_spall": _nonneg("Pa", STRESS_MAX, "spall (tensile pressure) cutoff"),
    },
    "thermal": {
        "T0": Field("K", lo=1.0, hi=1000.0, doc="initial temperature"),
        "c_v": _pos("J/(kg K)", HEAT_CAPACITY_MAX, "specific heat"),
        "k": _pos("W/(m K)", CONDUCTIVITY_MAX, "thermal conductivity"),
        "chi": _frac("Taylor-Quinney share of inelastic work", hi_open=False),
    },
    "reaction": {
        "Z": _nonneg("1/s", 1e30, "Arrhenius prefactor (bound: eight decades above the "
                                  "largest condensed-phase decomposition prefactors, ~1e22)"),
        "T_a": _pos("K", 1e6, "activation temperature (bound: 8 MJ/mol, beyond any bond)"),
        "Q_r": _nonneg("J/kg", ENERGY_MAX, "heat of reaction"),
        "r0": _nonneg("m/s", SPEED_MAX, "burn rate at 1 MPa (bound: a detonation velocity)"),
        "n_b": Field("1", lo=0.0, hi=3.0, doc="burn-rate pressure exponent"),
    },
    "hotspot": {
        "T_m": Field("K", lo=200.0, hi=2000.0, doc="melting temperature"),
        "L_f": _nonneg("J/kg", 1e7, "latent heat of melting (bound: above any solid's)"),
        "kappa_v": Field("1", lo=1.0, hi=100.0,
                         doc="sliding-velocity factor of the elastic slip: 1/phi, phi the active "
                             "fraction of the crack population (bounds: 1 % <= phi <= 1)"),
        "beta_p": _nonneg("1", 10.0, "factor of the crack-face sliding from the matrix's plastic "
                                     "shear, v_c,p = beta_p 2 c sqrt(3) eps_p_dot (0: off)"),
        "a_p": Field("1", lo=0.0, lo_open=True, hi=1.0,
                     doc="active share of the cracks that carry the plastic sliding"),
        "eta_melt": _nonneg("Pa s", VISCOSITY_MAX, "melt viscosity"),
        "l_melt": _pos("m", MICRO_LENGTH_MAX, "melt layer width"),
        "b0": _pos("m", MICRO_LENGTH_MAX, "void cell outer radius"),
        "eta_void": _nonneg("Pa s", VISCOSITY_MAX, "matrix viscosity around a void"),
        "L_x": _pos("m", LENGTH_MAX, "crack-slab depth"),
        "T_runaway": Field("K", lo=300.0, hi=5000.0, doc="runaway temperature"),
    },
    "apparatus": {
        "M_hammer": _pos("kg", 100.0, "drop-hammer mass (drop-weight hammers: 2-10 kg)"),
        "R_tab": _pos("m", LENGTH_MAX, "tablet radius"),
        "H_tab": _pos("m", LENGTH_MAX, "tablet height"),
        "H_pillar": _pos("m", APPARATUS_LENGTH_MAX, "striking-pillar height"),
        "R_sleeve_out": _pos("m", APPARATUS_LENGTH_MAX, "guide-sleeve outer radius"),
        "H_sleeve": _pos("m", APPARATUS_LENGTH_MAX, "guide-sleeve height (the r-z model)"),
        "clearance": Field("m", lo=0.0, hi=1e-3,
                           doc="radial sleeve-tablet clearance (bound: 5 % of the tablet radius)"),
    },
    "steel": {
        "rho": _pos("kg/m^3", DENSITY_MAX),
        "E": _pos("Pa", MODULUS_MAX),
        "nu": Field("1", lo=0.0, hi=0.5, hi_open=True),
        "k": _pos("W/(m K)", CONDUCTIVITY_MAX),
        "c_v": _pos("J/(kg K)", HEAT_CAPACITY_MAX),
    },
    "friction": {
        "mu_wall": Field("1", lo=0.0, hi=2.0, doc="sleeve-wall friction"),
        "mu_face": Field("1", lo=0.0, hi=2.0, doc="pillar-face friction"),
        "m_f": Field("1", lo=0.0, hi=1.0, doc="friction cap / shear strength"),
        "v_ref": _pos("m/s", 100.0, "friction regularisation speed (bound: twice the fastest "
                                    "impact)"),
    },
    "criteria": {
        "Tc_fixed": Field("K", lo=300.0, hi=5000.0, doc="fixed critical temperature option"),
        "use_fixed_Tc": Field("1", kind="bool"),
        "dP_jump": _pos("Pa", STRESS_MAX, "pressure-jump threshold"),
        "dt_jump": _pos("s", TIME_MAX, "pressure-jump duration"),
        "t_window": _pos("s", TIME_MAX, "window for the P jump after Tc"),
        "require_pressure_jump": Field("1", kind="bool"),
    },
}


class Section(Mapping[str, Any]):
    """Read-only view of one section: ``section.name`` or ``section["name"]``."""

    def __init__(self, name: str, values: Mapping[str, Any]) -> None:
        self._name = name
        self._values = MappingProxyType(dict(values))
        # plain attributes, so that ``section.name`` in the model's right-hand sides is an
        # ordinary lookup (``__getattr__`` only reports a missing name)
        self.__dict__.update({k: v for k, v in self._values.items()
                              if not k.startswith("_") and not hasattr(type(self), k)})

    def __getattr__(self, key: str) -> Any:
        try:
            return self._values[key]
        except KeyError:
            raise AttributeError(f"parameter section '{self._name}' has no entry '{key}'") from None

    def __getitem__(self, key: str) -> Any:
        return self._values[key]

    def __iter__(self):
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __repr__(self) -> str:
        return f"Section({self._name!r}, {dict(self._values)!r})"


class Parameters:
    """A validated parameter set: values in SI, with units and sources kept beside them.

    Access values as ``params.crack.mu_s``; ``params.get("crack.mu_s")`` does the same by dotted
    name; ``params.with_values({"crack.mu_s": 0.3})`` returns a validated copy.
    """

    def __init__(self, entries: Mapping[str, Mapping[str, Mapping[str, Any]]],
                 meta: Mapping[str, Any] | None = None, path: Path | None = None) -> None:
        self._entries = {s: {k: dict(v) for k, v in e.items()} for s, e in entries.items()}
        self.meta = dict(meta or {})
        self.path = path
        self._sections = {s: Section(s, {k: v["value"] for k, v in e.items()})
                          for s, e in self._entries.items()}
        self.__dict__.update({s: sec for s, sec in self._sections.items()
                              if not hasattr(type(self), s)})

    def __getattr__(self, section: str) -> Section:
        sections = self.__dict__.get("_sections", {})
        if section in sections:
            return sections[section]
        raise AttributeError(f"no parameter section '{section}'")

    def __reduce__(self):
        # rebuilt from its entries (the section views are derived), so it pickles for worker
        # processes
        return (Parameters, (self._entries, self.meta, self.path))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Parameters):
            return NotImplemented
        return (self._entries, self.meta, self.path) == (other._entries, other.meta, other.path)

    __hash__ = None  # mutable meta: not hashable

    def get(self, dotted: str) -> Any:
        section, key = _split(dotted)
        return self._entries[section][key]["value"]

    def unit(self, dotted: str) -> str:
        section, key = _split(dotted)
        return self._entries[section][key]["unit"]

    def source(self, dotted: str) -> str:
        section, key = _split(dotted)
        return self._entries[section][key]["source"]

    def names(self) -> list[str]:
        return [f"{s}.{k}" for s, e in self._entries.items() for k in e]

    def with_values(self, values: Mapping[str, Any],
                    sources: Mapping[str, str] | None = None) -> Parameters:
        """A validated copy with some values replaced (and, optionally, their sources)."""
        entries = {s: {k: dict(v) for k, v in e.items()} for s, e in self._entries.items()}
        for dotted, value in values.items():
            section, key = _split(dotted)
            entries[section][key]["value"] = value
            if sources and dotted in sources:
                entries[section][key]["source"] = sources[dotted]
        return Parameters(_validate(entries, origin="override"), self.meta, self.path)

    # -- derived quantities used throughout the model (documented in docs/model.md) ----------
    @property
    def G(self) -> float:
        """Instantaneous shear modulus sum(G_n) [Pa]."""
        return float(sum(self.viscoelastic.G_n))

    @property
    def E(self) -> float:
        """Instantaneous Young's modulus 2 G (1 + nu) [Pa]."""
        return 2.0 * self.G * (1.0 + self.elastic.nu)

    @property
    def K_bulk(self) -> float:
        """Instantaneous bulk modulus E / (3 (1 - 2 nu)) [Pa]."""
        return self.E / (3.0 * (1.0 - 2.0 * self.elastic.nu))

    @property
    def c_B(self) -> float:
        """EOS bulk sound speed [m/s]: the file's value, or sqrt(K_bulk / rho0) if 'derived'."""
        value = self.eos.c_B
        if value == "derived":
            return math.sqrt(self.K_bulk / self.elastic.rho0)
        return float(value)

    @property
    def rho_s0(self) -> float:
        """Dense-matrix reference density rho0 / (1 - f0) [kg/m^3]."""
        return self.elastic.rho0 / (1.0 - self.plasticity.f0)

    def to_toml(self, header: str = "") -> str:
        """Serialise to the parameter-file format (round-trips through load_parameters)."""
        lines = [f"# {line}" if line else "#" for line in header.splitlines()]
        if lines:
            lines.append("")
        if self.meta:
            lines.append("[meta]")
            lines += [f"{k} = {_toml_value(v)}" for k, v in self.meta.items()]
            lines.append("")
        for section, entries in self._entries.items():
            lines.append(f"[{section}]")
            for key, e in entries.items():
                lines.append(f"{key} = {{ value = {_toml_value(e['value'])}, unit = "
                             f"{_toml_value(e['unit'])}, source = {_toml_value(e['source'])} }}")
            lines.append("")
        return "\n".join(lines)


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v))
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} to TOML")


def _split(dotted: str) -> tuple[str, str]:
    parts = dotted.split(".")
    if len(parts) != 2 or parts[0] not in SCHEMA or parts[1] not in SCHEMA[parts[0]]:
        raise InputError(f"unknown parameter '{dotted}': expected section.name, e.g. crack.mu_s "
                         f"(sections: {', '.join(SCHEMA)})")
    return parts[0], parts[1]


def _check_value(dotted: str, field: Field, value: Any) -> tuple[Any, str | None]:
    """Return (normalised value, error line or None)."""
    name = dotted.split(".")[1]
    if field.kind == "bool":
        if isinstance(value, bool):
            return value, None
        return value, f"{dotted} = {value!r}: must be true or false"
    if field.kind == "float_or_derived" and value == "derived":
        return value, None
    if field.kind == "vector":
        if not isinstance(value, (list, tuple)) or len(value) != field.size:
            return value, f"{dotted}: must be a list of {field.size} numbers [{field.unit}]"
        out = []
        for i, x in enumerate(value):
            if isinstance(x, bool) or not isinstance(x, (int, float)):
                return value, f"{dotted}[{i}] = {x!r}: must be a number [{field.unit}]"
            if not field.in_range(float(x)):
                return value, (f"{dotted}[{i}] = {x!r} is out of range: allowed "
                               f"{field.range_text(name)} [{field.unit}]")
            out.append(float(x))
        return out, None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        extra = " or \"derived\"" if field.kind == "float_or_derived" else ""
        return value, f"{dotted} = {value!r}: must be a number{extra} [{field.unit}]"
    if not field.in_range(float(value)):
        return value, (f"{dotted} = {value!r} is out of range: allowed "
                       f"{field.range_text(name)} [{field.unit}]")
    return float(value), None


def _validate(entries: Mapping[str, Mapping[str, Mapping[str, Any]]], origin: str) -> dict:
    errors: list[str] = []
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for section, fields in SCHEMA.items():
        if section not in entries:
            errors.append(f"{origin}: missing section [{section}]")
            continue
        if not isinstance(entries[section], Mapping):
            errors.append(f"{origin}: [{section}] must be a table of entries "
                          "{ value, unit, source }")
            continue
        out[section] = {}
        for key, field in fields.items():
            dotted = f"{section}.{key}"
            entry = entries[section].get(key)
            if entry is None:
                errors.append(f"{origin}: missing parameter {dotted} [{field.unit}]")
                continue
            if not isinstance(entry, Mapping) or "value" not in entry:
                errors.append(f"{origin}: {dotted} must be a table {{ value, unit, source }}")
                continue
            unit = entry.get("unit")
            if unit != field.unit:
                errors.append(f"{origin}: {dotted} has unit {unit!r}; the schema's unit is "
                              f"{field.unit!r} (values are SI and never converted)")
                continue
            source = str(entry.get("source", ""))
            if not source.startswith(SOURCE_TAGS):
                errors.append(f"{origin}: {dotted} needs a source starting with one of "
                              f"{', '.join(SOURCE_TAGS)}")
                continue
            value, err = _check_value(dotted, field, entry["value"])
            if err:
                errors.append(f"{origin}: {err}")
                continue
            out[section][key] = {"value": value, "unit": unit, "source": source}
        for key in entries[section]:
            if key not in fields:
                errors.append(f"{origin}: unknown parameter {section}.{key}")
    for section in entries:
        if section not in SCHEMA and section != "meta":
            errors.append(f"{origin}: unknown section [{section}]")
    if not errors:
        errors += _cross_checks(out, origin)
    if errors:
        raise InputError("\n".join(errors))
    return out


def _cross_checks(e: Mapping[str, Mapping[str, Mapping[str, Any]]], origin: str) -> list[str]:
    errors = []
    r_n = e["viscoelastic"]["r_n"]["value"]
    if r_n[0] != 0.0:
        errors.append(f"{origin}: viscoelastic.r_n[0] = {r_n[0]!r}: the first Maxwell element is "
                      "the equilibrium spring and must have r = 0 [1/s]")
    if e["crack"]["c_init"]["value"] >= e["crack"]["a_cr"]["value"]:
        errors.append(f"{origin}: crack.c_init must be below crack.a_cr [m]")
    return errors


def parse_override(text: str) -> tuple[str, Any]:
    """Parse ``section.name=value`` (value in TOML syntax: 0.4, 1e-3, true, [1, 2, 3, 4, 5])."""
    if "=" not in text:
        raise InputError(f"override '{text}': expected section.name=value, e.g. crack.mu_s=0.4")
    key, raw = (s.strip() for s in text.split("=", 1))
    _split(key)
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw  # a bare word such as 'derived'; the schema decides whether it is allowed
    if isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    return key, value


def read_toml_file(file: Path, what: str, hint: str = "") -> dict[str, Any]:
    """The tables of the TOML file ``file``; a missing or unreadable file is one InputError line,
    "{what} '{file}' does not exist{hint}" or "{what} '{file}' is not valid TOML: {reason}"."""
    if not file.is_file():
        raise InputError(f"{what} '{file}' does not exist{hint}")
    try:
        return tomllib.loads(file.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{what} '{file}' is not valid TOML: {exc}") from None


def load_parameters(path: str | Path | None = None,
                    overrides: Iterable[str] | Mapping[str, Any] = ()) -> Parameters:
    """Load and validate a parameter file, then apply overrides.

    Parameters
    ----------
    path : path-like, optional
        A TOML parameter file; the shipped ``data/pbx_hmx95.toml`` when omitted.
    overrides : iterable of "section.name=value" strings, or a mapping of dotted names to values
        Applied after loading and validated with the same schema.

    Raises
    ------
    InputError
        One line per bad field: the field, its value, the allowed range and the unit.
    """
    file = Path(path) if path is not None else DEFAULT_PARAMETER_FILE
    raw = read_toml_file(file, "parameter file")
    meta = raw.pop("meta", {})
    if not isinstance(meta, Mapping):
        raise InputError(f"{file.name}: [meta] must be a table (name, description)")
    params = Parameters(_validate(raw, origin=str(file.name)), meta, file)
    if isinstance(overrides, Mapping):
        pairs = dict(overrides)
    else:
        pairs = dict(parse_override(o) for o in overrides)
    return params.with_values(pairs) if pairs else params
