"""Loading paths for the material-point driver: per component, strain or stress imposed.

A path is a table of times against components.  Each of the six components ``xx yy zz yz xz
xy`` is either strain-imposed or stress-imposed; a component left out is traction-free
(stress-imposed at zero), as in MTest.  A third kind, ``traction``, imposes a stress carried in
proportion to the point's intact share: sigma = (1 - d_cr) g(t), with d_cr the crack damage of
docs/model.md section 2.  The drop-weight off-axis points use it for the friction shear, which a
boundary
layer cracked through cannot transmit (docs/dropweight.md, "Shear at the off-axis points").

Between the given times the imposed values are interpolated linearly (the driver then stops
its integrator at every node, where the rate jumps) or, with ``smooth=True``, by monotone cubic
(PCHIP) interpolation for histories sampled from a smooth signal (the drop-weight points).

Ready-made tests (compression and strains given as positive magnitudes; the model's sign
convention is tension positive, so compression comes out negative):

- ``uniaxial-stress``: eps_zz imposed at -rate, lateral faces free
- ``uniaxial-tension``: eps_zz imposed at +rate, lateral faces free (the direct tension test:
  its peak stress_zz is the tensile strength)
- ``uniaxial-strain``: eps_zz imposed at -rate, lateral strains zero (confined)
- ``shear``: simple shear, engineering shear strain gamma_xz = 2 eps_xz at +rate, the other
  strains zero
- ``hydrostatic``: eps_xx = eps_yy = eps_zz, volumetric strain at -rate
- ``triaxial``: confined (triaxial) compression: the lateral stresses sigma_xx = sigma_yy are
  brought to -P (the ``confinement`` P [Pa]) while eps_zz follows the elastic hydrostatic strain
  -P / (3 K) at the test's rate (K the instantaneous bulk modulus: the state is hydrostatic up to
  the EOS's nonlinearity), then held at -P while eps_zz goes on at -rate for ``strain`` more
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd
from numba import njit
from scipy.interpolate import PchipInterpolator

from pbxmat.errors import InputError
from pbxmat.material.tensors import COMPONENTS

TESTS = ("uniaxial-stress", "uniaxial-tension", "uniaxial-strain", "shear", "hydrostatic",
         "triaxial")
#: the largest confinement of the triaxial test [Pa]
MAX_CONFINEMENT = 5e9
KINDS = ("strain", "stress", "traction")
#: strain rates of the ready-made tests [1/s]: from a slow testing machine (below it the
#: Maxwell elements are long relaxed and a run only lasts longer: 1e-4 1/s takes about 9 s,
#: 1e-6 1/s 46 s) to beyond the plate-impact regime the small-strain model can stand for
RATE_RANGE = (1e-4, 1e8)
#: a CSV path's limits: its duration [s] (that of the slowest ready-made test, strain 1 at
#: 1e-4 1/s), the magnitude of an imposed strain [-] (small strain) and of an imposed stress
#: [Pa] (a quarter of the detonation pressure of HMX, about 39 GPa)
MAX_PATH_DURATION = 1e4
MAX_PATH_STRAIN = 1.0
MAX_PATH_STRESS = 1e10


@dataclass
class LoadingPath:
    """Imposed history of the six components.

    Attributes
    ----------
    time : (N,) strictly increasing times [s], N >= 2
    controls : component -> (kind, values): kind "strain" [-], "stress" [Pa] or "traction" [Pa]
        (stress scaled by the point's 1 - d_cr), values (N,)
    smooth : interpolate with PCHIP instead of linearly
    """

    time: np.ndarray
    controls: dict[str, tuple[str, np.ndarray]] = field(default_factory=dict)
    smooth: bool = False

    def __post_init__(self) -> None:
        self.time = np.asarray(self.time, dtype=float)
        if self.time.ndim != 1 or self.time.size < 2:
            raise InputError("loading path: time needs at least two values [s]")
        if not np.all(np.isfinite(self.time)) or np.any(np.diff(self.time) <= 0.0):
            raise InputError("loading path: time must be finite and strictly increasing [s]")
        clean = {}
        for comp, (kind, values) in self.controls.items():
            if comp not in COMPONENTS:
                raise InputError(f"loading path: unknown component '{comp}' "
                                 f"(allowed: {', '.join(COMPONENTS)})")
            if kind not in KINDS:
                raise InputError(f"loading path: component {comp} has kind '{kind}' "
                                 f"(allowed: {', '.join(KINDS)})")
            v = np.asarray(values, dtype=float)
            if v.shape != self.time.shape or not np.all(np.isfinite(v)):
                raise InputError(f"loading path: {kind}_{comp} needs {self.time.size} finite "
                                 "values")
            clean[comp] = (kind, v)
        self.controls = clean
        #: the controlled components' indices and, per interval of ``time``, the polynomial
        #: coefficients of their values (highest power first, (order + 1, N - 1, m)): PCHIP
        #: cubics when smooth, else the linear interpolant
        self._rows = np.array([COMPONENTS.index(c) for c in clean], dtype=int)
        values = np.stack([v for _, v in clean.values()], axis=1) if clean \
            else np.zeros((self.time.size, 0))
        if self.smooth:
            self._coef = PchipInterpolator(self.time, values, axis=0).c
        else:
            slope = np.diff(values, axis=0) / np.diff(self.time)[:, None]
            self._coef = np.stack([slope, values[:-1]])

    @property
    def duration(self) -> float:
        return float(self.time[-1] - self.time[0])

    def coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """Control coefficients (a, b) of pbxmat.point.control: strain rows a=0, b=1; stress rows
        a=1, b=0."""
        a = np.ones(6)
        b = np.zeros(6)
        for comp, (kind, _) in self.controls.items():
            if kind == "strain":
                k = COMPONENTS.index(comp)
                a[k], b[k] = 0.0, 1.0
        return a, b

    def strain_rate_scale(self) -> float:
        """The largest |rate| of the strain-imposed components at the path's knots [1/s] (0
        without one): the loading's strain-rate scale."""
        rows = [k for k, (kind, _) in enumerate(self.controls.values()) if kind == "strain"]
        return float(np.abs(self._coef[-2][:, rows]).max()) if rows else 0.0

    def traction_rows(self) -> np.ndarray:
        """(6,) bool: the components imposed as ``traction`` (scaled by 1 - d_cr)."""
        rows = np.zeros(6, dtype=bool)
        for comp, (kind, _) in self.controls.items():
            rows[COMPONENTS.index(comp)] = kind == "traction"
        return rows

    def target(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Imposed values g(t) and rates g_dot(t), (6,) each (zeros for free components)."""
        g, g_dot = PathBatch([self]).target(t)
        return g[0], g_dot[0]

    def breakpoints(self) -> np.ndarray:
        """Times where the imposed rate may jump (the nodes of a linear path)."""
        return np.empty(0) if self.smooth else self.time[1:-1]

    @classmethod
    def from_csv(cls, path: str | Path) -> LoadingPath:
        """Read a path from CSV: ``time [s]`` and, per component, ``strain_ij [-]`` or
        ``stress_ij [Pa]`` (not both); components not given are traction-free."""
        file = Path(path)
        if not file.is_file():
            raise InputError(f"loading path file '{file}' does not exist")
        try:
            table = pd.read_csv(file)
        except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
            raise InputError(f"loading path file '{file}' is not a readable CSV: "
                             f"{str(exc).splitlines()[0]}") from None
        for col in table.columns:  # pandas renames a repeated column NAME to NAME.1
            name, dot, count = str(col).rpartition(".")
            if dot and count.isdigit() and name in table.columns:
                raise InputError(f"{file.name}: column '{name}' appears twice")
        if "time [s]" not in table.columns:
            raise InputError(f"{file.name}: missing column 'time [s]'")
        allowed = {f"strain_{c} [-]" for c in COMPONENTS} | {f"stress_{c} [Pa]" for c in COMPONENTS}
        unknown = [c for c in table.columns if c != "time [s]" and c not in allowed]
        if unknown:
            raise InputError(f"{file.name}: unknown column '{unknown[0]}' (allowed: 'time [s]', "
                             "'strain_ij [-]' or 'stress_ij [Pa]' for ij in xx yy zz yz xz xy)")
        controls = {}
        for comp in COMPONENTS:
            has_e, has_s = f"strain_{comp} [-]" in table, f"stress_{comp} [Pa]" in table
            if has_e and has_s:
                raise InputError(f"{file.name}: component {comp} is given as both strain and "
                                 "stress; impose one of them")
            if has_e or has_s:
                col = f"strain_{comp} [-]" if has_e else f"stress_{comp} [Pa]"
                values = pd.to_numeric(table[col], errors="coerce").to_numpy()
                if not np.all(np.isfinite(values)):
                    raise InputError(f"{file.name}: column '{col}' has a missing or non-numeric "
                                     "value")
                controls[comp] = ("strain" if has_e else "stress", values)
        time = pd.to_numeric(table["time [s]"], errors="coerce").to_numpy()
        if not np.all(np.isfinite(time)):
            raise InputError(f"{file.name}: column 'time [s]' has a missing or non-numeric value")
        if time.size and time[-1] - time[0] > MAX_PATH_DURATION:
            raise InputError(f"{file.name}: the path lasts {time[-1] - time[0]:g} s; allowed at "
                             f"most {MAX_PATH_DURATION:g} s")
        for comp, (kind, values) in controls.items():
            limit, unit = ((MAX_PATH_STRAIN, "-") if kind == "strain" else (MAX_PATH_STRESS, "Pa"))
            worst = float(np.abs(values).max()) if values.size else 0.0
            if worst > limit or (kind == "strain" and worst == limit):
                rel = "<" if kind == "strain" else "<="
                raise InputError(f"{file.name}: {kind}_{comp} reaches {worst:g} {unit}; allowed "
                                 f"|{kind}_{comp}| {rel} {limit:g} [{unit}]")
        if not controls:
            raise InputError(f"{file.name}: no component is imposed (give at least one "
                             "'strain_ij [-]' or 'stress_ij [Pa]' column)")
        try:
            return cls(time, controls)
        except InputError as exc:
            raise InputError(f"{file.name}: {exc}") from None


class PathArrays(NamedTuple):
    """A batch of paths as the compiled kernels read it, in G groups of paths on one time grid.

    knots (G, K) the grids' times [s] (group k's first counts[k], the rest padding); counts (G,);
    coef (G, P, K - 1, M, 6) per group, interval and member the polynomial coefficients of the
    six components, highest power first (zero for a free component, and leading zeros for a
    group of lower order than P, which leave Horner's scheme exact); members (G, M) the row of
    each member in the batch (-1: padding)."""

    knots: np.ndarray
    counts: np.ndarray
    coef: np.ndarray
    members: np.ndarray


@njit(cache=True)
def _interval(knots: np.ndarray, n: int, t: float, left: bool) -> int:
    """Index of the interval of knots[:n] holding t (the end intervals extended); at a knot the
    interval to its right, or with ``left`` the one to its left (bisection)."""
    lo, hi = 0, n
    while lo < hi:
        mid = (lo + hi) // 2
        if knots[mid] < t or (not left and knots[mid] == t):
            lo = mid + 1
        else:
            hi = mid
    return min(max(lo - 1, 0), n - 2)


@njit(cache=True)
def imposed_values(t: float, left: bool, paths: PathArrays, g: np.ndarray,
                   g_dot: np.ndarray) -> None:
    """Imposed values g (n, 6) and rates g_dot (n, 6) of a batch of paths at time t [s]: the
    interval polynomials and their derivatives by Horner's scheme (``left``: at a knot, the
    interval to its left)."""
    P = paths.coef.shape[1]
    for k in range(paths.counts.size):
        i = _interval(paths.knots[k], paths.counts[k], t, left)
        h = t - paths.knots[k, i]
        for j in range(paths.members.shape[1]):
            row = paths.members[k, j]
            if row < 0:
                continue
            for c in range(6):
                value = paths.coef[k, 0, i, j, c]
                rate = 0.0
                for q in range(1, P):
                    rate = rate * h + value
                    value = value * h + paths.coef[k, q, i, j, c]
                g[row, c] = value
                g_dot[row, c] = rate


class PathBatch:
    """Several loading paths evaluated together: ``target(t)`` gives (n, 6) arrays.

    Paths on the same times with the same interpolant form a group that shares the interval
    search (the drop-weight points: seven paths on one grid, one group); each distinct grid is
    another group.  ``arrays`` is the batch as the compiled kernels read it
    (:class:`PathArrays`, :func:`imposed_values`).
    """

    def __init__(self, paths: list[LoadingPath]) -> None:
        self.n = len(paths)
        keys: dict[tuple[bytes, int], list[int]] = {}
        for i, path in enumerate(paths):
            keys.setdefault((path.time.tobytes(), path._coef.shape[0]), []).append(i)
        groups = list(keys.values())
        #: number of groups
        self.groups = len(groups)
        K = max(paths[m[0]].time.size for m in groups)
        P = max(paths[m[0]]._coef.shape[0] for m in groups)
        M = max(len(m) for m in groups)
        knots = np.zeros((len(groups), K))
        counts = np.zeros(len(groups), dtype=np.int64)
        coef = np.zeros((len(groups), P, K - 1, M, 6))
        members = np.full((len(groups), M), -1, dtype=np.int64)
        for k, group in enumerate(groups):
            first = paths[group[0]]
            n_k, p_k = first.time.size, first._coef.shape[0]
            knots[k, :n_k] = first.time
            counts[k] = n_k
            members[k, :len(group)] = group
            for j, i in enumerate(group):
                block = coef[k, P - p_k:, :n_k - 1, j]  # a view: (p_k, n_k - 1, 6)
                block[:, :, paths[i]._rows] = paths[i]._coef
        self.arrays = PathArrays(knots, counts, coef, members)

    def target(self, t: float, stop: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Imposed values g(t) and rates g_dot(t) of every path, (n, 6) each.

        ``stop`` [s] is the end of the span being integrated: at t >= stop a knot's rate is the
        one of the interval left of it (a step that ends on a node of a linear path belongs to
        the interval before the node; elsewhere, and for PCHIP paths, both sides agree).
        """
        g = np.empty((self.n, 6))
        g_dot = np.empty((self.n, 6))
        imposed_values(t, stop is not None and t >= stop, self.arrays, g, g_dot)
        return g, g_dot


