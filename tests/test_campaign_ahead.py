"""Running a sequential campaign ahead on several workers (criteria.campaign.run.run_series): the
same shots, bit for bit, as one shot after the other, in fewer rounds."""

from __future__ import annotations

import math
from dataclasses import dataclass

import pytest

from criteria.campaign.designs import Bruceton, Langlie, Neyer
from criteria.campaign.run import ShotInput, run_series
from criteria.critical_velocity import Evaluation
from criteria.executor import Outcome
from pbxmat.errors import SolverError


@dataclass(frozen=True)
class Threshold:
    """Go when the level plus the sample's offset passes x50; a solver failure at ``fail``."""

    x50: float = 0.0
    fail: float | None = None

    def __call__(self, shot: ShotInput) -> Evaluation:
        offset = dict(shot.values)["offset"]
        if self.fail is not None and abs(offset - self.fail) < 1e-12:
            raise SolverError("scripted failure", time_s=1e-5, point="E")
        v = shot.velocity_m_s()
        go = shot.level + offset > self.x50
        return Evaluation(v, go, 1e-5 * v if go else None, "E" if go else None)


class Recording:
    """An executor of k workers that evaluates in this process and records its rounds."""

    kind = "pool"

    def __init__(self, workers: int = 1) -> None:
        self.workers = workers
        self.rounds: list[list[ShotInput]] = []

    def outcomes(self, fn, items):
        self.rounds.append(list(items))
        for item in items:
            try:
                yield Outcome(fn(item))
            except SolverError as exc:
                yield Outcome(None, str(exc))


def samples(n: int, seed: int) -> list[tuple[tuple[str, float], ...]]:
    # a deterministic, irregular scatter of offsets (log10 of the height)
    return [(("offset", 0.15 * math.sin(seed + 1.7 * j) * math.cos(0.3 * j * j)),)
            for j in range(n)]


DESIGNS = [Bruceton(0.1, 0.05), Langlie(-0.5, 0.5), Neyer(-0.4, 0.4, 0.1)]


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: d.name)
@pytest.mark.parametrize("workers", [2, 3, 4])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_running_ahead_gives_the_one_by_one_series(design, workers, seed):
    given = [samples(30, seed)]
    alone = run_series(design, Threshold(), given, Recording(1))
    executor = Recording(workers)
    ahead = run_series(design, Threshold(), given, executor)
    assert ahead == alone
    assert all(len(r) <= workers for r in executor.rounds)
    # every round keeps at least its first shot, and some keep more
    assert len(executor.rounds) < len(alone[0])


@pytest.mark.parametrize("workers", [3, 4])
def test_replicates_run_ahead_on_the_workers_they_leave_free(workers):
    """Two replicates on three or four workers: each its own one-by-one series (one worker: one
    shot of each replicate per round), in fewer rounds."""
    given = [samples(20, 3), samples(20, 4)]
    design = Bruceton(0.1, 0.05)
    one = Recording(1)
    alone = run_series(design, Threshold(), given, one)
    assert all(len(r) == 2 for r in one.rounds) and len(one.rounds) == 20
    executor = Recording(workers)
    assert run_series(design, Threshold(), given, executor) == alone
    assert all(len(r) <= workers for r in executor.rounds)
    assert len(executor.rounds) < len(one.rounds)


def test_a_bruceton_series_near_its_median_takes_well_under_one_round_per_shot():
    executor = Recording(2)
    shots = run_series(Bruceton(0.1, 0.05), Threshold(), [samples(30, 1)], executor)[0]
    assert len(shots) == 30
    assert len(executor.rounds) <= 22  # 30 one by one


def test_a_solver_failure_ends_the_series_as_one_by_one():
    given = [samples(30, 2)]
    fail = given[0][7][0][1]
    alone = run_series(Bruceton(0.1, 0.05), Threshold(fail=fail), given, Recording(1))[0]
    ahead = run_series(Bruceton(0.1, 0.05), Threshold(fail=fail), given, Recording(3))[0]
    assert ahead == alone and len(alone) == 8 and alone[-1].go is None
