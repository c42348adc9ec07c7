"""The kernels' array copies (pbxmat.array_copy): the values of numba's slice assignment, bit for
bit, on contiguous and strided views, and one constant error where the shapes differ."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from pbxmat.array_copy import copy_matrix, copy_vector


@njit
def _vector(dst: np.ndarray, src: np.ndarray) -> None:
    copy_vector(dst, src)


@njit
def _matrix(dst: np.ndarray, src: np.ndarray) -> None:
    copy_matrix(dst, src)


@njit
def _sliced(dst: np.ndarray, src: np.ndarray) -> None:
    dst[:] = src


def test_copies_equal_slice_assignment_bit_for_bit() -> None:
    rng = np.random.default_rng(7)
    src = rng.standard_normal((5, 9)) * 10.0 ** rng.integers(-300, 300, (5, 9))
    src[1, 2], src[3, 4] = np.nan, -0.0
    # rows, a strided column block and a whole matrix, as the kernels copy them
    for dst_view, src_view in [(np.empty(9), src[2]), (np.empty(5), src[:, 3]),
                               (np.empty(4), src[1, 2:6])]:
        expected = dst_view.copy()
        _sliced(expected, src_view)
        _vector(dst_view, src_view)
        assert dst_view.tobytes() == expected.tobytes()
    for src_view in (src, src[:, 2:8]):
        dst, expected = np.empty(src_view.shape), np.empty(src_view.shape)
        _sliced(expected, src_view)
        _matrix(dst, src_view)
        assert dst.tobytes() == expected.tobytes()


def test_copies_refuse_other_shapes() -> None:
    with pytest.raises(ValueError, match="copy_vector: the arrays differ in length"):
        _vector(np.empty(6), np.empty(5))
    with pytest.raises(ValueError, match="copy_matrix: the arrays differ in shape"):
        _matrix(np.empty((2, 6)), np.empty((2, 5)))
    with pytest.raises(ValueError, match="copy_matrix: the arrays differ in shape"):
        _matrix(np.empty((3, 6)), np.empty((2, 6)))
