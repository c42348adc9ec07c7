"""The journal of finished evaluations (pbxmat.journal): canonical keys, records that survive a
kill mid-write, refusal of another code version or other inputs, memoisation through the
executor whatever places the evaluations."""

from __future__ import annotations

import functools
import math
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from criteria.critical_velocity import Evaluation
from criteria.dropweight import DropWeightEvaluator
from criteria.executor import Outcome, open_executor
from pbxmat.errors import InputError, SolverError
from pbxmat.journal import JOURNAL_FILE, Journal, canonical, count_records
from pbxmat.parameters import load_parameters

PARAMS = load_parameters()
INPUTS = {"command": "test", "cells": 8}


@dataclass(frozen=True)
class Scaled:
    """A picklable evaluation with settings, like DropWeightEvaluator."""

    factor: float
    options: dict = field(default_factory=dict)

    def __call__(self, x: float) -> float:
        return self.factor * x


@dataclass(frozen=True)
class Counted:
    """Appends every argument it evaluates to a file (shared by worker processes)."""

    log: str

    def __call__(self, x: float) -> Evaluation:
        with open(self.log, "a") as f:
            f.write(f"{x!r}\n")
        if x == 13.0:
            raise SolverError("test failure", point="F")
        return Evaluation(x, x > 4.0, 1e-5 * x, "E", "crack", {"points": [{"x": x}]})

    def calls(self) -> list[float]:
        path = Path(self.log)
        return [float(t) for t in path.read_text().split()] if path.exists() else []


def test_equal_inputs_have_equal_keys_and_every_difference_shows():
    a = DropWeightEvaluator.from_parameters(PARAMS, cells=8, duration_s=40e-6)
    b = DropWeightEvaluator.from_parameters(load_parameters(), cells=8, duration_s=40e-6)
    assert canonical((a, 4.5)) == canonical((b, 4.5))
    # mapping order does not matter, sequence kind does not, the exact float does
    assert canonical({"x": 1.0, "y": [1, 2]}) == canonical({"y": (1, 2), "x": 1.0})
    different = [
        (a, math.nextafter(4.5, 5.0)),
        (DropWeightEvaluator.from_parameters(PARAMS, cells=9, duration_s=40e-6), 4.5),
        (DropWeightEvaluator.from_parameters(PARAMS, cells=8, duration_s=41e-6), 4.5),
        (DropWeightEvaluator.from_parameters(PARAMS.with_values({"crack.mu_s": 0.36}), cells=8,
                                             duration_s=40e-6), 4.5),
        (DropWeightEvaluator.from_parameters(PARAMS, cells=8, duration_s=40e-6, rtol=1e-7), 4.5),
        (DropWeightEvaluator.from_parameters(PARAMS, cells=8, duration_s=40e-6,
                                             pressure_jump=True), 4.5),
        (a.run, 4.5),
        (Scaled(1.0), 4.5),
    ]
    keys = {canonical(x) for x in [(a, 4.5), *different]}
    assert len(keys) == len(different) + 1
    assert canonical(0.0) != canonical(-0.0) and canonical(1) != canonical(1.0)
    assert canonical(np.float64(0.25)) == canonical(0.25)
    assert canonical(np.arange(3.0)) != canonical(np.arange(3.0).reshape(3, 1))
    assert canonical(functools.partial(Scaled, 2.0)) != canonical(functools.partial(Scaled, 3.0))


def test_a_key_is_the_same_in_another_process():
    code = ("from criteria.dropweight import DropWeightEvaluator; "
            "from pbxmat.parameters import load_parameters; from pbxmat.journal import canonical; "
            "import hashlib; e = DropWeightEvaluator.from_parameters(load_parameters(), cells=8); "
            "print(hashlib.sha256(canonical((e, {'b': 2.5, 'a': None}))).hexdigest())")
    other = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           check=True, cwd=Path(__file__).resolve().parents[1]).stdout.strip()
    import hashlib

    here = DropWeightEvaluator.from_parameters(PARAMS, cells=8)
    assert other == hashlib.sha256(canonical((here, {"a": None, "b": 2.5}))).hexdigest()


