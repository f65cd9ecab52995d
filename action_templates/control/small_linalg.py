"""Small dense linear algebra for the 1 kHz loop, written out for numba.

The controllers factor and invert 6 × 6 and 7 × 7 matrices every millisecond. Through
NumPy, SciPy or numba's LAPACK bindings each call costs one to thirty microseconds of
overhead (argument checks, copies, workspace queries) for a few hundred flops of work; these
loops do the same arithmetic in place in well under a microsecond. They are compiled with
numba (cached on disk) and the tests hold them to NumPy's results.

Every matrix they take and make is C-contiguous (a transpose is :func:`transposed`, a copy):
numba compiles a function once for each layout it is handed, and a first run compiles them
all.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

Vector = NDArray[np.float64]


@numba.njit(cache=True, error_model="numpy")
def transposed(matrix: Vector) -> Vector:
    """Return matrixᵀ as a new C-contiguous array (``matrix.T`` is a view in another layout)."""
    rows, columns = matrix.shape
    out = np.empty((columns, rows))
    for i in range(rows):
        for j in range(columns):
            out[j, i] = matrix[i, j]
    return out


@numba.njit(cache=True, error_model="numpy")
def copy_into(source: Vector, target: Vector) -> None:
    """Write a matrix into another of its shape, element by element (``target[:] = source``
    compiles numba's shape-mismatch message, with its string formatting, into the kernel)."""
    rows, columns = source.shape
    for i in range(rows):
        for j in range(columns):
            target[i, j] = source[i, j]


@numba.njit(cache=True, error_model="numpy")
def product(left: Vector, right: Vector) -> Vector:
    """Return left @ right, summed in order (no BLAS call for a few dozen flops)."""
    rows, inner = left.shape
    out = np.empty((rows, right.shape[1]))
    for i in range(rows):
        for j in range(right.shape[1]):
            total = 0.0
            for k in range(inner):
                total += left[i, k] * right[k, j]
            out[i, j] = total
    return out


@numba.njit(cache=True, error_model="numpy")
def symmetric_product(left: Vector, right: Vector) -> Vector:
    """Return left @ right for a product known to be symmetric: the upper triangle summed,
    mirrored to the lower."""
    rows, inner = left.shape
    out = np.empty((rows, rows))
    for i in range(rows):
        for j in range(i, rows):
            total = 0.0
            for k in range(inner):
                total += left[i, k] * right[k, j]
            out[i, j] = out[j, i] = total
    return out


@numba.njit(cache=True, error_model="numpy")
def cholesky(matrix: Vector, factor: Vector) -> bool:
    """Write the lower Cholesky factor L of a symmetric matrix (A = L Lᵀ) into ``factor``;
    return False, leaving ``factor`` partly written, if A is not positive definite."""
    n = matrix.shape[0]
    for i in range(n):
        for k in range(i + 1):
            total = matrix[i, k]
            for m in range(k):
                total -= factor[i, m] * factor[k, m]
            if i == k:
                if total <= 0.0:
                    return False
                factor[i, i] = math.sqrt(total)
            else:
                factor[i, k] = total / factor[k, k]
        for k in range(i + 1, n):
            factor[i, k] = 0.0
    return True


@numba.njit(cache=True, error_model="numpy")
def lower_inverse(factor: Vector, inverse: Vector) -> None:
    """Write the inverse of a lower-triangular matrix into ``inverse`` (lower too)."""
    n = factor.shape[0]
    for j in range(n):
        for i in range(j):
            inverse[i, j] = 0.0
        inverse[j, j] = 1.0 / factor[j, j]
        for i in range(j + 1, n):
            total = 0.0
            for m in range(j, i):
                total -= factor[i, m] * inverse[m, j]
            inverse[i, j] = total / factor[i, i]


@numba.njit(cache=True, error_model="numpy")
def cholesky_solve(factor: Vector, right: Vector, out: Vector) -> None:
    """Solve A X = B for X given A's lower Cholesky factor; B (n × k) into ``out``."""
    n, k = right.shape
    for c in range(k):
        for i in range(n):  # L y = b
            total = right[i, c]
            for m in range(i):
                total -= factor[i, m] * out[m, c]
            out[i, c] = total / factor[i, i]
        for i in range(n - 1, -1, -1):  # Lᵀ x = y
            total = out[i, c]
            for m in range(i + 1, n):
                total -= factor[m, i] * out[m, c]
            out[i, c] = total / factor[i, i]


@numba.njit(cache=True, error_model="numpy")
def symmetric_eigen(matrix: Vector, vectors: Vector) -> Vector:
    """Return the eigenvalues of a symmetric matrix A and turn ``vectors`` into its
    eigenvectors (columns), by cyclic Jacobi rotations (Golub & Van Loan, *Matrix
    Computations*, 4th ed., §8.5).

    ``vectors`` comes in orthogonal — the previous step's eigenvectors make a warm start,
    Vᵀ A V already nearly diagonal — and leaves with A = V diag(λ) Vᵀ to rounding.
    """
    n = matrix.shape[0]
    work = symmetric_product(transposed(vectors), product(matrix, vectors))  # Vᵀ A V
    scale = 0.0
    for i in range(n):
        for j in range(n):
            scale += work[i, j] * work[i, j]
    tolerance = 1e-30 * scale
    for _ in range(30):
        off = 0.0
        for p in range(n):
            for q in range(p + 1, n):
                off += work[p, q] * work[p, q]
        if off <= tolerance:
            break
        for p in range(n - 1):
            for q in range(p + 1, n):
                apq = work[p, q]
                if apq == 0.0:
                    continue
                tau = (work[q, q] - work[p, p]) / (2.0 * apq)
                if tau >= 0.0:
                    t = 1.0 / (tau + math.sqrt(1.0 + tau * tau))
                else:
                    t = -1.0 / (-tau + math.sqrt(1.0 + tau * tau))
                c = 1.0 / math.sqrt(1.0 + t * t)
                s = t * c
                for k in range(n):  # columns p, q of A J
                    akp, akq = work[k, p], work[k, q]
                    work[k, p] = c * akp - s * akq
                    work[k, q] = s * akp + c * akq
                for k in range(n):  # rows p, q of Jᵀ (A J)
                    apk, aqk = work[p, k], work[q, k]
                    work[p, k] = c * apk - s * aqk
                    work[q, k] = s * apk + c * aqk
                for k in range(n):  # V J
                    vkp, vkq = vectors[k, p], vectors[k, q]
                    vectors[k, p] = c * vkp - s * vkq
                    vectors[k, q] = s * vkp + c * vkq
    eigenvalues = np.empty(n)
    for i in range(n):
        eigenvalues[i] = work[i, i]
    return eigenvalues
