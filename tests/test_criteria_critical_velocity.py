"""Critical velocity by bisection (and trisection) on a synthetic monotone verdict."""

import math
import os
from dataclasses import dataclass

import pytest

from criteria.critical_velocity import Evaluation, critical_velocity, planned_evaluations
from criteria.verdict import PointVerdict, TabletVerdict
from pbxmat.errors import InputError

M = 5.0


@dataclass(frozen=True)
class Threshold:
    """Ignites at and above v_c; ignition earlier at higher speed.  Picklable (module level)."""

    v_c: float = 4.3

    def __call__(self, v: float) -> Evaluation:
        ignited = v >= self.v_c
        return Evaluation(v, ignited, 3.5e-4 / v if ignited else None,
                          "F" if ignited else None, "crack" if ignited else None,
                          {"pid": os.getpid()})


class Counting:
    def __init__(self, f):
        self.f, self.calls = f, []

    def __call__(self, v):
        self.calls.append(v)
        return self.f(v)


@pytest.mark.parametrize("low, high, tol, v_c", [(1.0, 12.0, 0.05, 4.3), (2.0, 9.0, 0.01, 8.99),
                                                 (3.0, 5.0, 0.3, 3.01), (1.0, 12.0, 11.5, 7.0)])
def test_bisection_recovers_threshold_with_theoretical_evaluation_count(low, high, tol, v_c):
    ev = Counting(Threshold(v_c))
    r = critical_velocity(ev, low, high, tol, M, progress=False)
    assert r.low_m_s < v_c <= r.high_m_s
    assert r.high_m_s - r.low_m_s <= tol
    assert abs(r.critical_velocity_m_s - v_c) <= tol / 2
    # every midpoint, and an end only where no midpoint's verdict stands in for it (both ends
    # when the bracket is within tol from the start)
    midpoints = max(math.ceil(math.log2((high - low) / tol)), 0)
    sides = {e.ignited for e in r.evaluations if low < e.velocity_m_s < high}
    expected = midpoints + 2 - len(sides)
    assert len(ev.calls) == expected == r.n_evaluated == len(r.evaluations)
    assert planned_evaluations(low, high, tol) == midpoints + (1 if midpoints else 2)
    assert {low, high} & set(ev.calls) == {e for e, lit in ((low, False), (high, True))
                                           if lit not in sides}
    assert [e.velocity_m_s for e in r.evaluations] == ev.calls  # the log is in evaluation order


def test_each_evaluation_is_the_midpoint_of_the_current_bracket():
    r = critical_velocity(Threshold(4.3), 1.0, 12.0, 0.05, M, progress=False)
    lo, hi = 1.0, 12.0
    assert r.evaluations[0].velocity_m_s == 6.5 and r.evaluations[0].ignited
    assert lo not in {e.velocity_m_s for e in r.evaluations}  # 3.75 stands in for it
    for e in r.evaluations:
        assert e.velocity_m_s == 0.5 * (lo + hi)
        lo, hi = (lo, e.velocity_m_s) if e.ignited else (e.velocity_m_s, hi)
    assert (lo, hi) == (r.low_m_s, r.high_m_s)


def test_energy_and_drop_height_at_both_ends_are_exact():
    r = critical_velocity(Threshold(4.3), 1.0, 12.0, 0.05, M, progress=False)
    assert r.EK_low_J == 0.5 * M * r.low_m_s**2 and r.EK_high_J == 0.5 * M * r.high_m_s**2
    assert r.drop_height_low_m == r.low_m_s**2 / (2 * 9.80665)
    assert r.drop_height_high_m == r.high_m_s**2 / (2 * 9.80665)
    assert r.critical_velocity_m_s == 0.5 * (r.low_m_s + r.high_m_s)
    assert (r.first_ignition_point, r.mechanism) == ("F", "crack")
    s = r.as_summary()
    assert s["bracket_m_s"] == [r.low_m_s, r.high_m_s] and s["EK_J"] == [r.EK_low_J, r.EK_high_J]
    assert len(s["evaluations"]) == len(r.evaluations)


