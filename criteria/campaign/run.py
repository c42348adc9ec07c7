"""Running a virtual go/no-go campaign: shots, samples and replicates (docs/campaign.md).

One shot is one drop-weight evaluation (:class:`criteria.dropweight.DropWeightEvaluator`) at the
impact velocity v = sqrt(2 g h) of its drop height h, on the parameter set of its sample
(``params.with_values`` of the drawn values); go means the tablet's verdict "ignited"
(docs/model.md section 10).

Samples: replicate r, shot j uses row r * shots + j of ``Scatter.sample(replicates * shots,
seed)``, so a seed fixes every sample, and the first n shots of a campaign are the campaign of n
shots.  Every shot is one task of a :class:`criteria.executor.Executor` (so a journal keeps each
one as it finishes, :mod:`pbxmat.journal`): the grid sends every shot of every replicate at
once; a sequential design (bruceton, neyer, langlie) places each replicate's next shot from its
own shots so far, so its replicates advance in rounds, the next shot of every replicate still
running in one round; workers left over in a round run ahead (:func:`run_series`: a replicate's
next shot and the ones that would follow it on guessed verdicts, kept up to the first guess that
fails: the same shots in fewer rounds).  Results come back in input order, so the campaign is
the same whichever executor ran it.

A shot whose evaluation fails in a solver is recorded with the solver's message; in a sequential
design it ends its replicate (the next height depends on it), in a grid it is left out of the
fit.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from criteria.campaign.designs import Grid
from criteria.campaign.scatter import Scatter
from criteria.critical_velocity import Evaluation
from criteria.energy import STANDARD_GRAVITY
from criteria.executor import Executor
from pbxmat.parameters import Parameters


@dataclass(frozen=True)
class ShotInput:
    """What one shot needs: its level x = log10(h / 1 m) and its sample's parameter values."""

    level: float
    values: tuple[tuple[str, float], ...]

    @property
    def height_m(self) -> float:
        return 10.0 ** self.level

    def velocity_m_s(self, g: float = STANDARD_GRAVITY) -> float:
        """v = sqrt(2 g h) [m/s]."""
        return math.sqrt(2.0 * g * self.height_m)


@dataclass(frozen=True)
class Shot:
    """One shot's result.

    Attributes
    ----------
    replicate, shot : int
        Replicate and shot number (from 0).
    level : float
        x = log10(h / 1 m).
    height_m, velocity_m_s : float
        Drop height [m] and impact velocity sqrt(2 g h) [m/s].
    values : dict
        The sample's drawn parameter values [SI].
    go : bool or None
        The tablet ignited; None when the evaluation failed.
    ignition_time_s : float or None
        First ignition (Tc) time [s].
    first_ignition_point, mechanism : str or None
        Where and how the tablet ignited first.
    error : str or None
        The solver's message of a failed evaluation.
    """

    replicate: int
    shot: int
    level: float
    height_m: float
    velocity_m_s: float
    values: dict[str, float]
    go: bool | None
    ignition_time_s: float | None = None
    first_ignition_point: str | None = None
    mechanism: str | None = None
    error: str | None = None

    def record(self) -> dict[str, Any]:
        """The shots.csv row (column names with units)."""
        return {"replicate": self.replicate, "shot": self.shot, "height_m": self.height_m,
                "velocity_m_s": self.velocity_m_s, "log10_height_m": self.level,
                **self.values, "go": self.go, "first_ignition_point": self.first_ignition_point,
                "mechanism": self.mechanism, "ignition_time_s": self.ignition_time_s,
                "error": self.error}


