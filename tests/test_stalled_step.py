"""The collapsed-step guard of CVODE's one-step loop (pbxmat.stalled_step): the right-hand
sides of both integrations that run the loop, the points' mechanics and the hot spots, pass
their time through it (docs/dropweight.md, "Points integrated together")."""

from __future__ import annotations

import numpy as np
import pytest

from pbxmat.errors import SolverError
from pbxmat.stalled_step import STALL_CALLS, StalledStep


def test_a_time_that_moves_never_stops_and_a_stuck_one_does():
    """More than STALL_CALLS right-hand sides in a row at exactly one time (t + h == t) raise a
    SolverError naming the time, the point and the variable; a time that moves, however
    little, never does."""
    guard = StalledStep("E (crack)", variable="T")
    t = 1e-6
    for k in range(3 * STALL_CALLS):  # a crawl: steps of one ulp, back and forth
        guard.check(np.nextafter(t, 1.0) if k % 2 else t)
    for _ in range(STALL_CALLS + 1):  # stuck at t, as a step of t + h == t is
        guard.check(t)
    with pytest.raises(SolverError, match="step size has collapsed") as err:
        guard.check(t)
    assert (err.value.time_s, err.value.point, err.value.variable) == (t, "E (crack)", "T")