def ready_made(test: str, rate: float, strain: float, confinement: float = 0.0,
               bulk_modulus: float | None = None) -> LoadingPath:
    """One of the ready-made constant-rate tests (see the module docstring).

    Parameters
    ----------
    test : one of TESTS
    rate : strain rate magnitude [1/s], within RATE_RANGE
    strain : final strain magnitude [-], 0 < strain < 1 (triaxial: beyond the confinement)
    confinement : triaxial only: the lateral pressure P [Pa], 0 <= P <= MAX_CONFINEMENT
    bulk_modulus : triaxial only: the bulk modulus K [Pa] of the confinement stage's axial
        strain -P / (3 K) (``Parameters.K_bulk``)
    """
    if test not in TESTS:
        raise InputError(f"unknown test '{test}' (allowed: {', '.join(TESTS)})")
    lo, hi = RATE_RANGE
    if not (np.isfinite(rate) and lo <= rate <= hi):
        raise InputError(f"rate = {rate!r} is out of range: allowed {lo:g} <= rate <= {hi:g} "
                         "[1/s]")
    if not (np.isfinite(strain) and 0.0 < strain < 1.0):
        raise InputError(f"strain = {strain!r} is out of range: allowed 0 < strain < 1 [-]")
    if test == "triaxial":
        return _triaxial(rate, strain, confinement, bulk_modulus)
    if confinement != 0.0:
        raise InputError(f"confinement = {confinement!r} Pa: only the triaxial test has one")
    t = np.array([0.0, strain / rate])
    ramp = np.array([0.0, -strain])
    zero = np.zeros(2)
    if test == "uniaxial-stress":
        controls = {"zz": ("strain", ramp)}
    elif test == "uniaxial-tension":
        controls = {"zz": ("strain", -ramp)}
    elif test == "uniaxial-strain":
        controls = {"zz": ("strain", ramp), "xx": ("strain", zero), "yy": ("strain", zero)}
    elif test == "shear":
        controls = {c: ("strain", zero) for c in ("xx", "yy", "zz")}
        controls["xz"] = ("strain", -0.5 * ramp)
    else:
        controls = {c: ("strain", ramp / 3.0) for c in ("xx", "yy", "zz")}
        controls.update({c: ("strain", zero) for c in ("yz", "xz", "xy")})
    return LoadingPath(t, controls)