@dataclass(frozen=True)
class ShotEvaluator:
    """``evaluate(shot_input)``: one drop-weight evaluation at the shot's velocity on its
    sample's parameters; picklable (frozen dataclass) for the executor's workers.

    Attributes
    ----------
    params : Parameters
        The nominal parameter set the samples modify.
    cells : int
        Tablet cells of the column.
    duration_s : float
        Simulated time [s].
    model : str
        "column" or "rz"; element_size_m : the r-z model's element size [m] (None: 0.5e-3).
    g : float
        Gravity of v = sqrt(2 g h) [m/s^2].
    """

    params: Parameters
    cells: int = 40
    duration_s: float = 300e-6
    g: float = STANDARD_GRAVITY
    model: str = "column"
    element_size_m: float | None = None

    def __call__(self, shot: ShotInput) -> Evaluation:
        from criteria.dropweight import DropWeightEvaluator

        params = self.params.with_values(dict(shot.values))
        evaluate = DropWeightEvaluator.from_parameters(params, cells=self.cells,
                                                       duration_s=self.duration_s,
                                                       model=self.model,
                                                       element_size_m=self.element_size_m)
        ev = evaluate(shot.velocity_m_s(self.g))
        return Evaluation(ev.velocity_m_s, ev.ignited, ev.ignition_time_s,
                          ev.first_ignition_point, ev.mechanism)  # without the point records


def _shot(replicate: int, j: int, given: ShotInput, ev: Evaluation | None, error: str | None,
          g: float) -> Shot:
    return Shot(replicate=replicate, shot=j, level=given.level, height_m=given.height_m,
                velocity_m_s=given.velocity_m_s(g), values=dict(given.values),
                go=None if ev is None else bool(ev.ignited),
                ignition_time_s=None if ev is None else ev.ignition_time_s,
                first_ignition_point=None if ev is None else ev.first_ignition_point,
                mechanism=None if ev is None else ev.mechanism, error=error)


def guess_go(levels: Sequence[float], goes: Sequence[bool], level: float) -> bool:
    """A guess of the verdict of the next shot at ``level`` for running ahead
    (:func:`run_series`): go above the mean of the levels so far, no go below it; at
    the mean the opposite of the last verdict (an up-and-down series alternates near H50);
    go for a first shot."""
    if not levels:
        return True
    mean = float(np.mean(levels))
    if level != mean:
        return level > mean
    return not goes[-1]


def guessed_levels(design: Any, levels: Sequence[float], goes: Sequence[bool],
                   n: int) -> list[float]:
    """The levels of a sequential design's next ``n`` shots after the shots (levels, goes)
    so far, if every one of them answers as :func:`guess_go` says (the first is the design's
    next level whatever the answers)."""
    path_levels, path_goes, out = list(levels), list(goes), []
    for _ in range(n):
        x = design.next_level(path_levels, path_goes)
        out.append(x)
        path_goes.append(guess_go(path_levels, path_goes, x))
        path_levels.append(x)
    return out


def _levels(series: Sequence[Shot]) -> tuple[list[float], list[bool]]:
    return [s.level for s in series], [bool(s.go) for s in series]


def run_series(design: Any, evaluate: Callable[[ShotInput], Evaluation],
               samples: Sequence[Sequence[tuple[tuple[str, float], ...]]], executor: Executor,
               g: float = STANDARD_GRAVITY,
               progress: Callable[[int], None] | None = None) -> list[list[Shot]]:
    """The shots of sequential replicates (samples[r] the samples of replicate r), in rounds.

    Each round sends the next shot of every replicate still running and, while the executor's
    workers are not all busy, the shots that would follow each one if every verdict went as
    :func:`guess_go` says; a replicate keeps its shots up to the first whose level its actual
    verdicts do not lead to (the shot's sample and level are then those of the one-by-one
    series, so its result is too).  The same shots as one after the other, bit for bit, in fewer
    rounds; a failed guess costs only a worker's time.  A solver failure ends its replicate (the
    next level would depend on it).
    """
    series: list[list[Shot]] = [[] for _ in samples]
    running = [r for r, rows in enumerate(samples) if rows]
    while running:
        # the workers shared out among the replicates, the first ones getting the remainder
        share, extra = divmod(executor.workers, len(running))
        items: list[ShotInput] = []
        owners: list[int] = []
        for i, r in enumerate(running):
            done = len(series[r])
            ahead = max(1, share + (i < extra))
            for k, x in enumerate(guessed_levels(design, *_levels(series[r]),
                                                 min(ahead, len(samples[r]) - done))):
                items.append(ShotInput(x, samples[r][done + k]))
                owners.append(r)
        held: set[int] = set()
        for r, given, outcome in zip(owners, items, executor.outcomes(evaluate, items),
                                     strict=True):
            if r in held:
                continue
            if given.level != design.next_level(*_levels(series[r])):
                held.add(r)  # a guess failed: this shot is not the series' next one
                continue
            shot = _shot(r, len(series[r]), given, outcome.value, outcome.error, g)
            series[r].append(shot)
            if progress is not None:
                progress(1)
            if shot.go is None:
                held.add(r)
        running = [r for r in running
                   if len(series[r]) < len(samples[r]) and series[r][-1].go is not None]
    return series


