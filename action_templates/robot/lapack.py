"""The BLAS and LAPACK routines numba's ``np.dot`` and ``np.linalg.solve`` call, called
directly from compiled code: the same routines with the same arguments (so the same
numbers, bit for bit), without the wrappers numba compiles around them (layout checks,
Fortran copies, messages: most of a kernel's compile time when its arrays are small).

The entry points are numba's own (``numba/_lapack.c``: ``numba_xxdot``, ``numba_xxgemv``,
``numba_xxgemm``, ``numba_xgesv``, which call SciPy's ``cython_blas``/``cython_lapack``),
declared as in ``numba/np/linalg.py``; float64 only. Each takes C-contiguous float64
arrays and writes its result into an array passed in. Each is a plain function of numpy
(what runs with ``NUMBA_DISABLE_JIT``) with its compiled form registered for numba
(:func:`numba.extending.overload`): called from compiled code only it makes the direct call.
"""

from __future__ import annotations

import numpy as np
from numba import types
from numba.extending import overload
from numpy.typing import NDArray

Vector = NDArray[np.float64]

_DOUBLE = ord("d")
_TRANSPOSE, _NO_TRANSPOSE = ord("t"), ord("n")
_pointer = types.voidptr
_xxdot = types.ExternalFunction(
    "numba_xxdot", types.intc(types.char, types.char, types.intp, _pointer, _pointer, _pointer)
)
_xxgemv = types.ExternalFunction(
    "numba_xxgemv",
    types.intc(
        types.char, types.char, types.intp, types.intp,
        _pointer, _pointer, types.intp, _pointer, _pointer, _pointer,
    ),
)  # fmt: skip
_xxgemm = types.ExternalFunction(
    "numba_xxgemm",
    types.intc(
        types.char, types.char, types.char, types.intp, types.intp, types.intp,
        _pointer, _pointer, types.intp, _pointer, types.intp, _pointer, _pointer, types.intp,
    ),
)  # fmt: skip
_xgesv = types.ExternalFunction(
    "numba_xgesv",
    types.intc(
        types.char, types.intp, types.intp, _pointer, types.intp,
        _pointer, _pointer, types.intp,
    ),
)  # fmt: skip


def dot(a: Vector, b: Vector, scalars: Vector) -> float:
    """Return ``np.dot(a, b)`` of two vectors of one size (BLAS ddot); ``scalars``: 3
    float64 of workspace."""
    return float(np.dot(a, b))


@overload(dot)
def _dot(a, b, scalars):  # type: ignore[no-untyped-def]
    def compiled(a, b, scalars):  # type: ignore[no-untyped-def]
        _xxdot(_DOUBLE, 0, a.size, a.ctypes, b.ctypes, scalars.ctypes)
        return scalars[0]

    return compiled


def transposed_times(matrix: Vector, vector: Vector, out: Vector, scalars: Vector) -> None:
    """Write ``np.dot(matrix.T, vector)`` for an m × n C matrix into ``out`` (n) (BLAS
    dgemv, as numba calls it for the F-ordered transpose); ``scalars``: 3 float64."""
    out[:] = np.dot(matrix.T, vector)


@overload(transposed_times)
def _transposed_times(matrix, vector, out, scalars):  # type: ignore[no-untyped-def]
    def compiled(matrix, vector, out, scalars):  # type: ignore[no-untyped-def]
        m, n = matrix.shape
        scalars[1], scalars[2] = 1.0, 0.0  # BLAS's α and β, passed by pointer
        alpha, beta = scalars[1:], scalars[2:]
        _xxgemv(
            _DOUBLE, _NO_TRANSPOSE, n, m, alpha.ctypes, matrix.ctypes, n,
            vector.ctypes, beta.ctypes, out.ctypes,
        )  # fmt: skip

    return compiled


def times_transposed(matrix: Vector, out: Vector, scalars: Vector) -> None:
    """Write ``np.dot(matrix, matrix.T)`` for an m × n C matrix into the m × m C ``out``
    (BLAS dgemm, as numba calls it); ``scalars``: 3 float64 of workspace."""
    out[:] = np.dot(matrix, matrix.T)


@overload(times_transposed)
def _times_transposed(matrix, out, scalars):  # type: ignore[no-untyped-def]
    def compiled(matrix, out, scalars):  # type: ignore[no-untyped-def]
        m, n = matrix.shape
        scalars[1], scalars[2] = 1.0, 0.0  # BLAS's α and β, passed by pointer
        alpha, beta = scalars[1:], scalars[2:]
        _xxgemm(
            _DOUBLE, _TRANSPOSE, _NO_TRANSPOSE, m, m, n, alpha.ctypes, matrix.ctypes, n,
            matrix.ctypes, n, beta.ctypes, out.ctypes, m,
        )  # fmt: skip

    return compiled


def solve_in_place(system: Vector, pivots: NDArray[np.int32], rhs: Vector) -> None:
    """Solve ``system`` x = ``rhs`` for one right-hand side as ``np.linalg.solve`` does
    (LAPACK dgesv: LU with partial pivoting), ``system`` n × n column-major (n² float64)
    and destroyed (compiled: its factors, ``pivots`` (n int32) the row swaps), ``rhs`` (n)
    overwritten with x. Raise ``np.linalg.LinAlgError`` as np.linalg.solve does for a
    system with an inf or NaN, or a singular one."""
    n = rhs.size
    rhs[:] = np.linalg.solve(system.reshape(n, n).T, rhs)


@overload(solve_in_place)
def _solve_in_place(system, pivots, rhs):  # type: ignore[no-untyped-def]
    def compiled(system, pivots, rhs):  # type: ignore[no-untyped-def]
        n = rhs.size
        for i in range(n * n):
            if not np.isfinite(system[i]):
                raise np.linalg.LinAlgError("Array must not contain infs or NaNs.")
        for i in range(n):
            if not np.isfinite(rhs[i]):
                raise np.linalg.LinAlgError("Array must not contain infs or NaNs.")
        if _xgesv(_DOUBLE, n, 1, system.ctypes, n, pivots.ctypes, rhs.ctypes, n):
            raise np.linalg.LinAlgError("Matrix is singular to machine precision.")

    return compiled
