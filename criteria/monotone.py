"""Is the verdict monotone in the impact velocity?  (docs/validation_v3.md, "Non-monotone verdicts")

Bisection on the impact velocity assumes that a velocity above an igniting one ignites too.  The
drop-weight model need not obey that: a faster impact loads and unloads the tablet on another
time line, and a hot spot that runs away at one velocity may quench at a slightly higher one.
:func:`monotonicity` checks the verdicts a search or a sweep has evaluated and reports every
contradiction (a velocity that does not ignite above one that does), the lowest igniting
velocity found and the band in which the verdict is mixed.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any, Protocol


class Verdict(Protocol):
    """What the check needs of an evaluation: its velocity [m/s] and whether it ignited."""

    velocity_m_s: float
    ignited: bool


@dataclass(frozen=True)
class Monotonicity:
    """The verdicts' order in velocity.

    Attributes
    ----------
    monotone : bool
        No velocity that does not ignite lies above one that ignites.
    contradictions : tuple of (float, float)
        For each velocity that does not ignite above an igniting one: (the nearest igniting
        velocity below it, it) [m/s], in increasing order.
    lowest_igniting_m_s : float or None
        The lowest velocity that ignited [m/s] (None if none did).
    mixed_band_m_s : (float, float) or None
        From the lowest igniting velocity to the highest non-igniting one above it [m/s]: where
        the verdict is mixed (None when monotone).
    """

    monotone: bool
    contradictions: tuple[tuple[float, float], ...]
    lowest_igniting_m_s: float | None
    mixed_band_m_s: tuple[float, float] | None

    def as_summary(self) -> dict[str, Any]:
        """JSON-ready: monotone, contradicting_velocities_m_s, lowest_igniting_m_s,
        mixed_band_m_s."""
        return {"monotone": self.monotone,
                "contradicting_velocities_m_s": [list(pair) for pair in self.contradictions],
                "lowest_igniting_m_s": self.lowest_igniting_m_s,
                "mixed_band_m_s": None if self.mixed_band_m_s is None
                else list(self.mixed_band_m_s)}



def describe(summary: dict[str, Any]) -> str:
    """One line for a printed block from the keys of :meth:`Monotonicity.as_summary` in
    ``summary`` ('' when monotone)."""
    if summary["monotone"]:
        return ""
    lo, hi = summary["mixed_band_m_s"]
    pairs = ", ".join(f"{no:.4g} above {go:.4g}"
                      for go, no in summary["contradicting_velocities_m_s"])
    return (f"verdict NOT monotone in velocity: no ignition at {pairs} m/s; mixed band "
            f"{lo:.4g} - {hi:.4g} m/s, lowest igniting velocity found {lo:.4g} m/s "
            "(docs/validation_v3.md, \"Non-monotone verdicts\")")


def monotonicity(evaluations: Iterable[Verdict]) -> Monotonicity:
    """Check the verdicts of ``evaluations`` for a velocity that does not ignite above one that
    does (the module docstring)."""
    points = sorted({(e.velocity_m_s, bool(e.ignited)) for e in evaluations})
    igniting = [v for v, lit in points if lit]
    contradictions = tuple((max(go for go in igniting if go < no), no)
                           for no, lit in points if not lit and igniting and no > igniting[0])
    lowest = igniting[0] if igniting else None
    if not contradictions:
        return Monotonicity(True, (), lowest, None)
    highest_no = max(no for _, no in contradictions)
    return Monotonicity(False, contradictions, lowest, (lowest, highest_no))