def _triaxial(rate: float, strain: float, confinement: float,
              bulk_modulus: float | None) -> LoadingPath:
    """The triaxial test of the module docstring (a linear path with a node at the end of the
    confinement stage)."""
    if not (np.isfinite(confinement) and 0.0 <= confinement <= MAX_CONFINEMENT):
        raise InputError(f"confinement = {confinement!r} Pa is out of range: allowed 0 <= "
                         f"confinement <= {MAX_CONFINEMENT:g} [Pa]")
    if bulk_modulus is None or not (np.isfinite(bulk_modulus) and bulk_modulus > 0.0):
        raise InputError(f"bulk_modulus = {bulk_modulus!r} Pa: the triaxial test needs K > 0")
    squeeze = confinement / (3.0 * bulk_modulus)
    if squeeze >= 0.5:
        raise InputError(f"confinement = {confinement:g} Pa squeezes the point by "
                         f"{squeeze:.3g} before the test: allowed below 0.5")
    times = [0.0] + ([squeeze / rate] if squeeze > 0.0 else []) + [(squeeze + strain) / rate]
    axial = [0.0] + ([-squeeze] if squeeze > 0.0 else []) + [-(squeeze + strain)]
    lateral = [0.0] + ([-confinement] if squeeze > 0.0 else []) + [-confinement]
    controls = {"zz": ("strain", np.array(axial)), "xx": ("stress", np.array(lateral)),
                "yy": ("stress", np.array(lateral))}
    return LoadingPath(np.array(times), controls)
