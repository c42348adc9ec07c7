"""Time integration of one or several material points along their loading paths.

Solver contract
---------------
The state of each point obeys y' = F(t, y), where F is ``MaterialModel.rates`` at the strain
rate D that ``pbxmat.point.control.solve_strain_rate`` finds for the imposed components (with a
Baumgarte relaxation of the imposed values over ``drift_time``).  Mixed control is thus an ODE,
not a DAE: CVODE (BDF) integrates it in every control mode.  Several points are integrated
together as one block-diagonal system (band solver, bandwidth = one point's state size), which
the drop-weight model uses for its seven monitored points.

- ``method="cvode"``: scikit-sundae CVODE, BDF, relative tolerance ``rtol`` (default 1e-6) and
  the per-variable absolute tolerances of ``MaterialModel.absolute_tolerance`` scaled by
  rtol / 1e-6 (the lagged rate's on the path's strain-rate scale); the integrator stops at
  every node of a linear path (where the imposed rate jumps) and starts afresh there.  Each
  span between stops is one compiled call of CVODE's one-step loop (scikit-sundae's ``solve``
  over two times), the outputs read off its internal steps (``pbxmat.step_interpolation``).  The
  Jacobian is a forward difference quotient taken in one vectorised evaluation: every point's
  state is perturbed in each slot at once and the control is solved for all the perturbed
  states together (``_BatchRHS.jacobian``), so a Jacobian costs about as much as two
  right-hand sides instead of one per state variable.  A point whose true porosity falls
  onto its floor f_min stops the span there (CVODE's root finding) and is held on it from then
  on (``PorosityFloor``).  A step that fails CVODE's error or Newton test too often, after an
  accepted step, starts CVODE afresh from the last accepted step (``RESTARTABLE``).
- ``method="explicit"``: Heun's method (explicit, second order) with the fixed step ``dt``
  (default 5 ns, the source paper's step): the accuracy reference of the benchmarks and tests.

Failures raise ``SolverError`` with the time, the point and the variable.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import sksundae as sun
from numba import njit

from pbxmat.array_copy import copy_vector
from pbxmat.errors import InputError, SolverError
from pbxmat.kernel_cache import cvode_state, internal, specialised
from pbxmat.kernel_status import OK
from pbxmat.material.model import (
    Info,
    MaterialConstants,
    MaterialModel,
    lagged_rate_jacobian_row,
)
from pbxmat.material.state import INFO_SIZE, S_C, S_FC, S_RHO, S_TB, STATE_LAYOUT, STATE_SIZE
from pbxmat.point.control import raise_control_failure, solve_point
from pbxmat.point.loading import LoadingPath, PathArrays, PathBatch, imposed_values
from pbxmat.scratch import local_vector
from pbxmat.stalled_step import StalledStep
from pbxmat.step_interpolation import between_steps
from pbxmat.sundials_output import counted

DEFAULT_RTOL = 1e-6
DEFAULT_DT_EXPLICIT = 5e-9
DEFAULT_DRIFT_TIME = 1e-6
#: relative increment of the difference-quotient Jacobian, applied to max(|y|, atol / rtol): of
#: the order of the square root of the double-precision epsilon (the control solve, exact for
#: the affine stress rate, leaves round-off; its tolerance CONTROL_RTOL = 1e-12 lies below the
#: increment), and far below the band the overstress law flows in,
#: C_JC ln(1 + eps_p_dot / eps_dot0) of the flow stress (5e-6 of it at 1e-3 1/s), which a
#: difference quotient across the yield surface's kink must not straddle (docs/model.md
#: appendix A)
JACOBIAN_INCREMENT = 1e-8
METHODS = ("cvode", "explicit")
#: the state's slots that no rate reads, integrals kept for the outputs: a perturbation of one
#: changes no rate bit, so its Jacobian column is zero and ``batch_jacobian`` skips it (a test
#: perturbs each and finds every rate unchanged, bit for bit)
UNREAD_SLOTS = ("plastic_strain", "lam_a", "T_mech", "W_work", "W_ve", "W_p", "W_cr",
                "W_cr_work", "W_fric", "face_heat")
_UNREAD = np.zeros(STATE_SIZE, dtype=np.bool_)
for _name in UNREAD_SLOTS:
    _UNREAD[STATE_LAYOUT[_name]] = True


@dataclass
class MechanicsSolution:
    """States at the output times.

    t : (n_out,) [s]; y : (n_points, n_out, size); D : (n_points, n_out, 6) strain rate [1/s]
    stats : nfev (right-hand-side calls), njev (Jacobian evaluations, CVODE only), steps
    (explicit only), wall_time_s, method, rtol / dt
    t_steps, y_steps : with ``integrate(record_steps=True)`` and CVODE, the times (n_steps,)
    [s] and states (n_points, n_steps, size) at the start and at the end of every internal
    step (a stop ends one); else None
    """

    t: np.ndarray
    y: np.ndarray
    D: np.ndarray
    stats: dict = field(default_factory=dict)
    t_steps: np.ndarray | None = None
    y_steps: np.ndarray | None = None


@internal
def _traction_targets(y: np.ndarray, g: np.ndarray, g_dot: np.ndarray, traction: np.ndarray,
                      a_cr: float, g_out: np.ndarray, g_dot_out: np.ndarray) -> None:
    """The imposed values and rates (6,) of one point: traction rows scaled by its intact share
    1 - d_cr (the rate term -d_cr_dot g is left to the Baumgarte relaxation)."""
    x = (y[S_C] / a_cr) ** 3
    share = 1.0 - x / (1.0 + x)
    for k in range(6):
        f = share if traction[k] else 1.0
        g_out[k] = f * g[k]
        g_dot_out[k] = f * g_dot[k]


@njit(cache=True)
def range_violation(y: np.ndarray, f_c_slack: float) -> int:
    """The first slot of the state y (STATE_SIZE,) outside the range the model is defined in
    (docs/model.md sections 1-6: T_b, c and rho positive, 0 <= f_c < 1, f_c allowed to undershoot
    0 by the integration's own absolute tolerance ``f_c_slack``: a dense matrix at f_c = 0
    carries round-off of the corrector's linear solves, about 1e-21), or -1."""
    if not y[S_TB] > 0.0:
        return S_TB
    if not y[S_C] > 0.0:
        return S_C
    if not y[S_RHO] > 0.0:
        return S_RHO
    if not -f_c_slack <= y[S_FC] < 1.0:
        return S_FC
    return -1


@njit(cache=True)
def batch_rates(t: float, left: bool, paths: PathArrays, y: np.ndarray, yp: np.ndarray,
                A: np.ndarray, B: np.ndarray, traction: np.ndarray, drift_time: float,
                burning: np.ndarray, K: MaterialConstants, D: np.ndarray, info: np.ndarray,
                g: np.ndarray, g_dot: np.ndarray,
                f_c_slack: float) -> tuple[int, int, int, float, float]:
    """Right-hand side yp at time t [s] of n points (flat vectors of n * STATE_SIZE) on their
    paths (``imposed_values`` with ``left``, into the scratch g, g_dot (n, 6)): each point's
    control solved from its last strain rate D (n, 6), updated in place; ``info``
    (n, INFO_SIZE) gets the points' derived quantities.  A trial state outside the model's range
    (``range_violation`` with ``f_c_slack``) gets not-a-number rates: CVODE then fails its Newton
    iteration and retries with a shorter step, instead of solving the control at a state the
    model is not defined at (a crack radius below zero, whose damage has no meaning).
    Returns the first failed point (or -1), its status and component, as
    ``pbxmat.point.control.solve_rows``."""
    imposed_values(t, left, paths, g, g_dot)
    size = STATE_SIZE
    gi = local_vector(6)
    gdi = local_vector(6)
    # each point's state copied out of CVODE's read-only vector: the point solve and the
    # material kernels then see writable arrays only, as from the Jacobian and the column, and
    # are compiled once instead of once more for read-only ones
    yi = local_vector(STATE_SIZE)
    for i in range(D.shape[0]):
        copy_vector(yi, y[i * size:(i + 1) * size])
        if range_violation(yi, f_c_slack) >= 0:
            yp[i * size:(i + 1) * size] = np.nan
            continue
        _traction_targets(yi, g[i], g_dot[i], traction[i], K.a_cr, gi, gdi)
        status, comp, _, r, rel = solve_point(yi, D[i], A[i], B[i], gdi, gi, drift_time,
                                              burning[i], K, info[i], yp[i * size:(i + 1) * size])
        if status:
            return i, status, comp, r, rel
    return -1, OK, 0, 0.0, 0.0


@njit(cache=True)
def batch_jacobian(t: float, left: bool, paths: PathArrays, y: np.ndarray, JJ: np.ndarray,
                   A: np.ndarray, B: np.ndarray, traction: np.ndarray, drift_time: float,
                   burning: np.ndarray, K: MaterialConstants, D: np.ndarray,
                   typical: np.ndarray, increment: float, g: np.ndarray,
                   g_dot: np.ndarray, f_c_slack: float) -> tuple[int, int, int, float, float]:
    """Block-diagonal difference-quotient Jacobian JJ[i, j] = dyp_i / dy_j of ``batch_rates``.

    Each point's state and its STATE_SIZE perturbed copies (slot j moved by
    increment * max(|y_j|, typical_j)) are solved from the point's current strain rate; the
    unperturbed rates come from the same start, so that the difference sees no control
    round-off of another start.  The columns of ``UNREAD_SLOTS`` are left zero without a
    solve (their difference is exactly zero).  A perturbation that would leave the model's
    range is taken the other way, and that of a porosity f_c on its floor f_min backward (above
    the floor the collapse runs at a finite rate, which a difference quotient across that corner
    would put into the Jacobian of a point held on the floor, ``PorosityFloor``); the block of a
    state outside the range is zero (its rates are not-a-number, ``batch_rates``, so the Newton
    iteration fails there and CVODE retries with a shorter step and a new Jacobian; a
    not-a-number block would poison every retry that reuses it).  The row of the lagged rate is
    the chain rule through the strain rows (``pbxmat.material.model.lagged_rate_jacobian_row``)."""
    imposed_values(t, left, paths, g, g_dot)
    size = STATE_SIZE
    JJ[:, :] = 0.0
    gi = local_vector(6)
    gdi = local_vector(6)
    info = local_vector(INFO_SIZE)
    F0 = local_vector(STATE_SIZE)
    F = local_vector(STATE_SIZE)
    Dj = local_vector(6)
    for i in range(D.shape[0]):
        yi = y[i * size:(i + 1) * size]
        if range_violation(yi, f_c_slack) >= 0:
            continue  # a zero block: CVODE's Newton iteration fails on the rates and retries
        yj = yi.copy()
        for j in range(-1, size):
            if j >= 0 and _UNREAD[j]:
                continue
            h = 0.0
            if j >= 0:
                h = increment * max(abs(yi[j]), typical[j])
                if j == S_FC and yi[j] <= K.f_min:
                    h = -h  # a porosity on its floor stays there: the side it is held on
                yj[j] = yi[j] + h
                if range_violation(yj, f_c_slack) >= 0:  # difference backward at the boundary
                    h = -h
                    yj[j] = yi[j] + h
            _traction_targets(yj, g[i], g_dot[i], traction[i], K.a_cr, gi, gdi)
            copy_vector(Dj, D[i])
            status, comp, _, r, rel = solve_point(yj, Dj, A[i], B[i], gdi, gi, drift_time,
                                                  burning[i], K, info, F0 if j < 0 else F)
            if status:
                return i, status, comp, r, rel
            if j >= 0:
                yj[j] = yi[j]
                for row in range(size):
                    JJ[i * size + row, i * size + j] = (F[row] - F0[row]) / h
        lagged_rate_jacobian_row(JJ, i * size, F0, K)
    return -1, OK, 0, 0.0, 0.0


class _BatchRHS:
    """Right-hand side of n points on their paths (one flat vector of n * size), on the
    compiled kernels ``batch_rates`` and ``batch_jacobian``."""

    def __init__(self, model: MaterialModel, paths: list[LoadingPath], burning: np.ndarray,
                 drift_time: float, typical: np.ndarray, f_c_slack: float,
                 names: list[str] | None = None) -> None:
        self.model = model
        self.constants = model.constants
        self.n = len(paths)
        self.size = model.layout.size
        coeff = [p.coefficients() for p in paths]
        self.a = np.array([c[0] for c in coeff])
        self.b = np.array([c[1] for c in coeff])
        self.burning = np.asarray(burning, dtype=bool)
        self.drift_time = drift_time
        #: (n, 6) rows imposed as traction: target scaled by the point's intact share 1 - d_cr
        self.traction = np.array([p.traction_rows() for p in paths])
        self.D = np.zeros((self.n, 6))
        self.info = np.zeros((self.n, INFO_SIZE))
        #: end of the span being integrated [s] (``PathBatch.target``; None: right-continuous)
        self.stop: float | None = None
        self.nfev = 0
        self.njev = 0
        #: (size,) the state's scale for the Jacobian increments (atol / rtol)
        self.typical = typical
        self.names = names or [f"point {i}" for i in range(self.n)]
        self.stalled = StalledStep(", ".join(self.names))
        self.paths = PathBatch(paths).arrays
        g, g_dot = np.empty((self.n, 6)), np.empty((self.n, 6))  # the kernels' scratch
        self._rate_args = (self.a, self.b, self.traction, self.drift_time, self.burning,
                           self.constants, self.D, self.info, g, g_dot, f_c_slack)
        self._jacobian_args = (self.a, self.b, self.traction, self.drift_time, self.burning,
                               self.constants, self.D, self.typical, JACOBIAN_INCREMENT, g,
                               g_dot, f_c_slack)
        # the kernels specialised to CVODE's arguments (its state read-only, the output and
        # the Jacobian writable), skipping numba's type dispatch on every call
        state = cvode_state(self.n * self.size)
        self._cvode_rates = specialised(batch_rates, 0.0, False, self.paths, state,
                                        np.zeros(self.n * self.size), *self._rate_args)
        self._cvode_jacobian = specialised(batch_jacobian, 0.0, False, self.paths, state,
                                           np.zeros((self.n * self.size,) * 2),
                                           *self._jacobian_args)

    def _raise(self, t: float, row: int, status: int, component: int, res: float,
               rel: float) -> None:
        raise_control_failure(row, status, component, res, rel, point=self.names[row],
                              time_s=t)

    def _left(self, t: float) -> bool:
        return self.stop is not None and t >= self.stop

    def evaluate(self, t: float, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, Info]:
        """Strain rates (n, 6), state rates (n, size) and derived quantities at (t, y)."""
        yp = np.empty(self.n * self.size)
        state = np.array(y, dtype=float)  # read-only, as CVODE passes it: one specialisation
        state.setflags(write=False)
        row, status, comp, res, rel = self._cvode_rates(t, self._left(t), self.paths, state, yp,
                                                        *self._rate_args)
        if row >= 0:
            self._raise(t, row, status, comp, res, rel)
        return self.D.copy(), yp.reshape(self.n, self.size), Info(self.info.copy())

    def __call__(self, t: float, y: np.ndarray, yp: np.ndarray) -> None:
        self.nfev += 1
        self.stalled.check(t)
        row, status, comp, res, rel = self._cvode_rates(t, self._left(t), self.paths, y, yp,
                                                        *self._rate_args)
        if row >= 0:
            self._raise(t, row, status, comp, res, rel)

    def jacobian(self, t: float, y: np.ndarray, yp: np.ndarray, JJ: np.ndarray) -> None:
        """Block-diagonal difference-quotient Jacobian (CVODE jacfn; ``batch_jacobian``)."""
        self.njev += 1
        row, status, comp, res, rel = self._cvode_jacobian(t, self._left(t), self.paths, y, JJ,
                                                           *self._jacobian_args)
        if row >= 0:
            self._raise(t, row, status, comp, res, rel)


def _check_finite(y: np.ndarray, t: float, model: MaterialModel, names: list[str]) -> None:
    Y = y.reshape(len(names), model.layout.size)
    bad = ~np.isfinite(Y)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise SolverError("state became non-finite", time_s=t, point=names[i],
                          variable=model.layout.names_of_index()[j])


#: a small-strain material point beyond this strain magnitude has failed (the imposed
#: stresses cannot be carried): the run stops with a SolverError instead of diverging.  The
#: drop-weight wall points shear plastically to about 1.0 at 12 m/s and stay there
#: (docs/dropweight.md), which the guard lets through; the small-strain kinematics are then
#: only qualitative
MAX_STRAIN = 2.0


def _check_admissible(Y: np.ndarray, t: float, model: MaterialModel, names: list[str],
                      f_c_slack: float) -> None:
    """States outside the model's range (``range_violation``, f_c allowed ``f_c_slack`` below
    zero) raise a SolverError."""
    for i in range(Y.shape[0]):
        slot = range_violation(Y[i], f_c_slack)
        if slot >= 0:
            var = model.layout.names_of_index()[slot]
            raise SolverError(f"{var} = {Y[i, slot]:.6g} left its physical range (the "
                              "integration has become unstable)", time_s=t, point=names[i],
                              variable=var)
    strain = np.abs(model.strain(Y)).max(axis=1)
    bad = np.nonzero(strain > MAX_STRAIN)[0]
    if bad.size:
        i = int(bad[0])
        raise SolverError(f"strain magnitude {strain[i]:.3g} exceeds {MAX_STRAIN:g}: the point "
                          "cannot carry its imposed stresses (check that imposed shear stays "
                          "below the matrix shear strength)", time_s=t, point=names[i],
                          variable="strain")


#: CVODE's flags of a step that failed its local error test (CV_ERR_FAILURE) or its Newton
#: iteration (CV_CONV_FAILURE) too often: at a discontinuity of the right-hand side that no root
#: function locates (a switch of the model's regime), the multistep history reaches across the
#: switch and every shorter step fails its error test again; a fresh start from the last
#: accepted step (order 1, its own first step) has no history across it.  A restart needs an
#: accepted step since the last one, so the count bounds the work of a run that cannot go on
RESTARTABLE = (-3, -4)
RESTARTS = 20


class _Steps(NamedTuple):
    """The times (m,) [s] and flat states (m, n * size) at CVODE's internal steps of a span, and
    how often CVODE started afresh in it after a failed step (``RESTARTABLE``)."""

    t: np.ndarray
    y: np.ndarray
    restarts: int


class PorosityFloor:
    """CVODE's event function of n points: f_c - f_min of each point whose true porosity lies
    above its floor, a root where it falls onto it (direction -1, terminal).

    Under a confinement above the collapse pressure a weak matrix's f_c falls onto its floor at
    a finite rate, which is zero once it is there (``pbxmat.material.porosity``): a step across
    that corner would carry f_c below the floor by CVODE's tolerance, so the span stops at the
    root and goes on with f_c just below f_min (``hold``: by ``margin``, a thousandth of f_c's
    absolute tolerance, so that the corrector's rounding cannot lift it back above the floor,
    where at 400 MPa the collapse runs at 7e18 1/s per unit of porosity).  A point on its
    floor stays there (the collapsible porosity f_c - f_min is zero, so its plastic flow has
    no volume change, docs/model.md section 4), and its event is off from then on (1), as it
    is for a point that starts there: the round-off of a dense matrix's f_c = 0 would
    otherwise give roots without end (docs/model.md appendix A, "The porosity floor")."""

    def __init__(self, y0: np.ndarray, f_min: float, margin: float) -> None:
        self.f_min = f_min
        self.margin = margin
        self.slots = np.arange(y0.shape[0]) * STATE_SIZE + S_FC
        self.held = y0[:, S_FC] <= f_min
        self.terminal = [True] * y0.shape[0]
        self.direction = [-1] * y0.shape[0]

    def __call__(self, t: float, y: np.ndarray, g: np.ndarray) -> None:
        g[:] = np.where(self.held, 1.0, y[self.slots] - self.f_min)

    def hold(self, y: np.ndarray, points: np.ndarray) -> None:
        """Set f_c of ``points`` in the flat state y onto the floor and turn their events off."""
        y[self.slots[points]] = self.f_min - self.margin
        self.held[points] = True


def _cvode_span(solver: sun.cvode.CVODE, t0: float, y0: np.ndarray, stop: float,
               model: MaterialModel, names: list[str], floor: PorosityFloor) -> _Steps:
    """CVODE from a fresh start at (t0, y0) to ``stop``, the states at every internal step
    (scikit-sundae's compiled one-step loop, ``solve`` over two times); at a root of the
    porosity ``floor`` the points whose f_c reached it are held there and CVODE starts afresh.
    A failure of CVODE's error or convergence test after at least one accepted step starts
    CVODE afresh from its last accepted step (at most ``RESTARTS`` times in a span, docs/model.md
    appendix A, "Choice: a fresh start after a failed error test"); any other failure raises
    SolverError with where and why."""
    t_parts, y_parts = [], []
    restarts = 0
    while True:  # each root holds one more point (else SolverError): at most n roots
        res = solver.solve(np.array([t0, stop]), y0)
        if not res.success:
            reached = res.t[:-1]  # the failed call's own time is not set on every failure
            _check_finite(np.asarray(res.y[-1]), float(reached[-1]), model, names)
            if (res.status in RESTARTABLE and restarts < RESTARTS
                    and float(reached[-1]) > t0):
                restarts += 1  # the accepted steps stand; the failed one is not in res
                t_parts.append(reached)
                y_parts.append(res.y[:-1])
                t0, y0 = float(reached[-1]), np.array(res.y[-2], dtype=float)
                continue
            raise SolverError(f"CVODE: {res.message}", time_s=float(reached[-1]),
                              point=", ".join(names))
        if res.status != 2:  # no root: the span is done
            t_parts.append(res.t)
            y_parts.append(res.y)
            break
        t0, y0 = float(res.t[-1]), np.array(res.y[-1], dtype=float)
        fired = np.nonzero(np.asarray(res.i_events)[-1])[0]
        if fired.size == 0 or floor.held[fired].any():
            raise SolverError("CVODE reported a root of the porosity floor at no point above it",
                              time_s=t0, point=", ".join(names), variable="f_c")
        floor.hold(y0, fired)
        t_parts.append(res.t[:-1])
        y_parts.append(res.y[:-1])
        if t0 >= stop:
            t_parts.append(np.array([t0]))
            y_parts.append(y0[None, :])
            break
    t, y = np.concatenate(t_parts), np.concatenate(y_parts)
    later = np.append(t[1:] > t[:-1], True)  # a root at a step's time: the state held there
    return _Steps(t[later], y[later], restarts)


@counted  # SUNDIALS' messages off stdout, counted in stats["sundials_warnings"]
def integrate(model: MaterialModel, paths: list[LoadingPath], t_out: np.ndarray, *,
              method: str = "cvode", rtol: float = DEFAULT_RTOL, dt: float = DEFAULT_DT_EXPLICIT,
              drift_time: float = DEFAULT_DRIFT_TIME, y0: np.ndarray | None = None,
              burning: np.ndarray | None = None, names: list[str] | None = None,
              max_num_steps: int = 20_000, record_steps: bool = False) -> MechanicsSolution:
    """Integrate the points along their paths and return the states at ``t_out``.

    Parameters
    ----------
    model : the material model (shared by all points)
    paths : one loading path per point
    t_out : (n_out,) increasing output times [s], inside every path's time range;
        t_out[0] is the start time
    method : "cvode" or "explicit" (see the module docstring)
    rtol : CVODE relative tolerance; dt : explicit step [s]
    drift_time : relaxation time of the imposed values [s]; the explicit method uses
        max(drift_time, 2 dt) for stability
    y0 : (n_points, size) initial states (default: the unloaded state)
    burning : (n_points,) bool, the burn term of docs/model.md section 8 is on
    names : point names for error messages
    max_num_steps : CVODE's step limit per call
    record_steps : CVODE: also keep the state at the end of every internal step (the grid on
        which the states' quadratures resolve the fastest change of their rates; the hot spots
        are driven on it, docs/model.md section 7.1)
    """
    if method not in METHODS:
        raise InputError(f"method '{method}' is unknown (allowed: {', '.join(METHODS)})")
    t_out = np.asarray(t_out, dtype=float)
    if t_out.ndim != 1 or t_out.size < 2 or np.any(np.diff(t_out) <= 0.0):
        raise InputError("output times must be at least two strictly increasing values [s]")
    n = len(paths)
    names = names or [f"point {i}" for i in range(n)]
    size = model.layout.size
    y_start = model.initial_state(n) if y0 is None else np.array(y0, dtype=float)
    burning = np.zeros(n, dtype=bool) if burning is None else np.asarray(burning, dtype=bool)
    f_c_slack = float(model.absolute_tolerance(scale=rtol / DEFAULT_RTOL)[model.layout["f_c"]][0])
    rhs = _BatchRHS(model, paths, burning, drift_time if method == "cvode"
                    else max(drift_time, 2.0 * dt),
                    typical=model.absolute_tolerance(scale=1.0 / DEFAULT_RTOL),
                    f_c_slack=f_c_slack, names=names)
    out = np.empty((n, t_out.size, size))
    D_out = np.empty((n, t_out.size, 6))
    out[:, 0] = y_start
    breaks = np.unique(np.concatenate([p.breakpoints() for p in paths] + [np.empty(0)]))
    start = _time.perf_counter()
    stats: dict = {"method": method}
    if method == "cvode":
        floor = PorosityFloor(y_start, model.constants.f_min, 1e-3 * f_c_slack)
        atol = np.concatenate([model.absolute_tolerance(scale=rtol / DEFAULT_RTOL,
                                                        strain_rate=p.strain_rate_scale())
                               for p in paths])
        options = dict(method="BDF", rtol=rtol, atol=atol, max_num_steps=max_num_steps,
                       max_step=(t_out[-1] - t_out[0]) / 100.0, jacfn=rhs.jacobian,
                       eventsfn=floor, num_events=n)
        if n > 1:
            options.update(linsolver="band", lband=size - 1, uband=size - 1)
        # CVODE steps on its own towards the next stop; it stops only where a linear path's
        # rate jumps and at the end of the paths.  Each span between such stops is integrated
        # from a fresh start (no multistep history across the jump), its last step with the
        # rate of the span (``rhs.stop``), in one compiled call; the outputs inside a span
        # (t_start, stop] are read off its steps (pbxmat.step_interpolation), so the outputs do
        # not shape the steps
        stops = np.append(breaks[(breaks > t_out[0]) & (breaks < t_out[-1])], t_out[-1])
        span_of = np.searchsorted(stops, t_out, side="left")
        solver = sun.cvode.CVODE(rhs, **options)
        t_now, y_now = float(t_out[0]), y_start.ravel().copy()
        steps_t, steps_y = [np.array([t_now])], [y_now[None, :]]
        restarts = 0
        for span, stop in enumerate(stops):
            rhs.stop = float(stop)
            res = _cvode_span(solver, t_now, y_now, rhs.stop, model, names, floor)
            restarts += res.restarts
            inside = np.nonzero(span_of[1:] == span)[0] + 1
            Y = between_steps(res.t, res.y, t_out[inside]).reshape(inside.size, n, size)
            for k, Yk in zip(inside, Y, strict=True):
                _check_finite(Yk, t_out[k], model, names)
                _check_admissible(Yk, t_out[k], model, names, f_c_slack)
                out[:, k] = Yk
            if record_steps:  # the span's start is the last span's end
                steps_t.append(res.t[1:])
                steps_y.append(res.y[1:])
            t_now, y_now = float(res.t[-1]), np.array(res.y[-1], dtype=float)
        if record_steps:
            t_steps = np.concatenate(steps_t)
            y_steps = np.concatenate(steps_y).reshape(t_steps.size, n, size).transpose(1, 0, 2)
        stats.update(nfev=rhs.nfev, njev=rhs.njev, rtol=rtol, cvode_restarts=restarts)
    else:
        y = y_start.ravel().copy()
        t = t_out[0]
        steps = 0
        stops = np.unique(np.concatenate([t_out[1:], breaks[(breaks > t_out[0])
                                                             & (breaks < t_out[-1])]]))
        k = 1
        yp = np.empty_like(y)
        k1 = np.empty_like(y)
        for stop in stops:
            rhs.stop = stop
            while t < stop - 1e-12 * dt:
                h = min(dt, stop - t)
                rhs(t, y, k1)
                rhs(t + h, y + h * k1, yp)
                y = y + 0.5 * h * (k1 + yp)
                t = t + h if stop - t > h else stop
                steps += 1
            _check_finite(y, t, model, names)
            _check_admissible(y.reshape(n, size), t, model, names, f_c_slack)
            if k < t_out.size and np.isclose(stop, t_out[k], rtol=0.0, atol=1e-12 * dt + 1e-18):
                out[:, k] = y.reshape(n, size)
                k += 1
        stats.update(nfev=rhs.nfev, steps=steps, dt=dt)
    # strain rate at the outputs (for the tables): one vectorised control solve per time, at a
    # node of a linear path the rate after it
    rhs.stop = None
    for k, t in enumerate(t_out):
        D_out[:, k], _, _ = rhs.evaluate(t, out[:, k].ravel())
    stats["wall_time_s"] = _time.perf_counter() - start
    if method == "cvode" and record_steps:
        return MechanicsSolution(t_out, out, D_out, stats, t_steps, y_steps)
    return MechanicsSolution(t_out, out, D_out, stats)
