"""The memoised specialisation lookup of pbxmat.kernel_cache: it must return exactly what numba's
own type dispatch would pick, for every kind of argument the kernels take."""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np
import pytest

from pbxmat.kernel_cache import specialised


@numba.njit
def _first(a, b):
    return a[0]


class _Pair(NamedTuple):
    x: np.ndarray
    n: int


def _read_only(a: np.ndarray) -> np.ndarray:
    a = a.copy()
    a.setflags(write=False)
    return a


CASES = [
    (np.zeros(3), 1.0),
    (np.ones(7), 2.5),  # same types as the first: the same function
    (_read_only(np.zeros(3)), 1.0),
    (np.zeros(3, dtype=np.float32), 1.0),
    (np.zeros((4, 3))[:, 0], 1.0),  # strided: layout 'A'
    (np.asfortranarray(np.zeros((3, 2))), 1.0),
    (np.zeros(3), 1),
    (np.zeros(3), True),
    (np.zeros(3), np.float32(1.0)),
    (np.zeros(3), (1.0, 2.0)),
    (np.zeros(3), (1.0, 2)),
    (np.zeros(3), _Pair(np.zeros(2), 3)),
    (np.zeros(3), _Pair(_read_only(np.zeros(2)), 3)),
]


@pytest.mark.parametrize("args", CASES)
def test_specialised_is_numbas_own_choice(args):
    """Memoised or not, the function returned is the one numba compiles for typeof(args)."""
    expected = _first.compile(tuple(numba.typeof(a) for a in args))
    assert specialised(_first, *args) is expected
    assert specialised(_first, *args) is expected  # second call: from the memo


def test_specialised_tells_apart_what_numba_tells_apart():
    """Distinct numba signatures never share a memo entry."""
    found = {}
    for args in CASES:
        sig = tuple(numba.typeof(a) for a in args)
        found.setdefault(sig, set()).add(id(specialised(_first, *args)))
    assert all(len(ids) == 1 for ids in found.values())
    assert len({next(iter(ids)) for ids in found.values()}) == len(found)
