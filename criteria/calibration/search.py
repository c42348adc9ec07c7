"""The target calibration's search: a design of experiments over the levers, then a bounded
Nelder-Mead from the best design points, with staged evaluation (docs/calibration.md
section 5).

Every candidate set is a point u of the unit cube of the levers
(:class:`criteria.calibration.levers.LeverBox`).  Its targets are evaluated in two stages:

- **stage A**, the cheap and medium tiers (material-point tests and the search at the
  command's cells), for every candidate;
- **stage B**, the expensive tier (searches at more cells, velocity scans), only for a
  candidate that may still win and is near the best: its stage-A score is below the best
  complete score so far, and within ``margin`` of the best stage-A score so far.  Violations are
  >= 0, so a stage-A score is a lower bound of the complete score: the first condition never
  leaves out a candidate that could have beaten the best set; the second is the heuristic that
  saves most of the cost (a candidate whose cheap and medium targets are much worse than the
  best's is assumed not to make up for it on the expensive ones).  ``margin = inf`` keeps only
  the exact first condition.  The best set is always the best *complete* candidate.

Design phase: the starting parameter set (when it lies inside the box) and ``n_design``
points of a scrambled Sobol' sequence (or a Latin hypercube), seeded, all through stage A in one
batch; then stage B for the design candidates in order of their stage-A score until one fails
the two conditions or ``full_budget`` candidates are complete.  Optimiser phase: from each of
the ``starts`` best design candidates, a bounded Nelder-Mead (scipy, adaptive coefficients for
many dimensions, initial simplex of edge ``step`` along each lever) of at most ``max_evals``
candidates, on the same staged objective; a candidate left at stage A gives it the larger of
its stage-A score and the best complete score (the assumption stage B was skipped on: it is no
better than the best set).  Each local run takes the design's best set and best stage-A score as
its first references for stage B and after that only its own candidates, so that the runs are
independent of each other: on a pool or a Dask cluster they go side by side (their runs share
the workers), in this process one after the other, with the same candidates.

Every run is one task ``(lever values, experiment)`` on the shared executor
(:mod:`criteria.executor`): the experiments of a batch of candidates run in parallel, each once
per candidate (targets that read the same run share it), results in a fixed order.  Each
experiment is deterministic and a search is always a bisection, so the candidates, their order
(the design's, then each local run's) and the outputs are the same on any number and kind of
workers.
"""

from __future__ import annotations

