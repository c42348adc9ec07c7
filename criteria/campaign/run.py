"""Running a virtual go/no-go campaign: shots, samples and replicates (docs/campaign.md).

One shot is one drop-weight evaluation (:class:`criteria.dropweight.DropWeightEvaluator`) at the
impact velocity v = sqrt(2 g h) of its drop height h, on the parameter set of its sample
(``params.with_values`` of the drawn values); go means the tablet's verdict "ignited"
(docs/model.md section 10).

Samples: replicate r, shot j uses row r * shots + j of ``Scatter.sample(replicates * shots,
seed)``, so a seed fixes every sample, and the first n shots of a campaign are the campaign of n
shots.  Sequential designs (bruceton, neyer, langlie) run their shots one after the other inside
one worker, their replicates in parallel through a :class:`criteria.executor.Executor`; the grid
sends every shot of every replicate to the executor at once.  Results come back in input order,
so the campaign is the same whichever executor ran it.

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
from pbxmat.errors import SolverError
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


def run_sequence(design: Any, evaluate: Callable[[ShotInput], Evaluation], replicate: int,
                 samples: Sequence[tuple[tuple[str, float], ...]], g: float = STANDARD_GRAVITY,
                 on_shot: Callable[[Shot], None] | None = None) -> list[Shot]:
    """The shots of one sequential replicate: ``design.next_level`` of the shots so far, the
    next sample, one evaluation; stops after ``len(samples)`` shots or at a solver failure."""
    levels: list[float] = []
    goes: list[bool] = []
    shots: list[Shot] = []
    for j, values in enumerate(samples):
        given = ShotInput(design.next_level(levels, goes), values)
        try:
            shot = _shot(replicate, j, given, evaluate(given), None, g)
        except SolverError as exc:
            shot = _shot(replicate, j, given, None, str(exc), g)
        shots.append(shot)
        if on_shot is not None:
            on_shot(shot)
        if shot.go is None:
            break
        levels.append(given.level)
        goes.append(shot.go)
    return shots


@dataclass(frozen=True)
class SequentialReplicate:
    """Picklable ``run(item)`` of one replicate for the executor: item = (replicate, samples)."""

    design: Any
    evaluate: Callable[[ShotInput], Evaluation]
    g: float = STANDARD_GRAVITY

    def __call__(self, item: tuple[int, Sequence[tuple[tuple[str, float], ...]]]) -> list[Shot]:
        replicate, samples = item
        return run_sequence(self.design, self.evaluate, replicate, samples, self.g)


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
    out: list[Shot] = []
    if isinstance(design, Grid):
        schedule = design.schedule()
        items = [ShotInput(schedule[j], samples[r][j]) for r in range(replicates)
                 for j in range(shots)]
        for k, outcome in enumerate(executor.outcomes(evaluate, items)):
            r, j = divmod(k, shots)
            out.append(_shot(r, j, items[k], outcome.value, outcome.error, g))
            if progress is not None:
                progress(1)
    elif replicates == 1 or executor.kind == "serial":
        for r in range(replicates):  # shot by shot in this process: progress at every shot
            out += run_sequence(design, evaluate, r, samples[r], g,
                                on_shot=None if progress is None else lambda _s: progress(1))
    else:
        work = SequentialReplicate(design, evaluate, g)
        for got in executor.imap(work, list(enumerate(samples))):
            out += got
            if progress is not None:
                progress(len(got))
    return CampaignShots(tuple(out), replicates, shots)


def replicate_series(campaign: CampaignShots, replicate: int,
                     n: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(levels, goes) of a replicate's first ``n`` evaluated shots (all when None)."""
    done = [s for s in campaign.of(replicate) if s.go is not None][:n]
    return (np.array([s.level for s in done], dtype=float),
            np.array([s.go for s in done], dtype=bool))
