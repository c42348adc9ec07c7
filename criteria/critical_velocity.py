"""Critical impact velocity by bisection on the tablet's verdict (docs/model.md section 10).

Between a velocity that does not ignite (``low``) and one that does (``high``) the bracket is cut
at the midpoint until ``high - low <= tol``; the critical velocity is the final bracket's
midpoint.  With ``workers = k > 1`` each round evaluates the k equally spaced interior points in
parallel (k = 2: trisection) and keeps the sub-interval where the verdict first turns to
"ignited" from below, so the bracket shrinks (k + 1)-fold per round in the time of one
evaluation.  The result depends only on the verdicts, never on which worker finished first.

The given ends are evaluated only when no interior verdict stands in for them.  Every round
evaluates interior points while the bracket is wider than ``tol``; once it is within ``tol``, an
end it still leans on unevaluated is evaluated, and the search stops with the bracket error if
``low`` ignites or ``high`` does not.  When the interior verdicts are of both kinds (the
threshold lies inside the bracket, as it should) no end is ever run: the shipped defaults make
10 evaluations in 5 rounds of two, 8 with one worker.  Under the monotone verdict that bisection
assumes this gives the same final bracket and the same errors as evaluating both ends first; a
bracket that does not hold is found only at the end of the search instead of in its second
round (its bracket error then costs a whole search).
"""

from __future__ import annotations

import logging
import sys
from collections.abc import Callable, MutableMapping, Sequence
from contextlib import nullcontext
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from criteria.energy import STANDARD_GRAVITY, drop_height, stimulation_energy
from criteria.executor import Executor, open_executor
from criteria.monotone import Monotonicity, monotonicity
from criteria.verdict import TabletVerdict
from pbxmat.errors import InputError, require_positive
from pbxmat.progress import ProgressBar

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Evaluation:
    """The tablet's verdict at one impact velocity.

    Attributes
    ----------
    velocity_m_s : float
        Impact velocity [m/s].
    ignited : bool
        The tablet ignited.
    ignition_time_s : float or None
        First ignition (Tc) time [s].
    first_ignition_point : str or None
        Monitored point that ignited first.
    mechanism : str or None
        Its hot-spot mechanism (crack, void or wall).
    payload : dict
        Anything else the caller wants to keep with the evaluation (not compared).
    margin : float or None
        Ignition margin (``criteria.margin``): > 0 when ignited, <= 0 when not, continuous on
        each side of the threshold; None when unknown.  Reported, not used to place
        velocities (docs/validation_v3.md, "The margin and where the search evaluates").
    """

    velocity_m_s: float
    ignited: bool
    ignition_time_s: float | None = None
    first_ignition_point: str | None = None
    mechanism: str | None = None
    payload: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)
    margin: float | None = field(default=None, compare=False)

    @classmethod
    def from_verdict(cls, velocity_m_s: float, verdict: TabletVerdict,
                     payload: dict[str, Any] | None = None,
                     margin: float | None = None) -> Evaluation:
        """The evaluation of a :class:`criteria.verdict.TabletVerdict` at ``velocity_m_s`` [m/s]."""
        return cls(velocity_m_s, verdict.ignited, verdict.ignition_time_s,
                   verdict.first_ignition_point, verdict.mechanism, dict(payload or {}),
                   margin)

    def describe(self) -> str:
        """One line: 'ignites (first at F, 81 us)' or 'does not ignite'."""
        if not self.ignited:
            return "does not ignite"
        point = self.first_ignition_point
        where = [] if point is None else [f"first at {point}"]
        if self.ignition_time_s is not None:
            where.append(f"{self.ignition_time_s * 1e6:.3g} us")
        return "ignites" + (f" ({', '.join(where)})" if where else "")

    def as_summary(self) -> dict[str, Any]:
        """JSON-ready record: velocity, verdict, ignition time, point, mechanism and margin."""
        return {"velocity_m_s": self.velocity_m_s, "ignited": self.ignited,
                "ignition_time_s": self.ignition_time_s,
                "first_ignition_point": self.first_ignition_point, "mechanism": self.mechanism,
                "margin": self.margin}