import functools
import math
import threading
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
        Stage B runs for a candidate whose stage-A score is within this of the best stage-A
        score (and below the best complete score); inf: the second condition only.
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
    margin: float = 1.0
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
        if not self.margin >= 0.0:  # inf allowed, nan not
            raise InputError(f"--margin = {self.margin!r}; allowed a number >= 0 (inf: no "
                             "limit)")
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
        Its number: the design's candidates in their order, then each local run's (during a
        run, its number within its phase).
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
    stage_a : float or None
        The score of its cheap and medium targets (None before they are evaluated).
    """

    index: int
    phase: str
    u: tuple[float, ...]
    values: dict[str, float]
    assessments: dict[str, Assessment] = field(default_factory=dict)
    failures: list[str] = field(default_factory=list)
    complete: bool = False
    stage_a: float | None = None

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


@dataclass
class _Phase:
    """The candidates of one phase (the design, or one local optimisation), the points it met
    and its references for stage B: the best complete candidate and the best stage-A score it
    knows (a local optimisation starts from the design's and sees only its own after that, so
    that what it does never depends on another phase running beside it)."""

    name: str
    candidates: list[Candidate] = field(default_factory=list)
    memo: dict[tuple[float, ...], Candidate] = field(default_factory=dict)
    best: Candidate | None = None
    best_a: float = math.inf


class _Search:
    """The state of one calibration (module docstring); :func:`calibrate_to_targets` runs it."""

    def __init__(self, targets: TargetSet, box: LeverBox, params: Parameters,
                 executor: Executor, settings: SearchSettings, stream: TextIO | None) -> None:
        self.targets, self.box, self.params = targets, box, params
        self.executor, self.settings = executor, settings
        self.task = ExperimentTask(params, box.names)
        self.records: dict[int, dict[Experiment, Outcome]] = {}  # by id of the candidate
        planned = settings.n_design + 1 + settings.starts * settings.max_evals
        self.bar = ProgressBar("calibrate", planned, stream, unit="candidates")
        self.lock = threading.Lock()  # the progress bar, when local runs go side by side

    # -- evaluation --------------------------------------------------------------------------

    def new_candidates(self, phase: _Phase, points: Sequence[Sequence[float]],
                       ) -> list[Candidate]:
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
            c = Candidate(len(phase.candidates), phase.name, u, values)
            phase.candidates.append(c)
            phase.memo.setdefault(u, c)
            self.records[id(c)] = {}
            made.append(c)
        return made

    def evaluate(self, phase: _Phase, candidates: Sequence[Candidate],
                 tiers: Sequence[str]) -> None:
        """Run the experiments of ``tiers`` not yet run for each candidate (one batch on the
        executor), then assess their targets."""
        wanted = self.targets.experiments(tiers)
        jobs = [(c, e) for c in candidates for e in wanted if e not in self.records[id(c)]]
        last = {id(c): k for k, (c, _) in enumerate(jobs)}
        items = [(tuple(c.values[n] for n in self.box.names), e) for c, e in jobs]
        if jobs:
            with self.lock:
                self.bar.show(f"{phase.name}: {len(jobs)} model runs of {len(last)} "
                              "candidate(s)")
        for k, ((c, e), outcome) in enumerate(zip(jobs, self.executor.outcomes(self.task, items),
                                                  strict=True)):
            self.records[id(c)][e] = outcome
            if not outcome.ok:
                c.failures.append(f"{e.describe()}: {outcome.error}")
            if last[id(c)] == k:
                self._assess(phase, c, tiers)
        for c in candidates:
            if id(c) not in last:  # nothing left to run
                self._assess(phase, c, tiers)

    def _assess(self, phase: _Phase, c: Candidate, tiers: Sequence[str]) -> None:
        first = not c.assessments  # the bar counts candidates, not stages
        for t in self.targets.of_tiers(tiers):
            c.assessments[t.name] = t.assess(self.records[id(c)])
        c.complete = len(c.assessments) == len(self.targets.targets)
        if c.stage_a is None:
            c.stage_a = c.score
            phase.best_a = min(phase.best_a, c.stage_a)
        if c.complete and (phase.best is None or c.score < phase.best.score):
            phase.best = c
        done = "complete" if c.complete else "stage A"
        best = "-" if phase.best is None else f"{phase.best.score:.4g}"
        with self.lock:
            self.bar.advance(f"{c.phase} #{c.index}: score {c.score:.4g} ({done}), best {best}",
                             n=1 if first else 0)

    def promising(self, phase: _Phase, c: Candidate) -> bool:
        """Whether ``c`` may still beat the phase's best set and is near its best stage-A score
        (module docstring)."""
        can_win = phase.best is None or c.stage_a < phase.best.score
        return can_win and c.stage_a <= phase.best_a + self.settings.margin

    def complete_if_promising(self, phase: _Phase, c: Candidate) -> None:
        """Stage B for ``c`` when it is not complete and still promising."""
        if not c.complete and self.promising(phase, c):
            self.evaluate(phase, [c], STAGE_A + STAGE_B)

    # -- phases ------------------------------------------------------------------------------

    def design(self) -> _Phase:
        """The design phase (the starting set first when it lies inside the box)."""
        phase = _Phase("design")
        start = self.box.position({n: float(self.params.get(n)) for n in self.box.names})
        if np.all((start >= 0.0) & (start <= 1.0)):
            self.new_candidates(phase, [start])[0].phase = "start"
        self.new_candidates(phase, design_points(self.settings, self.box.dimension))
        made = phase.candidates
        self.evaluate(phase, made, STAGE_A)
        full = sum(c.complete for c in made)
        for c in sorted(made, key=lambda c: (c.score, c.index)):
            if c.complete:
                continue
            if full >= self.settings.full_budget or not self.promising(phase, c):
                break
            self.evaluate(phase, [c], STAGE_A + STAGE_B)
            full += 1
        return phase

    def local(self, start: Candidate, number: int, best: Candidate,
              best_a: float) -> tuple[_Phase, LocalRun]:
        """One bounded Nelder-Mead from ``start`` (module docstring), its references for stage B
        the design's best set ``best`` and best stage-A score ``best_a`` at first."""
        phase = _Phase(f"optimiser {number}", best=best, best_a=best_a)
        phase.memo[start.u] = start  # a design candidate, evaluated there

        def f(z: np.ndarray) -> float:
            u = tuple(float(x) for x in np.clip(z, 0.0, 1.0))
            c = phase.memo.get(u)
            if c is None:
                c = self.new_candidates(phase, [u])[0]
                self.evaluate(phase, [c], STAGE_A)
            self.complete_if_promising(phase, c)
            if c.complete:
                return c.score
            # left at stage A: assumed no better than the best set (module docstring)
            return max(c.score, phase.best.score)

        k = self.box.dimension
        res = minimize(f, np.array(start.u), method="Nelder-Mead", bounds=[(0.0, 1.0)] * k,
                       options={"maxfev": self.settings.max_evals, "adaptive": True,
                                "initial_simplex": initial_simplex(start.u, self.settings.step),
                                "xatol": 1e-3, "fatol": 1e-3})
        return phase, LocalRun(start.index, len(phase.candidates), str(res.message),
                               phase.best.score)


