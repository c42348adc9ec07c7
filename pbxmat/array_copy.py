"""Copies between arrays inside the compiled kernels, without numba's slice assignment.

``dst[:] = src`` (or ``dst[i] = row``, or ``dst[i] += row``, which numba ends with the same
assignment) with an array on the right is numba's slice assignment, whose shape check formats
the two shapes into its error message at run time: every kernel that assigns an array to a
slice therefore compiles numba's string machinery (str of an integer, concatenation, join) into
its library, where the final optimisation and the machine code generation repeat it once per
library that links it (1.6 MB of the 14.4 MB of LLVM IR of a cold evaluation's kernels, in 18
libraries; docs/model.md "Compiled kernels").  These copies check the shapes with a constant
message instead and copy element by element: the same values, bit for bit, at no measurable
cost in the running code (one evaluation 1.117 against 1.116 s).
"""

from __future__ import annotations

import numpy as np

from pbxmat.kernel_cache import internal


@internal
def copy_vector(dst: np.ndarray, src: np.ndarray) -> None:
    """dst[:] = src for two 1-D arrays of the same length (any strides)."""
    if dst.shape[0] != src.shape[0]:
        raise ValueError("copy_vector: the arrays differ in length")
    for k in range(dst.shape[0]):
        dst[k] = src[k]


@internal
def copy_matrix(dst: np.ndarray, src: np.ndarray) -> None:
    """dst[:, :] = src for two 2-D arrays of the same shape (any strides)."""
    if dst.shape[0] != src.shape[0] or dst.shape[1] != src.shape[1]:
        raise ValueError("copy_matrix: the arrays differ in shape")
    for i in range(dst.shape[0]):
        for k in range(dst.shape[1]):
            dst[i, k] = src[i, k]