class BracketError(InputError):
    """The bracket does not hold: ``low`` ignites or ``high`` does not (an InputError: the user
    gave the bracket).

    Attributes
    ----------
    end : str
        "low" (it ignites) or "high" (it does not).
    evaluation : Evaluation
        The evaluation at that end.
    evaluations : tuple of Evaluation
        Every velocity the search used until then, in the order it asked for them.
    """

    def __init__(self, message: str, end: str, evaluation: Evaluation,
                 evaluations: Sequence[Evaluation]) -> None:
        super().__init__(message)
        self.end = end
        self.evaluation = evaluation
        self.evaluations = tuple(evaluations)

    def __reduce__(self) -> tuple[Any, ...]:  # picklable, so a worker process may raise it
        return (type(self), (str(self), self.end, self.evaluation, self.evaluations))


@dataclass(frozen=True)
class CriticalVelocityResult:
    """Outcome of :func:`critical_velocity`.

    Attributes
    ----------
    low_m_s, high_m_s : float
        Final bracket [m/s]: ``low`` does not ignite, ``high`` ignites, high - low <= tol.
    critical_velocity_m_s : float
        Midpoint of the final bracket [m/s].
    tol_m_s : float
        The requested bracket width [m/s].
    EK_low_J, EK_high_J : float
        Stimulation energy 1/2 M v^2 at both ends [J].
    drop_height_low_m, drop_height_high_m : float
        Equivalent drop heights v^2 / (2 g) at both ends [m].
    first_ignition_point, mechanism : str or None
        Where and how the tablet ignites at ``high_m_s``.
    evaluations : tuple of Evaluation
        Every velocity the search used, in the order it asked for them (the given ends only
        if it needed them).
    n_evaluated : int
        How many of them were computed (not taken from the cache).
    """

    low_m_s: float
    high_m_s: float
    critical_velocity_m_s: float
    tol_m_s: float
    EK_low_J: float
    EK_high_J: float
    drop_height_low_m: float
    drop_height_high_m: float
    first_ignition_point: str | None
    mechanism: str | None
    evaluations: tuple[Evaluation, ...]
    n_evaluated: int

    def as_summary(self) -> dict[str, Any]:
        """JSON-ready summary (issue 6 keys: critical_velocity_m_s, bracket_m_s, EK_J, ...)."""
        return {
            "critical_velocity_m_s": self.critical_velocity_m_s,
            "bracket_m_s": [self.low_m_s, self.high_m_s],
            "tol_m_s": self.tol_m_s,
            "EK_J": [self.EK_low_J, self.EK_high_J],
            "drop_height_m": [self.drop_height_low_m, self.drop_height_high_m],
            "first_ignition_point": self.first_ignition_point,
            "mechanism": self.mechanism,
            "evaluations": [e.as_summary() for e in self.evaluations],
            "n_evaluated": self.n_evaluated,
            **self.monotonicity.as_summary(),
        }

    @property
    def monotonicity(self) -> Monotonicity:
        """Whether the evaluated verdicts are monotone in velocity (criteria.monotone)."""
        return monotonicity(self.evaluations)


def planned_evaluations(low: float, high: float, tol: float, workers: int = 1) -> int:
    """Most evaluations a search from a clean cache makes with evenly spaced rounds (the
    progress bar's first total).

    The count repeats the search's own interval arithmetic (no logarithm rounding): rounds of
    ``workers`` interior points until the bracket is within ``tol``, then the one end that no
    interior verdict stood in for (every interior point ignited, or none did).  A search whose
    interior verdicts bracket the threshold makes one evaluation fewer.

    Parameters
    ----------
    low, high, tol : float
        Bracket and tolerance [m/s].
    workers : int
        Velocities per round, k.

    Returns
    -------
    int
    """
    return _remaining_evaluations(high - low, tol, workers, unevaluated_ends=2)


def _round_plan(width: float, tol: float, workers: int, unevaluated_ends: int
                ) -> tuple[int, int]:
    """(ends, interior points) of the next round: interior points only while the bracket is
    wider than ``tol``, then the ends not yet known (the module docstring)."""
    if width > tol:
        return 0, workers
    return unevaluated_ends, 0


