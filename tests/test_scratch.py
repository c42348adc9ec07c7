"""The kernels' scratch arrays and borrowed views (pbxmat.scratch): their shapes and values, their
limits, and that the material rates and the mixed-control solve allocate nothing on the heap."""

import numpy as np
import pytest
from numba import njit
from numba.core.errors import TypingError
from numba.core.runtime import _nrt_python, rtsys

from pbxmat.scratch import borrowed_matrix, local_matrix, local_vector


@njit
def _scratch(x):
    v = local_vector(6)
    w = local_vector(6)
    m = local_matrix(2, 3)
    for k in range(6):
        v[k] = x[k]
        w[k] = -1.0
    for i in range(2):
        for j in range(3):
            m[i, j] = 10.0 * x[3 * i + j]
    return v.copy(), w.copy(), m.copy(), m.strides[0], m.strides[1]


@njit
def _in_a_loop(x):
    total = 0.0
    for i in range(100):
        v = local_vector(3)
        for k in range(3):
            v[k] = x[k] + i
        total += v[0] + v[1] + v[2]
    return total


@njit
def _runtime_length(n):
    return local_vector(n).shape[0]


@njit
def _view(y, start):
    return borrowed_matrix(y, start, 2, 3).copy()


@njit
def _write_through(y, start):
    m = borrowed_matrix(y, start, 2, 3)
    m[1, 2] = -7.0


@njit
def _read(y):
    return borrowed_matrix(y, 1, 2, 3)[1, 0]


def test_local_arrays_hold_what_is_written_and_do_not_alias():
    x = np.arange(6.0) + 1.0
    v, w, m, row_stride, col_stride = _scratch(x)
    np.testing.assert_array_equal(v, x)
    np.testing.assert_array_equal(w, -np.ones(6))
    np.testing.assert_array_equal(m, 10.0 * x.reshape(2, 3))
    assert (row_stride, col_stride) == (24, 8)  # C order
    x3 = np.array([1.0, 2.0, 3.0])
    assert _in_a_loop(x3) == sum(6.0 + 3 * i for i in range(100))


def test_local_arrays_need_a_constant_shape():
    with pytest.raises(TypingError, match="constants"):
        _runtime_length(3)


def test_borrowed_matrix_is_the_reshaped_slice_and_shares_its_memory():
    y = np.arange(10.0)
    np.testing.assert_array_equal(_view(y, 3), y[3:9].reshape(2, 3))
    _write_through(y, 3)
    assert y[8] == -7.0
    readonly = np.arange(10.0)
    readonly.setflags(write=False)
    assert _read(readonly) == 4.0
    with pytest.raises(TypingError):
        _write_through(readonly, 0)


@pytest.mark.parametrize("start", [-1, 5, 10])
def test_borrowed_matrix_outside_the_vector_raises(start):
    with pytest.raises(IndexError, match="leaves the vector"):
        _view(np.arange(10.0), start)


@pytest.fixture
def heap_allocations():
    """The count of numba's heap allocations so far (NRT statistics on for the test)."""
    _nrt_python.memsys_enable_stats()
    yield lambda: rtsys.get_allocation_stats().alloc
    _nrt_python.memsys_disable_stats()


def _repeated_calls():
    """A compiled loop over the kernels under test (their arguments passed from Python once,
    whose boxing numba counts as allocations too)."""
    from pbxmat.material.model import rates_at, state_terms, stress_rate_at
    from pbxmat.point.control import solve_point

    @njit
    def repeat(n, y, info, D, K, ydot, sigma_dot, a, b, g_dot, D_solve):
        failed = 0
        for _ in range(n):
            state_terms(y, False, K, info)
            rates_at(y, info, D, K, ydot)
            stress_rate_at(y, info, D, K, sigma_dot)
            for k in range(6):
                D_solve[k] = 0.0
            failed += solve_point(y, D_solve, a, b, g_dot, g_dot, -1.0, False, K, info,
                                  ydot)[0]
        return failed

    return repeat


def test_material_rates_and_control_solve_allocate_nothing(heap_allocations):
    """The kernels that run per cell and step and per point and right-hand side (the state terms,
    the rates, the stress rate, the mixed-control solve) on a loaded state (plastic, cracked,
    porous): no heap array per call, their scratch on the stack (pbxmat.scratch)."""
    from pbxmat.material.model import MaterialModel
    from pbxmat.material.state import INFO_SIZE
    from pbxmat.parameters import load_parameters
    from pbxmat.point.driver import run_test
    from pbxmat.point.loading import ready_made

    params = load_parameters()
    model = MaterialModel(params)
    y = run_test(params, "uniaxial-stress", rate=1e3, strain=0.04, n_out=5).solution.y[0, -1]
    a, b = ready_made("uniaxial-stress", 1e3, 0.04).coefficients()
    g_dot = np.where(a == 0.0, -1e3, 0.0)
    D = np.array([300.0, 300.0, -1e3, 0.0, 0.0, 0.0])
    args = (np.ascontiguousarray(y), np.zeros(INFO_SIZE), D, model.constants, np.empty(y.size),
            np.empty(6), a, b, g_dot, np.zeros(6))
    repeat = _repeated_calls()
    assert repeat(1, *args) == 0  # compiled, and the solve converges
    counts = []
    for n in (1, 6):
        before = heap_allocations()
        repeat(n, *args)
        counts.append(heap_allocations() - before)
    assert counts[1] == counts[0]  # five more rounds of the kernels: no allocation
