"""Quaternion helpers (x, y, z, w order, as PyBullet uses) and the orientation error.

The ones a control step calls are compiled with numba (cached on disk), callable from Python
and from the compiled controllers alike.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

Vector = NDArray[np.float64]


@numba.njit(cache=True, error_model="numpy")
def cross(a: Vector, b: Vector) -> Vector:
    """Return the cross product of two 3-vectors (numpy's general ``cross`` is ~20× slower)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


@numba.njit(cache=True, error_model="numpy")
def quat_multiply(a: Vector, b: Vector) -> Vector:
    """Return the Hamilton product a ⊗ b."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ]
    )


@numba.njit(cache=True, error_model="numpy")
def quat_conjugate(q: Vector) -> Vector:
    """Return the inverse of a unit quaternion."""
    return np.array([-q[0], -q[1], -q[2], q[3]])


@numba.njit(cache=True, error_model="numpy")
def quat_to_matrix(q: Vector) -> Vector:
    """Return the rotation matrix of a unit quaternion."""
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


@numba.njit(cache=True, error_model="numpy")
def matrix_to_quat(rotation: Vector) -> Vector:
    """Return the unit quaternion (x, y, z, w, w ≥ 0) of a rotation matrix (Shepperd 1978)."""
    m = rotation
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0.0:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = np.array(
            [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4]
        )
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = np.array(
            [s / 4, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
        )
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = np.array(
            [(m[0, 1] + m[1, 0]) / s, s / 4, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
        )
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = np.array(
            [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, s / 4, (m[1, 0] - m[0, 1]) / s]
        )
    if q[3] < 0.0:
        q = -q
    return q / np.linalg.norm(q)


@numba.njit(cache=True, error_model="numpy")
def orientation_error(current: Vector, desired: Vector) -> Vector:
    """Return the orientation error in the world frame, rad (≈ rotation vector for small errors).

    With the mutual quaternion {η, ε} of R_dᵀ R (Caccavale et al. 1999), sign-flipped so that
    η ≥ 0, the error is 2 R_d ε: the rotation that takes the desired frame to the current one.
    """
    mutual = quat_multiply(quat_conjugate(desired), current)
    sign = -2.0 if mutual[3] < 0 else 2.0
    rotation = quat_to_matrix(desired)
    error = np.empty(3)
    for r in range(3):
        error[r] = sign * (
            rotation[r, 0] * mutual[0] + rotation[r, 1] * mutual[1] + rotation[r, 2] * mutual[2]
        )
    return error


def yaw_quaternion(yaw: float) -> Vector:
    """Return the quaternion (x, y, z, w) of a rotation about z by ``yaw`` rad."""
    return np.array([0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)])


def rotation_between(a: Vector, b: Vector) -> Vector:
    """Return the shortest-arc quaternion that turns unit vector ``a`` onto ``b``."""
    axis = cross(a, b)
    w = 1.0 + float(np.dot(a, b))
    q = np.array([axis[0], axis[1], axis[2], w])
    return q / np.linalg.norm(q)
