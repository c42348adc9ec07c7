"""The target calibration's search: a design of experiments over the levers, then a bounded
Nelder-Mead from the best design points, with staged evaluation (docs/calibration.md
section 5).

Every candidate set is a point u of the unit cube of the levers
(:class:`criteria.calibration.levers.LeverBox`).  Its targets are evaluated in two stages:

- **stage A**, the cheap and medium tiers (material-point tests and the search at the
  command's cells), for every candidate;
- **stage B**, the expensive tier (searches at more cells, velocity scans), only while the
  candidate's stage-A score is below the best complete score so far plus ``margin``.  Violations
  are >= 0, so the stage-A score is a lower bound of the complete score: with ``margin = 0`` a
  candidate left at stage A could not have beaten the best set (nothing is lost in finding the
  best set); a margin > 0 completes near-best candidates too, so that their complete scores are
  known.  The best set is always the best *complete* candidate.

Design phase: the starting parameter set (when it lies inside the box) and ``n_design``
points of a scrambled Sobol' sequence (or a Latin hypercube), seeded, all through stage A in one
batch; then stage B for the design candidates in order of their stage-A score until one's
score reaches the best complete score plus ``margin`` or ``full_budget`` candidates are
complete.  Optimiser phase: from each of the ``starts`` best design candidates, a bounded
Nelder-Mead (scipy, adaptive coefficients for many dimensions, initial simplex of edge ``step``
along each lever) of at most ``max_evals`` candidates, on the same staged objective (a candidate
left at stage A returns its stage-A score, a lower bound at or above the best score).

Every run is one task ``(lever values, experiment)`` on the shared executor
(:mod:`criteria.executor`): the experiments of a batch of candidates run in parallel, each once
per candidate (targets that read the same run share it), results in a fixed order.  Each
experiment is deterministic and a search is always a bisection, so the candidates, their order
and the outputs are the same on any number and kind of workers.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, TextIO

import numpy as np
from scipy.optimize import minimize
from scipy.stats import qmc

from criteria.calibration.levers import LeverBox
from criteria.calibration.quantities import CHEAP, EXPENSIVE, MEDIUM, Experiment
from criteria.calibration.targets import Assessment, TargetSet, score
from criteria.executor import Executor, Outcome
from pbxmat.errors import InputError
from pbxmat.parameters import Parameters
from pbxmat.progress import ProgressBar

DESIGNS = ("sobol", "lhs")
STAGE_A = (CHEAP, MEDIUM)
STAGE_B = (EXPENSIVE,)


@dataclass(frozen=True)
class SearchSettings:
    """How the search is run (module docstring).

    Attributes
    ----------
    design : str
        "sobol" (scrambled Sobol', ``n_design`` a power of two) or "lhs" (Latin hypercube).
    n_design : int
        Design points (the starting set comes on top when it lies inside the box).
    seed : int
        Seed of the design's scrambling.
    starts : int
        Local optimisations, from the best design candidates (0: design only).
    max_evals : int
        Candidates per local optimisation, at most.
    full_budget : int
        Design candidates taken through stage B, at most (>= 1).
    margin : float
        Stage B runs while the stage-A score is below the best complete score plus this.
    step : float
        Edge of the initial Nelder-Mead simplex in the unit cube (a share of each lever's
        range).
    """

    design: str = "sobol"
    n_design: int = 64
    seed: int = 1
    starts: int = 2
    max_evals: int = 100
    full_budget: int = 8
    margin: float = 0.0
    step: float = 0.1

    def check(self) -> None:
        """One InputError line for a value out of range."""
        if self.design not in DESIGNS:
            raise InputError(f"--design = {self.design!r}; allowed {', '.join(DESIGNS)}")
        n = self.n_design
        if self.design == "sobol" and not (n >= 2 and n & (n - 1) == 0):
            raise InputError(f"--n-design = {n}; allowed a power of two >= 2 for a Sobol' "
                             "design")
        if n < 1:
            raise InputError(f"--n-design = {n}; allowed >= 1")
        if self.starts < 0 or self.starts > n:
            raise InputError(f"--starts = {self.starts}; allowed 0 <= starts <= --n-design")
        if self.max_evals < 1:
            raise InputError(f"--max-evals = {self.max_evals}; allowed >= 1")
        if self.full_budget < 1:
            raise InputError(f"--full-budget = {self.full_budget}; allowed >= 1")
        if not (math.isfinite(self.margin) and self.margin >= 0.0):
            raise InputError(f"--margin = {self.margin!r}; allowed a number >= 0")
        if not 0.0 < self.step <= 0.5:
            raise InputError(f"--step = {self.step!r}; allowed 0 < step <= 0.5")

    def as_summary(self) -> dict[str, Any]:
        return dict(self.__dict__)


@dataclass
class Candidate:
    """One parameter set the search evaluated.

    Attributes
    ----------
    index : int
        Its number, in the order the search made them.
    phase : str
        "start" (the starting set), "design" or "optimiser N" (the N-th local optimisation).
    u : tuple of float
        Its point in the unit cube.
    values : dict
        The lever values [SI].
    assessments : dict
        Target name -> Assessment, for the targets evaluated so far.
    failures : list of str
        The solver messages of its runs that failed (each with the run's command).
    complete : bool
        Every target is evaluated (stage B done or not needed).
    """

    index: int
    phase: str
    u: tuple[float, ...]
    values: dict[str, float]
    assessments: dict[str, Assessment] = field(default_factory=dict)
    failures: list[str] = field(default_factory=list)
    complete: bool = False

    @property
    def score(self) -> float:
        """The weighted violations of the targets evaluated so far (a lower bound of the
        complete score until ``complete``)."""
        return score(self.assessments.values())


@dataclass(frozen=True)
class ExperimentTask:
    """One run for the workers: the base parameter set with a candidate's lever values, one
    experiment (picklable)."""

    params: Parameters
    names: tuple[str, ...]

    def __call__(self, item: tuple[tuple[float, ...], Experiment]) -> Any:
        values, experiment = item
        return experiment(self.params.with_values(dict(zip(self.names, values, strict=True))))


@dataclass(frozen=True)
class LocalRun:
    """One Nelder-Mead run: its start candidate, candidates made, scipy's message, and the
    best complete score when it ended."""

    start: int
    evaluations: int
    message: str
    best_score: float


@dataclass(frozen=True)
class CalibrationResult:
    """Outcome of :func:`calibrate_to_targets`.

    Attributes
    ----------
    targets : TargetSet
    box : LeverBox
    params : Parameters
        The starting parameter set (the values of the parameters not moved).
    settings : SearchSettings
    candidates : tuple of Candidate
        In the order made.
    best : Candidate
        The complete candidate of the lowest score (the first of equals).
    local_runs : tuple of LocalRun
    runs : int
        Experiments run (each once per candidate).
    wall_time_s : float
        Wall-clock time [s] (the one output that differs between identical runs).
    """

    targets: TargetSet
    box: LeverBox
    params: Parameters
    settings: SearchSettings
    candidates: tuple[Candidate, ...]
    best: Candidate
    local_runs: tuple[LocalRun, ...]
    runs: int
    wall_time_s: float

    @property
    def failed_runs(self) -> int:
        return sum(len(c.failures) for c in self.candidates)


def design_points(settings: SearchSettings, dimension: int) -> np.ndarray:
    """The design's points in the unit cube, (n_design, dimension), seeded."""
    if settings.design == "sobol":
        sampler = qmc.Sobol(dimension, scramble=True, seed=settings.seed)
        return sampler.random_base2(int(round(math.log2(settings.n_design))))
    return qmc.LatinHypercube(dimension, seed=settings.seed).random(settings.n_design)


def initial_simplex(u0: Sequence[float], step: float) -> np.ndarray:
    """u0 and, for each lever, u0 moved by ``step`` along it (backwards where forwards would
    leave the cube): (k + 1, k)."""
    u0 = np.asarray(u0, float)
    points = [u0]
    for i in range(u0.size):
        p = u0.copy()
        p[i] = u0[i] + step if u0[i] + step <= 1.0 else u0[i] - step
        points.append(p)
    return np.array(points)


class _Search:
    """The state of one calibration (module docstring); :func:`calibrate_to_targets` runs it."""

    def __init__(self, targets: TargetSet, box: LeverBox, params: Parameters,
                 executor: Executor, settings: SearchSettings, stream: TextIO | None) -> None:
        self.targets, self.box, self.params = targets, box, params
        self.executor, self.settings = executor, settings
        self.task = ExperimentTask(params, box.names)
        self.candidates: list[Candidate] = []
        self.records: list[dict[Experiment, Outcome]] = []
        self.memo: dict[tuple[float, ...], Candidate] = {}
        self.best: Candidate | None = None
        self.runs = 0
        self.counted: set[int] = set()
        planned = settings.n_design + 1 + settings.starts * settings.max_evals
        self.bar = ProgressBar("calibrate", planned, stream, unit="candidates")

    # -- evaluation --------------------------------------------------------------------------

    def new_candidates(self, points: Sequence[Sequence[float]], phase: str) -> list[Candidate]:
        """Candidates at the cube points, their parameter sets validated before any run."""
        made = []
        for u in points:
            u = tuple(float(x) for x in u)
            values = self.box.values(u)
            try:
                self.params.with_values(values)
            except InputError as exc:
                why = str(exc).splitlines()[0].removeprefix("override: ")
                raise InputError(f"{self.box.origin}: a candidate set is invalid: {why}") from None
            c = Candidate(len(self.candidates), phase, u, values)
            self.candidates.append(c)
            self.records.append({})
            self.memo.setdefault(u, c)
            made.append(c)
        return made

    def evaluate(self, candidates: Sequence[Candidate], tiers: Sequence[str]) -> None:
        """Run the experiments of ``tiers`` not yet run for each candidate (one batch on the
        executor), then assess their targets."""
        wanted = self.targets.experiments(tiers)
        jobs = [(c, e) for c in candidates for e in wanted if e not in self.records[c.index]]
        last = {c.index: k for k, (c, _) in enumerate(jobs)}
        items = [(tuple(c.values[n] for n in self.box.names), e) for c, e in jobs]
        if jobs:
            self.bar.show(f"running {len(jobs)} model runs of {len(last)} candidate(s)")
        for k, ((c, e), outcome) in enumerate(zip(jobs, self.executor.outcomes(self.task, items),
                                                  strict=True)):
            self.records[c.index][e] = outcome
            self.runs += 1
            if not outcome.ok:
                c.failures.append(f"{e.describe()}: {outcome.error}")
            if last[c.index] == k:
                self._assess(c, tiers)
        for c in candidates:
            if c.index not in last:  # nothing left to run
                self._assess(c, tiers)

    def _assess(self, c: Candidate, tiers: Sequence[str]) -> None:
        for t in self.targets.of_tiers(tiers):
            c.assessments[t.name] = t.assess(self.records[c.index])
        c.complete = len(c.assessments) == len(self.targets.targets)
        if c.complete and (self.best is None or c.score < self.best.score):
            self.best = c
        done = "complete" if c.complete else "stage A"
        best = "-" if self.best is None else f"{self.best.score:.4g}"
        first = c.index not in self.counted  # the bar counts candidates, not stages
        self.counted.add(c.index)
        self.bar.advance(f"#{c.index} {c.phase}: score {c.score:.4g} ({done}), best {best}",
                         n=1 if first else 0)

    def promising(self, c: Candidate) -> bool:
        """Whether stage B may still make ``c`` the best set (module docstring)."""
        return self.best is None or c.score < self.best.score + self.settings.margin

    def complete_if_promising(self, c: Candidate) -> None:
        """Stage B for ``c`` when it is not complete and still promising."""
        if not c.complete and self.promising(c):
            self.evaluate([c], STAGE_A + STAGE_B)

    # -- phases ------------------------------------------------------------------------------

    def design(self) -> list[Candidate]:
        """The design phase; returns its candidates (the starting set first when inside)."""
        start = self.box.position({n: float(self.params.get(n)) for n in self.box.names})
        points = list(design_points(self.settings, self.box.dimension))
        made = []
        if np.all((start >= 0.0) & (start <= 1.0)):
            made += self.new_candidates([start], "start")
        made += self.new_candidates(points, "design")
        self.evaluate(made, STAGE_A)
        full = sum(c.complete for c in made)
        for c in sorted(made, key=lambda c: (c.score, c.index)):
            if c.complete:
                continue
            if full >= self.settings.full_budget or not self.promising(c):
                break
            self.evaluate([c], STAGE_A + STAGE_B)
            full += 1
        return made

    def objective(self, phase: str) -> Callable[[np.ndarray], float]:
        """The staged score as a function of the cube point, for scipy (a point met before
        is not run again)."""
        def f(z: np.ndarray) -> float:
            u = tuple(float(x) for x in np.clip(z, 0.0, 1.0))
            c = self.memo.get(u)
            if c is None:
                c = self.new_candidates([u], phase)[0]
                self.evaluate([c], STAGE_A)
            self.complete_if_promising(c)
            return c.score
        return f

    def local(self, start: Candidate, number: int) -> LocalRun:
        """One bounded Nelder-Mead from ``start`` (module docstring)."""
        before = len(self.candidates)
        k = self.box.dimension
        res = minimize(self.objective(f"optimiser {number}"), np.array(start.u),
                       method="Nelder-Mead", bounds=[(0.0, 1.0)] * k,
                       options={"maxfev": self.settings.max_evals, "adaptive": True,
                                "initial_simplex": initial_simplex(start.u, self.settings.step),
                                "xatol": 1e-3, "fatol": 1e-3})
        return LocalRun(start.index, len(self.candidates) - before, str(res.message),
                        self.best.score)


def calibrate_to_targets(targets: TargetSet, box: LeverBox, params: Parameters,
                         executor: Executor, settings: SearchSettings | None = None, *,
                         stream: TextIO | None = None) -> CalibrationResult:
    """Calibrate the levers to the targets (module docstring).

    Parameters
    ----------
    targets : TargetSet
        From :func:`criteria.calibration.targets.load_targets`.
    box : LeverBox
        From :func:`criteria.calibration.levers.check_levers` against ``params``.
    params : Parameters
        The starting parameter set: the values of every parameter the levers do not move.
    executor : Executor
        Where the runs are made (:func:`criteria.executor.open_executor`).
    settings : SearchSettings, optional
        The design and optimiser settings (defaults: :class:`SearchSettings`).
    stream : text stream, optional
        Where the progress goes (none when None).

    Returns
    -------
    CalibrationResult
    """
    settings = settings or SearchSettings()
    settings.check()
    begin = time.perf_counter()
    search = _Search(targets, box, params, executor, settings, stream)
    local_runs = []
    try:
        design = search.design()
        ranked = sorted(design, key=lambda c: (not c.complete, c.score, c.index))
        for number, start in enumerate(ranked[:settings.starts], start=1):
            local_runs.append(search.local(start, number))
        search.bar.total = search.bar.done
    finally:
        search.bar.close()
    assert search.best is not None  # the design completes at least one candidate
    return CalibrationResult(targets, box, params, settings, tuple(search.candidates),
                             search.best, tuple(local_runs), search.runs,
                             time.perf_counter() - begin)
