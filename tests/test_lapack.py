"""The direct BLAS and LAPACK calls (:mod:`action_templates.robot.lapack`) give numba's
``np.dot`` and ``np.linalg.solve`` numbers bit for bit, and refuse what np.linalg.solve
refuses (compiled); with numba's JIT off, they are numpy's."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from action_templates.robot.lapack import dot, solve_in_place, times_transposed, transposed_times


@numba.njit
def _numba_forms(j, b):
    """Return numba's np.dot and np.linalg.solve answers on a 6 × n Jacobian-like matrix."""
    system = np.dot(j, j.T) + 2.5e-3 * np.eye(6)
    x = np.linalg.solve(system, b)
    return np.dot(j, j.T), np.dot(j.T, x), x, np.dot(b, b)


@numba.njit
def _direct_forms(j, b, scalars):
    """Return the same through the direct calls."""
    product = np.empty((6, 6))
    times_transposed(j, product, scalars)
    system = np.empty(36)
    for c in range(6):
        for r in range(6):
            system[6 * c + r] = product[r, c] + (2.5e-3 if r == c else 0.0)
    solution = b.copy()
    solve_in_place(system, np.empty(6, np.int32), solution)
    out = np.empty(j.shape[1])
    transposed_times(j, solution, out, scalars)
    return product, solution, out, dot(b, b, scalars)


@numba.njit
def _solve(system, rhs):
    solve_in_place(system, np.empty(rhs.size, np.int32), rhs)


@pytest.mark.parametrize("n", [6, 7])
def test_direct_calls_are_numba_forms_bit_for_bit(n: int) -> None:
    rng = np.random.default_rng(n)
    scalars = np.empty(3)
    for _ in range(300):
        j = rng.normal(size=(6, n)) * rng.choice([1e-3, 1.0, 1e3])
        b = rng.normal(size=6)
        product, step, x, square = _numba_forms(j, b)
        mine, solution, out, mine_square = _direct_forms(j, b, scalars)
        assert mine.tobytes() == product.tobytes()
        assert solution.tobytes() == x.tobytes()
        assert out.tobytes() == step.tobytes()
        assert np.float64(mine_square).tobytes() == np.float64(square).tobytes()


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="numpy's own solve takes a NaN")
def test_compiled_solve_refuses_what_numbas_solve_refuses() -> None:
    with pytest.raises(np.linalg.LinAlgError, match="infs or NaNs"):
        _solve(np.eye(2).ravel(), np.array([1.0, np.nan]))
    with pytest.raises(np.linalg.LinAlgError, match="singular"):
        _solve(np.zeros(4), np.ones(2))
