"""A guard for CVODE's one-step loop: a step size that has collapsed stops the run.

scikit-sundae's ``CVODE.solve`` over two times runs CVODE's one-step loop in compiled code, and
that loop has no step limit: a step size that has collapsed (t + h == t; SUNDIALS then only
warns) would spin for ever, every right-hand side at the same time.  Both integrations that
use the loop, the points' mechanics (``pbxmat.point.integrators``) and the hot spots
(``pbxmat.hotspot.conduction``), pass each right-hand side's time through a
:class:`StalledStep`, which raises a SolverError naming the time and the point once more than
``STALL_CALLS`` right-hand sides in a row came at exactly one time (docs/dropweight.md,
"Points integrated together").  A Newton iteration asks a few at one time: at most 5 in a row
in a point that crawls through 21 000 right-hand sides of steps below 1e-15 s and recovers.
"""

from __future__ import annotations

import math

from pbxmat.errors import SolverError

#: right-hand sides in a row at exactly one time [-] beyond which the step has collapsed
STALL_CALLS = 2000


class StalledStep:
    """Counts the right-hand sides in a row at one time; :meth:`check` raises past the limit.

    Parameters
    ----------
    point : str
        What the SolverError names as the point (a point, a list of them, a hot spot).
    variable : str, optional
        The variable the SolverError names.
    """

    def __init__(self, point: str, variable: str | None = None) -> None:
        self.point = point
        self.variable = variable
        self.last_t = -math.inf
        self.calls = 0

    def check(self, t: float) -> None:
        """Record one right-hand side at time t [s]; SolverError once more than
        ``STALL_CALLS`` in a row came at exactly this time."""
        if t != self.last_t:
            self.last_t, self.calls = t, 0
            return
        self.calls += 1
        if self.calls > STALL_CALLS:
            raise SolverError(f"CVODE's step size has collapsed (t + h == t): {STALL_CALLS} "
                              "right-hand sides in a row at this time", time_s=t,
                              point=self.point, variable=self.variable)
