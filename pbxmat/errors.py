"""Exceptions of pbxmat.

Every error a user can cause carries one line that names the field and what is allowed; the
command-line interface prints that line and exits non-zero, without a traceback.
"""

from __future__ import annotations

import math


class PbxmatError(Exception):
    """Base class: an error whose message is a single line meant for the user."""


class InputError(PbxmatError, ValueError):
    """Bad input: a parameter, an option, a loading path or a data file."""


def require_positive(name: str, value: float, unit: str, what: str = "") -> None:
    """Raise InputError "[what ]name = value unit: allowed 0 < name < inf" unless value is a
    finite number above zero."""
    if not (math.isfinite(value) and value > 0.0):
        label = f"{what} {name}" if what else name
        raise InputError(f"{label} = {value!r} {unit}: allowed 0 < {name} < inf")


class RunInterrupted(KeyboardInterrupt):
    """The run stopped before its end: Ctrl-C, SIGTERM or SIGHUP, or a lost worker process.

    A KeyboardInterrupt, so that everything that stops at once on Ctrl-C (the worker pools, the
    output directory) stops the same way.  Its message is the one line for the user: what
    stopped the run and, when finished evaluations were kept (:mod:`pbxmat.journal`), how to
    resume it.  The command line exits with status 130.
    """


class SolverError(PbxmatError, RuntimeError):
    """An integrator failed. The message says where (time, point, variable) and why.

    Attributes
    ----------
    time_s : float or None
        Time of the failure [s].
    point : str or None
        Which material point or sub-model failed.
    variable : str or None
        The state variable that went bad, when known.
    """

    def __init__(
        self,
        why: str,
        *,
        time_s: float | None = None,
        point: str | None = None,
        variable: str | None = None,
    ) -> None:
        self.why = why
        self.time_s = time_s
        self.point = point
        self.variable = variable
        where = []
        if point is not None:
            where.append(f"point {point}")
        if time_s is not None:
            where.append(f"t = {time_s:.6g} s")
        if variable is not None:
            where.append(f"variable {variable}")
        prefix = "solver failed" + (" at " + ", ".join(where) if where else "")
        super().__init__(f"{prefix}: {why}")

    def __reduce__(self) -> tuple:
        # keyword-only fields: rebuilt whole when the error crosses a process pool
        return (_rebuild_solver_error, (self.why, self.time_s, self.point, self.variable))

    def with_context(self, context: str) -> SolverError:
        """The same failure with ``context`` (e.g. the impact velocity) appended to its why."""
        return SolverError(f"{self.why} ({context})", time_s=self.time_s, point=self.point,
                           variable=self.variable)


def _rebuild_solver_error(why: str, time_s: float | None, point: str | None,
                          variable: str | None) -> SolverError:
    return SolverError(why, time_s=time_s, point=point, variable=variable)