def side_by_side(calls: Sequence[Callable[[], Any]]) -> list[Any]:
    """``[call() for call in calls]``, each call in its own thread (daemon threads, joined with a
    timeout, so that Ctrl-C reaches this thread and an interrupted run does not wait for them);
    the first exception of a call is raised here once all have ended."""
    results: list[Any] = [None] * len(calls)
    errors: list[BaseException | None] = [None] * len(calls)

    def run(i: int) -> None:
        try:
            results[i] = calls[i]()
        except BaseException as exc:  # handed to the calling thread
            errors[i] = exc

    threads = [threading.Thread(target=run, args=(i,), daemon=True) for i in range(len(calls))]
    for t in threads:
        t.start()
    for t in threads:
        while t.is_alive():
            t.join(0.2)
    for exc in errors:
        if exc is not None:
            raise exc
    return results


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
    try:
        design = search.design()
        ranked = sorted(design.candidates, key=lambda c: (not c.complete, c.score, c.index))
        jobs = [(start, number, design.best, design.best_a) for number, start in
                enumerate(ranked[:settings.starts], start=1)]
        calls = [functools.partial(search.local, *job) for job in jobs]
        if executor.kind == "serial":  # the runs would share this process: one after the other
            done = [call() for call in calls]
        else:  # the runs go to the workers; the local runs only wait for them
            done = side_by_side(calls)
        search.bar.total = search.bar.done
    finally:
        search.bar.close()
    candidates = list(design.candidates)
    for phase, _ in done:
        candidates += phase.candidates
    for index, c in enumerate(candidates):
        c.index = index
    complete = [c for c in candidates if c.complete]
    best = min(complete, key=lambda c: (c.score, c.index))  # the design completes one at least
    return CalibrationResult(targets, box, params, settings, tuple(candidates), best,
                             tuple(run for _, run in done),
                             sum(len(search.records[id(c)]) for c in candidates),
                             time.perf_counter() - begin)