def _remaining_evaluations(width: float, tol: float, workers: int, unevaluated_ends: int) -> int:
    count = 0
    while width > tol:
        count += workers
        width /= workers + 1
        unevaluated_ends = min(unevaluated_ends, 1)  # a round's verdicts stand in for one end
    return count + unevaluated_ends


#: the finest bracket width a search accepts [m/s]: far below the spread of any drop-weight
#: threshold, and 14 rounds of trisection from the default bracket
MIN_TOL = 1e-3


def _check_bracket(low: float, high: float, tol: float, M_kg: float, workers: int) -> None:
    for name, x in (("low", low), ("high", high), ("tol", tol)):
        require_positive(name, x, "m/s")
    if not low < high:
        raise InputError(f"low = {low:g} m/s must be below high = {high:g} m/s")
    if not tol >= MIN_TOL:
        raise InputError(f"tol = {tol:g} m/s is out of range: allowed tol >= {MIN_TOL:g} [m/s]")
    require_positive("M_kg", M_kg, "kg", "hammer mass")
    if not (isinstance(workers, int) and workers >= 1):
        raise InputError(f"workers = {workers!r}: allowed integer >= 1")


def critical_velocity(
    evaluate: Callable[[float], Evaluation],
    low: float,
    high: float,
    tol: float,
    M_kg: float,
    *,
    g: float = STANDARD_GRAVITY,
    workers: int = 1,
    progress: bool = True,
    stream: TextIO | None = None,
    cache: MutableMapping[float, Evaluation] | None = None,
    executor: Executor | None = None,
) -> CriticalVelocityResult:
    """Critical impact velocity between a non-igniting and an igniting velocity (docs/model.md
    section 10).

    Parameters
    ----------
    evaluate : callable
        ``evaluate(v)`` runs the drop-weight model at impact velocity v [m/s] and returns its
        :class:`Evaluation`.  With ``workers > 1`` it must be picklable (a module-level function
        or a ``functools.partial`` of one) and deterministic.
    low : float
        Lower bracket end [m/s], > 0; must not ignite (evaluated only when the search needs
        it: the module docstring).
    high : float
        Upper bracket end [m/s], > low; must ignite (likewise).
    tol : float
        Stop when high - low <= tol [m/s], > 0.
    M_kg : float
        Hammer mass [kg] for EK = 1/2 M v^2 (params.dropweight.M_hammer).
    g : float, optional
        Gravity for the equivalent drop height [m/s^2].
    workers : int, optional
        Velocities evaluated per round (2 on this machine: trisection).  1 is plain bisection.
    executor : criteria.executor.Executor, optional
        Where the evaluations of a round run (a process pool or Dask cluster); default: a
        local pool of ``workers`` processes (this process for one worker).
    progress : bool, optional
        Show a progress bar (on ``stream``, stderr by default).
    stream : text stream, optional
        Where the progress bar goes.
    cache : mutable mapping, optional
        Evaluations by velocity [m/s], read before evaluating and filled after; pass the same
        dict to later searches (a narrower tol, another bracket) to reuse what is known.

    Returns
    -------
    CriticalVelocityResult
        Final bracket, its midpoint, EK and drop height at both ends, and every evaluation.

    Raises
    ------
    BracketError
        If ``low`` ignites or ``high`` does not.
    InputError
        If the bracket or the tolerance is invalid, or ``evaluate`` answers for another
        velocity than asked.
    """
    _check_bracket(low, high, tol, M_kg, workers)
    low, high, tol = float(low), float(high), float(tol)
    cache = {} if cache is None else cache
    bar = ProgressBar("critical velocity", planned_evaluations(low, high, tol, workers),
                      (stream or sys.stderr) if progress else None)
    log_: list[Evaluation] = []
    n_new = 0

    def run(velocities: Sequence[float]) -> list[Evaluation]:
        nonlocal n_new
        todo = [v for v in velocities if v not in cache]
        if todo:  # an evaluation may take minutes: say which velocities are running
            bar.show("evaluating v = " + ", ".join(f"{v:.4g}" for v in todo) + " m/s")
        for v, ev in zip(todo, runner.imap(evaluate, todo), strict=True):
            if not isinstance(ev, Evaluation) or ev.velocity_m_s != v:
                raise InputError(f"evaluate({v!r}) must return the Evaluation of v = {v!r} m/s")
            cache[v] = ev
            n_new += 1
        out = [cache[v] for v in velocities]
        for ev in out:
            bar.advance(f"v = {ev.velocity_m_s:.4g} m/s {ev.describe()}")
            log.info("v = %.6g m/s: %s", ev.velocity_m_s, ev.describe())
        log_.extend(out)
        return out

    # the bracket's ends: their evaluations, None for a given end not evaluated yet
    ev_low: Evaluation | None = None
    ev_high: Evaluation | None = None
    try:
        with (open_executor(None, workers) if executor is None
              else nullcontext(executor)) as runner:
            while high - low > tol or ev_low is None or ev_high is None:
                unknown = [v for v, ev in ((low, ev_low), (high, ev_high)) if ev is None]
                n_ends, n_in = _round_plan(high - low, tol, workers, len(unknown))
                step = (high - low) / (n_in + 1)
                interior = [low + i * step for i in range(1, n_in + 1)]
                results = run(unknown[:n_ends] + interior)
                for ev in results[:n_ends]:
                    if ev.velocity_m_s == low:
                        ev_low = ev
                    else:
                        ev_high = ev
                if ev_low is not None and ev_low.ignited:
                    raise BracketError(f"low = {low:g} m/s {ev_low.describe()}: lower the "
                                       "bracket", "low", ev_low, log_)
                if ev_high is not None and not ev_high.ignited:
                    raise BracketError(f"high = {high:g} m/s {ev_high.describe()}: raise the "
                                       "bracket", "high", ev_high, log_)
                # an end not evaluated counts as what it must be: low not igniting, high igniting
                row = [ev_low, *results[n_ends:], ev_high]
                at = [low, *interior, high]
                j = next(i for i in range(1, len(row)) if row[i] is None or row[i].ignited)
                ev_low, ev_high, low, high = row[j - 1], row[j], at[j - 1], at[j]
                bar.total = bar.done + _remaining_evaluations(
                    high - low, tol, workers, (ev_low is None) + (ev_high is None))
    finally:
        bar.close()

    return CriticalVelocityResult(
        low_m_s=low, high_m_s=high, critical_velocity_m_s=0.5 * (low + high), tol_m_s=tol,
        EK_low_J=stimulation_energy(M_kg, low), EK_high_J=stimulation_energy(M_kg, high),
        drop_height_low_m=drop_height(low, g), drop_height_high_m=drop_height(high, g),
        first_ignition_point=ev_high.first_ignition_point, mechanism=ev_high.mechanism,
        evaluations=tuple(log_), n_evaluated=n_new)


