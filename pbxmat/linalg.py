"""Small dense linear algebra of the compiled kernels: a solve and an inverse with one
singularity rule.

Both eliminate with partial pivoting and call a matrix singular when a pivot is at or below
SINGULAR_PIVOT times the largest entry of the matrix (the round-off of an exactly singular
matrix: a few hundred ulps), so that the mixed-control solves of the material points and the
column's control matrices fail on the same matrices.
"""

from __future__ import annotations

import numpy as np

from pbxmat.kernel_cache import internal

#: the relative pivot below which a matrix counts as singular
SINGULAR_PIVOT = 1e-13


@internal(inline=True)
def _largest_entry(J: np.ndarray) -> float:
    top = 0.0
    for i in range(J.shape[0]):
        for j in range(J.shape[1]):
            top = max(top, abs(J[i, j]))
    return top


@internal
def solve_linear(J: np.ndarray, r: np.ndarray, x: np.ndarray) -> bool:
    """x = J^-1 r (n,) by Gaussian elimination with partial pivoting (J and r are overwritten);
    False if J is singular (module docstring)."""
    n = r.size
    top = _largest_entry(J)
    for k in range(n):
        piv = k
        big = abs(J[k, k])
        for i in range(k + 1, n):
            if abs(J[i, k]) > big:
                big = abs(J[i, k])
                piv = i
        if not big > SINGULAR_PIVOT * top:
            return False
        if piv != k:
            for j in range(n):
                J[k, j], J[piv, j] = J[piv, j], J[k, j]
            r[k], r[piv] = r[piv], r[k]
        for i in range(k + 1, n):
            f = J[i, k] / J[k, k]
            if f != 0.0:
                for j in range(k, n):
                    J[i, j] -= f * J[k, j]
                r[i] -= f * r[k]
    for i in range(n - 1, -1, -1):
        acc = r[i]
        for j in range(i + 1, n):
            acc -= J[i, j] * x[j]
        x[i] = acc / J[i, i]
    return True


@internal
def invert(J: np.ndarray, inv: np.ndarray) -> bool:
    """inv = J^-1 (n, n) by Gauss-Jordan elimination with partial pivoting (J is overwritten);
    False if J is singular (module docstring)."""
    n = J.shape[0]
    top = _largest_entry(J)
    for i in range(n):
        for j in range(n):
            inv[i, j] = 1.0 if i == j else 0.0
    for k in range(n):
        piv = k
        for i in range(k + 1, n):
            if abs(J[i, k]) > abs(J[piv, k]):
                piv = i
        if not abs(J[piv, k]) > SINGULAR_PIVOT * top:
            return False
        if piv != k:
            for j in range(n):
                J[k, j], J[piv, j] = J[piv, j], J[k, j]
                inv[k, j], inv[piv, j] = inv[piv, j], inv[k, j]
        d = 1.0 / J[k, k]
        for j in range(n):
            J[k, j] *= d
            inv[k, j] *= d
        for i in range(n):
            if i != k:
                f = J[i, k]
                if f != 0.0:
                    for j in range(n):
                        J[i, j] -= f * J[k, j]
                        inv[i, j] -= f * inv[k, j]
    return True