def test_bracket_errors_are_one_clear_line_and_stop_the_search():
    ev = Counting(lambda v: Evaluation(v, True, 81e-6, "F", "crack"))
    with pytest.raises(InputError) as err:
        critical_velocity(ev, 6.0, 12.0, 0.05, M, progress=False)
    assert str(err.value) == "low = 6 m/s ignites (first at F, 81 us): lower the bracket"
    # every midpoint ignites, so the bracket closes in on low, which is evaluated last
    assert ev.calls[0] == 9.0 and ev.calls[-1] == 6.0 and ev.calls[-2] - 6.0 <= 0.05
    ev = Counting(Threshold(4.3))
    with pytest.raises(InputError, match=r"^high = 4 m/s does not ignite: raise the bracket$"):
        critical_velocity(ev, 1.0, 4.0, 0.05, M, progress=False)
    assert ev.calls[0] == 2.5 and ev.calls[-1] == 4.0 and 4.0 - ev.calls[-2] <= 0.05


def test_bracket_error_with_two_workers_comes_in_the_second_round():
    r = None
    with pytest.raises(InputError, match=r"^low = 6 m/s ignites"):
        r = critical_velocity(Threshold(1.0), 6.0, 12.0, 0.05, M, workers=2, progress=False)
    assert r is None
    with pytest.raises(InputError, match=r"^high = 12 m/s does not ignite"):
        critical_velocity(Threshold(20.0), 6.0, 12.0, 0.05, M, workers=2, progress=False)


@pytest.mark.parametrize("low, high, tol, match", [(5.0, 5.0, 0.05, "below high"),
                                                   (6.0, 5.0, 0.05, "below high"),
                                                   (1.0, 5.0, 0.0, "tol"),
                                                   (-1.0, 5.0, 0.1, "low"),
                                                   (1.0, math.inf, 0.1, "high")])
def test_invalid_bracket_or_tolerance(low, high, tol, match):
    ev = Counting(Threshold())
    with pytest.raises(InputError, match=match):
        critical_velocity(ev, low, high, tol, M, progress=False)
    assert ev.calls == []


def test_evaluate_answering_another_velocity_is_refused():
    with pytest.raises(InputError, match="must return the Evaluation"):
        critical_velocity(lambda v: Threshold()(v + 1.0), 1.0, 12.0, 0.05, M, progress=False)


def test_cache_reuses_known_velocities():
    cache = {}
    first = critical_velocity(Threshold(4.3), 1.0, 12.0, 0.1, M, progress=False, cache=cache)
    ev = Counting(Threshold(4.3))
    again = critical_velocity(ev, 1.0, 12.0, 0.1, M, progress=False, cache=cache)
    assert ev.calls == [] and again.n_evaluated == 0
    assert again.evaluations == first.evaluations
    assert (again.low_m_s, again.high_m_s) == (first.low_m_s, first.high_m_s)
    finer = critical_velocity(ev, 1.0, 12.0, 0.01, M, progress=False, cache=cache)
    fresh = Counting(Threshold(4.3))
    critical_velocity(fresh, 1.0, 12.0, 0.01, M, progress=False)
    known = {e.velocity_m_s for e in first.evaluations}
    assert ev.calls == [v for v in fresh.calls if v not in known] and len(ev.calls) > 0
    assert abs(finer.critical_velocity_m_s - 4.3) <= 0.005


def test_progress_bar_on_stderr_and_silent_when_off(capsys):
    critical_velocity(Threshold(4.3), 1.0, 12.0, 0.05, M)
    err = capsys.readouterr().err
    # not a terminal: one line per event (pbxmat.progress)
    lines = err.splitlines()
    assert lines[0] == "critical velocity 0/9: evaluating v = 6.5 m/s"
    assert lines[-1].startswith("critical velocity 8/8: v = ") and err.endswith("\n")
    critical_velocity(Threshold(4.3), 1.0, 12.0, 0.05, M, progress=False)
    assert capsys.readouterr() == ("", "")


