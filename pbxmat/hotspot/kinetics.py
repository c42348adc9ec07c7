"""Enthalpy form of melting and the Arrhenius heat release of the hot spots (docs/model.md sections
7.1, 7.2).

The hot-spot state carries, per node, the enthalpy as a temperature equivalent
``u = T0 + h / c_v`` [K] (h the specific enthalpy from the initial state) and the local reaction
progress y.  Temperature and melt fraction follow from u:

    T(u)   = u - s(u - T_m) + s(u - T_m - L_f/c_v)
    f_m(u) = [s(u - T_m) - s(u - T_m - L_f/c_v)] / (L_f/c_v)

with s(z) = w ln(1 + exp(z/w)) a smoothed ramp max(z, 0) of width w [K].  For w -> 0 this is
the exact enthalpy method: T = u below T_m, a plateau T = T_m while the latent heat L_f is
absorbed, and T = u - L_f/c_v above.  The smoothing keeps the right-hand side infinitely
differentiable, which the Newton iteration of the BDF method needs; it changes the plateau's
timing by O(w / (L_f/c_v)) (0.25 % for w = 0.5 K).
"""

from __future__ import annotations

import math

import numpy as np
from numba import vectorize

from pbxmat.hotspot.properties import HotspotProperties
from pbxmat.material.thermal import arrhenius_rate

MELT_WIDTH_K = 0.5
"""Default smoothing width w of the enthalpy-temperature relation [K] (numerical setting)."""
#: z = (u - T_m) / w below which :func:`temperature_of` is u exactly (e^COLD_Z = 4.25e-18)
COLD_Z = -40.0


@vectorize(cache=True)
def _logaddexp0(z: float) -> float:
    """ln(1 + exp(z)), without overflow."""
    return z + math.log1p(math.exp(-z)) if z > 0.0 else math.log1p(math.exp(z))


def _ramp(z: np.ndarray, width: float) -> np.ndarray:
    """Smoothed max(z, 0) = width ln(1 + exp(z / width)) [K]."""
    return width * _logaddexp0(z / width)


@vectorize(cache=True)
def temperature_of(u: float, T_m: float, latent_K: float, width: float) -> float:
    """T(u) = u - s(u - T_m) + s(u - T_m - latent_K) [K] (the module docstring), with the
    melting temperature T_m [K], the latent heat as a temperature latent_K = L_f / c_v [K] and
    the smoothing width [K].

    Far below the melting range (z = (u - T_m) / w < COLD_Z) the result is u to the last bit,
    returned without the logarithms: the subtracted delta = w (l(z) - l(z - latent_K / w)),
    l(x) = ln(1 + e^x), lies in [0, w e^z (1 + 4 2^-52)] for latent_K >= 0, below w 4.3e-18,
    and u - delta rounds to u when delta is under half the spacing of the doubles below u, at
    least u 2^-54 = 5.5e-17 u (so for w < 12 u)."""
    z = (u - T_m) / width
    if z < COLD_Z and latent_K >= 0.0 and width < 12.0 * u:
        return u
    return u - width * (_logaddexp0(z) - _logaddexp0(z - latent_K / width))


def temperature(props: HotspotProperties, u: np.ndarray,
                width: float = MELT_WIDTH_K) -> np.ndarray:
    """Temperature from the enthalpy temperature-equivalent u (docs/model.md section 7.1 melting).

    Parameters
    ----------
    props : HotspotProperties
    u : ndarray
        Enthalpy as temperature equivalent T0 + h / c_v [K].
    width : float
        Smoothing width of the melting kink [K].

    Returns
    -------
    ndarray
        Temperature [K].
    """
    return temperature_of(u, props.T_m, props.latent_K, width)


def enthalpy(props: HotspotProperties, T: np.ndarray | float,
             width: float = MELT_WIDTH_K) -> np.ndarray:
    """Enthalpy temperature-equivalent u of a temperature T [K], the inverse of :func:`temperature`.

    Solid (u = T) at or below T_m, liquid (u = T + L_f/c_v) above it; refined by Newton steps
    on the smoothed relation.

    Parameters
    ----------
    props : HotspotProperties
    T : float or ndarray
        Temperature [K].
    width : float
        Smoothing width of the melting kink [K].

    Returns
    -------
    ndarray
        Enthalpy temperature-equivalent [K].
    """
    T = np.asarray(T, dtype=float)
    u = np.where(T > props.T_m, T + props.latent_K, T)
    for _ in range(30):
        du = u - props.T_m
        slope = 1.0 - _sigmoid(du / width) + _sigmoid((du - props.latent_K) / width)
        step = (temperature(props, u, width) - T) / np.maximum(slope, 1e-12)
        u = u - step
        if np.all(np.abs(step) < 1e-10 * np.maximum(np.abs(u), 1.0)):
            break
    return u


def _sigmoid(z: np.ndarray) -> np.ndarray:
    """Logistic function, the derivative of the smoothed ramp."""
    return 0.5 * (1.0 + np.tanh(0.5 * z))


def melt_fraction(props: HotspotProperties, u: np.ndarray,
                  width: float = MELT_WIDTH_K) -> np.ndarray:
    """Melt fraction 0 <= f_m <= 1 from the enthalpy temperature-equivalent u [-] (docs/model.md
    section 7.1).

    Parameters
    ----------
    props : HotspotProperties
    u : ndarray
        Enthalpy as temperature equivalent [K].
    width : float
        Smoothing width of the melting kink [K].

    Returns
    -------
    ndarray
        Melt fraction [-].
    """
    du = np.asarray(u) - props.T_m
    if props.latent_K == 0.0:
        return _sigmoid(du / width)
    f = (_ramp(du, width) - _ramp(du - props.latent_K, width)) / props.latent_K
    return np.clip(f, 0.0, 1.0)


def reaction_rate(props: HotspotProperties, T: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Single-step Arrhenius rate dy/dt = Z (1 - y) exp(-T_a / T) [1/s] (docs/model.md sections
    7.1, 7.2).

    Parameters
    ----------
    props : HotspotProperties
    T : ndarray
        Temperature [K]; values below 1 K (only in rejected Newton iterates) count as 1 K.
    y : ndarray
        Reaction progress [-].

    Returns
    -------
    ndarray
        dy/dt [1/s].
    """
    return arrhenius_rate(T, y, props.Z, props.T_a)