def plot_ignition_times(ax: Any, evaluations: Sequence[Evaluation]) -> None:
    """Draw evaluations on a matplotlib axes: the ignition (Tc) time [us] of each igniting
    velocity [m/s], labelled with its first ignition point and mechanism, and a cross on the
    axis for each velocity that does not ignite."""
    lit = sorted((e for e in evaluations if e.ignited), key=lambda e: e.velocity_m_s)
    unlit = [e.velocity_m_s for e in evaluations if not e.ignited]
    if lit:
        times = [(e.ignition_time_s or 0.0) * 1e6 for e in lit]
        ax.plot([e.velocity_m_s for e in lit], times, "o-", label="ignites: ignition (Tc) time")
        for e, t in zip(lit, times, strict=True):
            ax.annotate(f"{e.first_ignition_point} ({e.mechanism})", (e.velocity_m_s, t),
                        textcoords="offset points", xytext=(4, 4), fontsize=7)
    if unlit:
        ax.plot(unlit, [0.0] * len(unlit), "x", color="grey", label="does not ignite")
    ax.set_xlabel("impact velocity [m/s]")
    ax.set_ylabel("ignition time [us]")


def search_figure(result: CriticalVelocityResult, path: str | Path) -> None:
    """PNG of a search: :func:`plot_ignition_times` of its evaluations and the final bracket
    shaded."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.5, 4))
    ax = fig.subplots()
    ax.axvspan(result.low_m_s, result.high_m_s, color="tab:orange", alpha=0.3,
               label=f"critical velocity {result.critical_velocity_m_s:.3g} m/s")
    plot_ignition_times(ax, result.evaluations)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
