"""Driving histories of the hot spots: forcing arrays on a time grid (docs/model.md section 7).

The mechanics is integrated first; its histories (stresses, face fluxes, porosity, bulk heating)
reach the hot-spot solvers as arrays on a time grid: a channel is interpolated linearly between
grid points, or, given by the samples of its integral (:class:`Integral`: the face heat, the
integrated bulk heating), it is the derivative of a monotone cubic through them, so that every
grid interval delivers exactly the heat the mechanics integrated.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PchipInterpolator

from pbxmat.errors import InputError


def validate_time_grid(t: np.ndarray) -> np.ndarray:
    """Check a time grid [s]: 1D, at least two finite points, strictly increasing.

    Raises
    ------
    InputError
        One line naming the problem.
    """
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise InputError(f"hot-spot time grid t: need a 1D array of >= 2 times, "
                         f"got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise InputError("hot-spot time grid t: every time must be finite [s]")
    if np.any(np.diff(t) <= 0.0):
        raise InputError("hot-spot time grid t: times must be strictly increasing [s]")
    return t


@dataclass(frozen=True)
class Integral:
    """A forcing channel given by samples of its time integral (e.g. the face heat per area
    [J/m^2] of a face flux [W/m^2]) instead of samples of the channel itself.

    The channel is then the time derivative of the monotone cubic (PCHIP) through the samples:
    continuous, piecewise quadratic, and over every grid interval it delivers exactly the
    difference of the integral samples, whatever the grid (docs/model.md section 7.1).  Where
    the samples do not decrease its derivative is >= 0.
    """

    values: np.ndarray


class PiecewiseForcing:
    """Several named forcing channels on a time grid (docs/model.md section 7): each channel is
    linear between grid points (given by its samples) or the derivative of a monotone cubic
    through the samples of its integral (given as :class:`Integral`).  Inside interval i a
    channel is ``values[i] + slopes[i] tau + curvatures[i] tau^2``, tau = t - t[i].

    Parameters
    ----------
    t : ndarray
        Time grid [s], strictly increasing.
    channels : mapping of name -> ndarray or Integral
        One array per channel, the same length as ``t``.
    signed : collection of str
        Channels allowed to be negative (e.g. the bulk heating rate); all others must be >= 0
        (an Integral channel: its samples must not decrease).
    """

    def __init__(self, t: np.ndarray, channels: Mapping[str, np.ndarray | Integral],
                 signed: Collection[str] = ()) -> None:
        self.t = validate_time_grid(t)
        self.names = tuple(channels)
        dt = np.diff(self.t)
        nodes, slopes, curvatures = [], [], []
        for name, given in channels.items():
            integral = isinstance(given, Integral)
            v = np.broadcast_to(np.asarray(given.values if integral else given, dtype=float),
                                self.t.shape)
            if not np.all(np.isfinite(v)):
                raise InputError(f"hot-spot forcing {name}: every value must be finite")
            if integral:
                if name not in signed and np.any(np.diff(v) < 0.0):
                    raise InputError(f"hot-spot forcing {name}: its integral must not decrease")
                # the derivative of the PCHIP in the local power basis of each interval
                # (an interval slope of a few 1e-310 overflows scipy's harmonic mean of the
                # slopes to inf, whose inverse, the node derivative, is then 0 as it should be)
                with np.errstate(over="ignore"):
                    c = PchipInterpolator(self.t, v).derivative().c  # (3, nt - 1): tau^2, tau, 1
                nodes.append(np.append(c[2], c[2, -1] + c[1, -1] * dt[-1]
                                       + c[0, -1] * dt[-1] ** 2))
                slopes.append(c[1])
                curvatures.append(c[0])
            else:
                if name not in signed and np.any(v < 0.0):
                    raise InputError(f"hot-spot forcing {name}: allowed {name} >= 0 at every "
                                     "time")
                nodes.append(v)
                slopes.append(np.diff(v) / dt)
                curvatures.append(np.zeros(dt.size))
        #: (nt, nch) the channels at the grid points (the last one held beyond the grid)
        self.values = np.stack(nodes, axis=1)
        #: (nt - 1, nch) first- and second-order coefficients of each interval
        self.slopes = np.stack(slopes, axis=1)
        self.curvatures = np.stack(curvatures, axis=1)