@pytest.mark.parametrize("unkeyable", [lambda x: x, object(), {1, 2}, open])
def test_what_a_key_cannot_capture_is_refused(unkeyable):
    if unkeyable is open:  # a builtin function is named by its module: allowed
        assert canonical(open)
        return
    with pytest.raises(TypeError, match="cannot key a journal"):
        canonical(unkeyable)


def test_records_come_back_exactly_and_a_frame_cut_by_a_kill_is_dropped(tmp_path):
    path = tmp_path / JOURNAL_FILE
    journal = Journal.open(path, INPUTS, code="c1")
    values = {journal.key(Scaled(2.0), x): Evaluation(x, True, x / 3, "G", "crack",
                                                      {"points": [{"T": 1 / 7}]})
              for x in (0.1, 0.2, 0.3)}
    for key, value in values.items():
        journal.record(key, value)
    journal.close()
    size = path.stat().st_size
    with open(path, "ab") as f:  # a kill in the middle of the next record
        f.write(b"PBXJ\x40\x00\x00\x00" + b"\x00" * 20)
    again = Journal.open(path, INPUTS, code="c1")
    assert len(again) == 3 and path.stat().st_size == size  # the torn frame is gone
    for key, value in values.items():
        assert again[key] == value and again[key].payload == value.payload
    again.record("k", 1.5)
    again.close()
    assert count_records(path) == 4


def test_another_code_version_or_other_inputs_are_refused_and_the_journal_stays(tmp_path):
    path = tmp_path / JOURNAL_FILE
    journal = Journal.open(path, INPUTS, code="c1")
    journal.record("k", 1.0)
    journal.close()
    with pytest.raises(InputError, match=r"written by another version of the code \(c1, this "
                                         r"is c2\); add --overwrite"):
        Journal.open(path, INPUTS, code="c2")
    with pytest.raises(InputError, match=r"with other inputs \(cells 8, now 9\)"):
        Journal.open(path, {**INPUTS, "cells": 9}, code="c1")
    path.with_name("junk").write_bytes(b"not a journal")
    with pytest.raises(InputError, match="is not a journal"):
        Journal.open(path.with_name("junk"), INPUTS, code="c1")
    assert count_records(path) == 1


def test_memoised_calls_run_each_input_once(tmp_path):
    counted = Counted(str(tmp_path / "calls"))
    journal = Journal.open(tmp_path / JOURNAL_FILE, INPUTS, code="c")
    memo = journal.memoised(counted)
    first = [memo(x) for x in (1.0, 2.0, 1.0)]
    journal.close()
    memo = Journal.open(tmp_path / JOURNAL_FILE, INPUTS, code="c").memoised(counted)
    assert [memo(x) for x in (2.0, 1.0, 3.0)] == [first[1], first[0], memo(3.0)]
    assert counted.calls() == [1.0, 2.0, 3.0]


@pytest.mark.parametrize("workers", [1, 2])
def test_the_executor_computes_only_what_the_journal_lacks_in_any_order(tmp_path, workers):
    """A second search that asks for other velocities in another order (the journal does not
    depend on the algorithm that places the evaluations) reuses every one it shares."""
    counted = Counted(str(tmp_path / "calls"))
    path = tmp_path / JOURNAL_FILE
    with open_executor(None, workers, journal=Journal.open(path, INPUTS, code="c")) as ex:
        first = ex.map(counted, [4.0, 5.0, 6.0])
        failed = list(ex.outcomes(counted, [13.0, 8.0]))
    assert sorted(counted.calls()) == [4.0, 5.0, 6.0, 8.0, 13.0]
    assert failed[0] == Outcome(None, "solver failed at point F: test failure")
    with open_executor(None, workers, journal=Journal.open(path, INPUTS, code="c")) as ex:
        second = ex.map(counted, [6.0, 7.0, 4.0])
        again = list(ex.outcomes(counted, [13.0]))
    assert second == [first[2], Evaluation(7.0, True, 1e-5 * 7.0, "E", "crack"), first[0]]
    assert second[0].payload == first[2].payload
    assert again == failed[:1]  # a recorded failure is an outcome like any other
    assert sorted(counted.calls()) == [4.0, 5.0, 6.0, 7.0, 8.0, 13.0]