def _rounds(evaluations, low, high, workers):
    """Replay a search's log round by round: each round's velocities must be the bracket's
    equally spaced interior points while it is wider than tol, then the ends not evaluated yet;
    returns the rounds and the final bracket."""
    lo, hi, known, rounds, i = low, high, set(), [], 0
    while hi - lo > 0.05 or not {lo, hi} <= known:
        ends = [v for v in (lo, hi) if v not in known] if hi - lo <= 0.05 else []
        n_in = workers if hi - lo > 0.05 else 0
        want = ends + [lo + j * (hi - lo) / (n_in + 1) for j in range(1, n_in + 1)]
        got = evaluations[i:i + len(want)]
        assert [e.velocity_m_s for e in got] == want
        known |= set(want)
        i += len(want)
        pts = [(lo, False)] + [(e.velocity_m_s, e.ignited) for e in got[len(ends):]] + [(hi, True)]
        j = next(k for k, (_, lit) in enumerate(pts) if lit)
        lo, hi = pts[j - 1][0], pts[j][0]
        rounds.append(want)
    assert i == len(evaluations)
    return rounds, (lo, hi)


@pytest.mark.parametrize("v_c, n_expected", [(6.5, 10), (4.3, 10), (11.99, 11)])
def test_trisection_with_two_workers_is_deterministic_and_correct(v_c, n_expected):
    runs = [critical_velocity(Threshold(v_c), 1.0, 12.0, 0.05, M, workers=2, progress=False)
            for _ in range(2)]
    r = runs[0]
    assert runs[0] == runs[1]
    assert all(e.payload["pid"] != os.getpid() for e in r.evaluations)  # ran in the pool
    assert r.low_m_s < v_c <= r.high_m_s and r.high_m_s - r.low_m_s <= 0.05
    assert r.n_evaluated == n_expected <= planned_evaluations(1.0, 12.0, 0.05, workers=2) == 11
    rounds, bracket = _rounds(r.evaluations, 1.0, 12.0, 2)
    assert bracket == (r.low_m_s, r.high_m_s)
    # ceil(log3(11 / 0.05)) = 5 rounds of two, and an end only where no interior verdict
    # stands in for it: 12 m/s for a threshold above every interior point
    assert [len(x) for x in rounds] == [2] * 5 + ([1] if v_c == 11.99 else [])
    velocities = {e.velocity_m_s for e in r.evaluations}
    assert (1.0 in velocities, 12.0 in velocities) == (False, v_c == 11.99)


def test_evaluation_from_tablet_verdict():
    pv = PointVerdict("E", True, 7e-5, 640.0, 7.2e-5, "wall")
    ev = Evaluation.from_verdict(6.3, TabletVerdict(True, 7e-5, "E", "wall", (pv,)), {"k": 1})
    assert ev == Evaluation(6.3, True, 7e-5, "E", "wall")
    assert ev.payload == {"k": 1}
    assert ev.describe() == "ignites (first at E, 70 us)"


@pytest.mark.parametrize("workers", [1, 2, 3])
def test_planned_evaluations_bound_every_search_and_are_reached(workers):
    """Brute force over thresholds across the bracket: no search makes more evaluations than
    ``planned_evaluations`` (the progress bar's first total) and some make exactly that many."""
    plan = planned_evaluations(1.0, 12.0, 0.05, workers)
    counts = [critical_velocity(Threshold(v_c), 1.0, 12.0, 0.05, M, workers=workers,
                                progress=False).n_evaluated
              for v_c in (1.01, 3.2, 5.5, 6.5, 8.0, 10.4, 11.99)]
    assert max(counts) == plan
    assert min(counts) == plan - 1  # the interior verdicts stand in for both ends
