"""3-vectors as tuples of floats inside compiled kernels: no array is allocated for one
(the chain's per-joint terms, the soil plant's forces). Compiled with numba, cached."""

from __future__ import annotations

import numba


@numba.njit(cache=True, error_model="numpy")
def cross(a, b):
    """Return a × b."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@numba.njit(cache=True, error_model="numpy")
def add(a, b):
    """Return a + b."""
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@numba.njit(cache=True, error_model="numpy")
def sub(a, b):
    """Return a − b."""
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@numba.njit(cache=True, error_model="numpy")
def scale(k, a):
    """Return k a."""
    return (k * a[0], k * a[1], k * a[2])


@numba.njit(cache=True, error_model="numpy")
def dot(a, b):
    """Return a · b."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