@dataclass(frozen=True)
class CampaignShots:
    """Every shot of a campaign's replicates, in replicate then shot order."""

    shots: tuple[Shot, ...]
    replicates: int
    planned_shots: int

    def of(self, replicate: int) -> list[Shot]:
        return [s for s in self.shots if s.replicate == replicate]

    @property
    def failures(self) -> list[Shot]:
        return [s for s in self.shots if s.error is not None]

    def table(self) -> pd.DataFrame:
        """shots.csv: one row per shot (replicate, shot, height_m, velocity_m_s, ...)."""
        return pd.DataFrame([s.record() for s in self.shots])


def sample_rows(scatter: Scatter, replicates: int, shots: int,
                seed: int) -> list[list[tuple[tuple[str, float], ...]]]:
    """Per replicate, per shot, the sample's (name, value) pairs (the module docstring)."""
    table = scatter.sample(replicates * shots, seed)
    rows = [tuple(scatter.values(row).items()) for row in table]
    return [rows[r * shots:(r + 1) * shots] for r in range(replicates)]


def run_campaign(design: Any, evaluate: Callable[[ShotInput], Evaluation], scatter: Scatter, *,
                 shots: int, seed: int, replicates: int = 1, executor: Executor,
                 g: float = STANDARD_GRAVITY,
                 progress: Callable[[int], None] | None = None) -> CampaignShots:
    """Run ``replicates`` campaigns of ``shots`` shots each (the module docstring).

    Parameters
    ----------
    design : Bruceton, Neyer, Langlie or Grid
        From :mod:`criteria.campaign.designs` (a grid's schedule must hold ``shots`` shots).
    evaluate : callable
        ``evaluate(ShotInput) -> Evaluation`` (e.g. :class:`ShotEvaluator`); picklable when the
        executor has workers.
    scatter : Scatter
        The sample population.
    shots, seed, replicates : int
        Shots per replicate, the sampling seed, independent replicates.
    executor : Executor
        Where independent work runs (grid shots, sequential replicates).
    progress : callable, optional
        Called with the number of shots just finished.

    Returns
    -------
    CampaignShots
    """
    samples = sample_rows(scatter, replicates, shots, seed)
    if isinstance(design, Grid):
        schedule = design.schedule()
        items = [ShotInput(schedule[j], samples[r][j]) for r in range(replicates)
                 for j in range(shots)]
        out = []
        for k, outcome in enumerate(executor.outcomes(evaluate, items)):
            r, j = divmod(k, shots)
            out.append(_shot(r, j, items[k], outcome.value, outcome.error, g))
            if progress is not None:
                progress(1)
        return CampaignShots(tuple(out), replicates, shots)
    series = run_series(design, evaluate, [samples[r][:shots] for r in range(replicates)],
                        executor, g, progress)
    return CampaignShots(tuple(s for shots_of in series for s in shots_of), replicates, shots)


def replicate_series(campaign: CampaignShots, replicate: int,
                     n: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(levels, goes) of a replicate's first ``n`` evaluated shots (all when None)."""
    done = [s for s in campaign.of(replicate) if s.go is not None][:n]
    return (np.array([s.level for s in done], dtype=float),
            np.array([s.go for s in done], dtype=bool))
