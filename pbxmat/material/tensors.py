"""Symmetric second-order tensors in Voigt order (docs/model.md section 0): compiled kernels on one
tensor.

A tensor is a 6-vector of its *tensor* components in the order ``xx, yy, zz, yz, xz, xy``
(shear components are tensor, not engineering, strains).  Stress is positive in tension;
pressure ``p = -tr(sigma)/3`` is positive in compression.  The kernels work on one tensor
(shape (6,)); loops over points live in their callers.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pbxmat.kernel_cache import internal
from pbxmat.scratch import local_matrix

COMPONENTS = ("xx", "yy", "zz", "yz", "xz", "xy")
#: weights that turn a component-wise product into the double contraction a:b
WEIGHTS = np.array([1.0, 1.0, 1.0, 2.0, 2.0, 2.0])
NORMAL = np.array([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])
_INDEX = ((0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1))


@internal
def double_dot(a: np.ndarray, b: np.ndarray) -> float:
    """a : b of two Voigt tensors [product of their units]."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + 2.0 * (a[3] * b[3] + a[4] * b[4] + a[5] * b[5])


@njit(cache=True)
def trace(a: np.ndarray) -> float:
    """tr(a) [unit of a]."""
    return a[0] + a[1] + a[2]


@internal
def deviator_into(a: np.ndarray, out: np.ndarray) -> None:
    """out = a - tr(a)/3 I."""
    third = (a[0] + a[1] + a[2]) / 3.0
    for k in range(3):
        out[k] = a[k] - third
    for k in range(3, 6):
        out[k] = a[k]


@njit(cache=True)
def deviator(a: np.ndarray) -> np.ndarray:
    """a - tr(a)/3 I, a new (6,) array."""
    out = np.empty(6)
    deviator_into(a, out)
    return out


@njit(cache=True)
def von_mises(s: np.ndarray) -> float:
    """sqrt(3/2 s:s) of a deviator s [unit of s]."""
    return math.sqrt(1.5 * max(double_dot(s, s), 0.0))


@njit(cache=True)
def third_invariant(s: np.ndarray) -> float:
    """J3 = det(s) of a deviator s [unit of s cubed]."""
    xx, yy, zz, yz, xz, xy = s[0], s[1], s[2], s[3], s[4], s[5]
    return xx * (yy * zz - yz * yz) - xy * (xy * zz - yz * xz) + xz * (xy * yz - yy * xz)


@internal(inline=True)
def matrix_into(a: np.ndarray, m: np.ndarray) -> None:
    """m (3, 3) = the symmetric matrix of the (6,) Voigt tensor a."""
    m[0, 0], m[1, 1], m[2, 2] = a[0], a[1], a[2]
    m[1, 2] = m[2, 1] = a[3]
    m[0, 2] = m[2, 0] = a[4]
    m[0, 1] = m[1, 0] = a[5]


@njit(cache=True)
def to_matrix(a: np.ndarray) -> np.ndarray:
    """(6,) Voigt tensor -> (3, 3) symmetric matrix."""
    m = np.empty((3, 3))
    matrix_into(a, m)
    return m


@internal
def principal_axes(sigma: np.ndarray, n1: np.ndarray, n3: np.ndarray) -> tuple[float, float, float]:
    """Principal values (s1 >= s2 >= s3) of a Voigt tensor by cyclic Jacobi rotations, with the
    unit directions n1 (3,) of s1 and n3 (3,) of s3.

    Exact for a diagonal tensor (no rotation is made), and accurate to a few ulps of the
    largest magnitude otherwise (Jacobi's method keeps the relative accuracy of the
    eigenvalues; the sweeps stop when the off-diagonal part is below 1e-19 of the diagonal's
    scale, or 1e-300).  For a repeated value the direction is one of its eigenspace.
    """
    a = local_matrix(3, 3)  # on the stack: no heap array per call (pbxmat.scratch)
    matrix_into(sigma, a)
    v = local_matrix(3, 3)
    for r in range(3):
        for q in range(3):
            v[r, q] = 1.0 if r == q else 0.0
    for _ in range(50):
        off = abs(a[0, 1]) + abs(a[0, 2]) + abs(a[1, 2])
        scale = abs(a[0, 0]) + abs(a[1, 1]) + abs(a[2, 2])
        if off <= 1e-300 or off <= 1e-19 * scale:
            break
        for p, q in ((0, 1), (0, 2), (1, 2)):
            apq = a[p, q]
            if apq == 0.0:
                continue
            theta = (a[q, q] - a[p, p]) / (2.0 * apq)
            t = (1.0 if theta >= 0.0 else -1.0) / (abs(theta) + math.sqrt(theta * theta + 1.0))
            c = 1.0 / math.sqrt(t * t + 1.0)
            s = t * c
            for k in range(3):  # columns p, q of A J and of the accumulated rotation V J
                akp, akq = a[k, p], a[k, q]
                a[k, p] = c * akp - s * akq
                a[k, q] = s * akp + c * akq
                vkp, vkq = v[k, p], v[k, q]
                v[k, p] = c * vkp - s * vkq
                v[k, q] = s * vkp + c * vkq
            for k in range(3):  # rows p, q of J^T (A J)
                apk, aqk = a[p, k], a[q, k]
                a[p, k] = c * apk - s * aqk
                a[q, k] = s * apk + c * aqk
            a[p, q] = a[q, p] = 0.0
    hi = 0
    lo = 0
    for k in range(1, 3):
        if a[k, k] > a[hi, hi]:
            hi = k
        if a[k, k] < a[lo, lo]:
            lo = k
    if hi == lo:  # an isotropic tensor: any pair of orthogonal directions
        lo = 2 if hi != 2 else 0
    mid = 3 - hi - lo
    for k in range(3):
        n1[k] = v[k, hi]
        n3[k] = v[k, lo]
    return a[hi, hi], a[mid, mid], a[lo, lo]


@njit(cache=True)
def principal_values(sigma: np.ndarray) -> tuple[float, float, float]:
    """Principal values (s1 >= s2 >= s3) of a Voigt tensor (:func:`principal_axes`)."""
    return principal_axes(sigma, np.empty(3), np.empty(3))


@internal
def normal_component(sigma: np.ndarray, n: np.ndarray) -> float:
    """n . sigma . n of a Voigt tensor along the unit vector n (3,)."""
    return (sigma[0] * n[0] * n[0] + sigma[1] * n[1] * n[1] + sigma[2] * n[2] * n[2]
            + 2.0 * (sigma[3] * n[1] * n[2] + sigma[4] * n[0] * n[2] + sigma[5] * n[0] * n[1]))
