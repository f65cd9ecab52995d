"""The Cartesian inertia and damping by double diagonalisation (Albu-Schäffer, Ott, Frese,
Hirzinger 2003).

With the Cartesian inertia Λ = (J M⁻¹ Jᵀ)⁻¹ (kg, kg·m²) and the stiffness K, solve the
generalised eigenproblem K v = λ Λ v. Its eigenvectors V satisfy Vᵀ Λ V = I and
Vᵀ K V = diag(λ), so with Q = V⁻¹: Λ = Qᵀ Q, K = Qᵀ diag(λ) Q, and the damping
D = Qᵀ diag(2 ξ √λ) Q makes every mode of the spring-mass system Λ ẍ + D ẋ + K x = 0
damped with ratio ξ. It is solved through a factor Λ = F Fᵀ: with
F⁻¹ K F⁻ᵀ = U diag(λ) Uᵀ, V = F⁻ᵀ U and D = F U diag(2 ξ √λ) Uᵀ Fᵀ. The controllers take
F from the Cholesky factor of the mobility J M⁻¹ Jᵀ = L Lᵀ, so Λ = L⁻ᵀ L⁻¹ and F = L⁻ᵀ,
F⁻¹ = Lᵀ: one factorisation a step for both Λ and D.

Compiled with numba (cached on disk) for the 1 kHz loop; callable from Python alike.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from .small_linalg import cholesky, cholesky_solve, lower_inverse, symmetric_eigen

Vector = NDArray[np.float64]

#: Below this ratio of the mobility's smallest to largest pivot the arm counts as singular.
SINGULAR_RCOND = 1e-6
#: Λ(q), M⁻¹ Jᵀ and the damping design are kept until a joint has moved this far from where
#: they were computed, rad: Λ changes by about 0.1 % over it. An insertion at 38 mm/s
#: computes them every 10–20 ms, a free-space move at 0.1 m/s every few steps.
REDESIGN_RAD = 1e-3


class TaskInertia:
    """Λ, M⁻¹ Jᵀ, the damping D and its modes, of the joint angles they were computed at
    (NaN: not yet), in one array the compiled controllers refresh in place
    (:func:`design_parts`); the attributes are views of it."""

    def __init__(self, dof: int) -> None:
        self.workspace = np.zeros(design_size(dof))
        self.design_q, self.mobility_t, self.inertia, self.damping, self.modes = design_parts(
            self.workspace, dof
        )
        self.reset()

    def reset(self) -> None:
        """Forget the design: the next step computes it afresh."""
        self.design_q[:] = np.nan
        self.modes[:] = np.eye(TASK)


#: The task space's dimension: position and orientation.
TASK = 6


@numba.njit(cache=True, error_model="numpy")
def design_size(dof: int) -> int:
    """Return the length of a :class:`TaskInertia` workspace for ``dof`` joints."""
    return dof + dof * TASK + 3 * TASK * TASK


@numba.njit(cache=True, error_model="numpy")
def design_parts(workspace: Vector, dof: int) -> tuple[Vector, Vector, Vector, Vector, Vector]:
    """Return views of a design workspace: joint angles of the design, M⁻¹ Jᵀ (n × 6), Λ,
    D and D's modes (6 × 6 each)."""
    mobility = dof
    inertia = mobility + dof * TASK
    damping = inertia + TASK * TASK
    modes = damping + TASK * TASK
    return (
        workspace[:mobility],
        workspace[mobility:inertia].reshape(dof, TASK),
        workspace[inertia:damping].reshape(TASK, TASK),
        workspace[damping:modes].reshape(TASK, TASK),
        workspace[modes : modes + TASK * TASK].reshape(TASK, TASK),
    )


@numba.njit(cache=True, error_model="numpy")
def needs_redesign(q: Vector, design_q: Vector) -> bool:
    """Return whether no design exists yet or a joint has moved over ``REDESIGN_RAD``."""
    return not np.all(np.abs(q - design_q) <= REDESIGN_RAD)  # NaN: never designed


@numba.njit(cache=True, error_model="numpy")
def operational_inertia(
    jacobian: Vector, mass_matrix: Vector
) -> tuple[Vector, Vector, Vector, Vector, bool]:
    """Return M⁻¹ Jᵀ, Λ, a factor F with Λ = F Fᵀ and F⁻¹, and whether the arm is regular.

    Near a singularity (the mobility's Cholesky fails, or its squared smallest pivot falls
    below ``SINGULAR_RCOND`` × its largest diagonal entry) Λ is the mobility's
    pseudo-inverse and F is not formed (zeros).
    """
    n, dof = jacobian.shape
    factor = np.empty((dof, dof))
    if not cholesky(mass_matrix, factor):
        raise ValueError("the joint-space inertia is not positive definite")
    mobility_t = np.empty((dof, n))
    cholesky_solve(factor, jacobian.T, mobility_t)
    mobility = np.empty((n, n))  # J M⁻¹ Jᵀ
    for i in range(n):
        for j in range(i, n):
            total = 0.0
            for k in range(dof):
                total += jacobian[i, k] * mobility_t[k, j]
            mobility[i, j] = mobility[j, i] = total
    root = np.empty((n, n))
    regular = cholesky(mobility, root)
    if regular:
        smallest, largest = np.inf, 0.0
        for i in range(n):
            smallest = min(smallest, root[i, i] * root[i, i])
            largest = max(largest, mobility[i, i])
        regular = smallest >= SINGULAR_RCOND * largest
    if not regular:
        inertia = np.ascontiguousarray(np.linalg.pinv(mobility, SINGULAR_RCOND))
        return mobility_t, inertia, np.zeros((n, n)), np.zeros((n, n)), False
    inverse = np.empty((n, n))
    lower_inverse(root, inverse)
    inertia = np.empty((n, n))  # L⁻ᵀ L⁻¹, L⁻¹ lower triangular
    for i in range(n):
        for j in range(i, n):
            total = 0.0
            for k in range(j, n):
                total += inverse[k, i] * inverse[k, j]
            inertia[i, j] = inertia[j, i] = total
    return mobility_t, inertia, inverse.T, root.T, True


@numba.njit(cache=True, error_model="numpy")
def cartesian_inertia(jacobian: Vector, mass_matrix: Vector) -> Vector:
    """Return Λ = (J M⁻¹ Jᵀ)⁻¹, pseudo-inverted near singularities."""
    return operational_inertia(jacobian, mass_matrix)[1]


@numba.njit(cache=True, error_model="numpy")
def damping_from_factor(
    stiffness: Vector, factor: Vector, factor_inverse: Vector, ratio: float, modes: Vector
) -> Vector:
    """Return D for Λ = F Fᵀ (module doc); ``modes`` (orthogonal, n × n) is a warm start for
    the eigenvectors U and leaves holding them."""
    n = stiffness.shape[0]
    scaled = np.empty((n, n))  # K F⁻ᵀ
    for a in range(n):
        for j in range(n):
            total = 0.0
            for b in range(n):
                total += stiffness[a, b] * factor_inverse[j, b]
            scaled[a, j] = total
    reduced = np.empty((n, n))  # F⁻¹ K F⁻ᵀ
    for i in range(n):
        for j in range(i, n):
            total = 0.0
            for a in range(n):
                total += factor_inverse[i, a] * scaled[a, j]
            reduced[i, j] = reduced[j, i] = total
    eigenvalues = symmetric_eigen(reduced, modes)
    shape = np.empty((n, n))  # F U
    for i in range(n):
        for k in range(n):
            total = 0.0
            for a in range(n):
                total += factor[i, a] * modes[a, k]
            shape[i, k] = total
    gains = np.empty(n)
    for k in range(n):
        gains[k] = 2.0 * ratio * math.sqrt(max(eigenvalues[k], 0.0))
    damping = np.empty((n, n))
    for i in range(n):
        for j in range(i, n):
            total = 0.0
            for k in range(n):
                total += shape[i, k] * shape[j, k] * gains[k]
            damping[i, j] = damping[j, i] = total
    return damping


@numba.njit(cache=True, error_model="numpy")
def double_diagonal_damping(stiffness: Vector, inertia: Vector, damping_ratio: float) -> Vector:
    """Return D with damping ratio ξ on every mode of (Λ, K), from Λ itself."""
    n = inertia.shape[0]
    factor = np.empty((n, n))
    if not cholesky(inertia, factor):
        raise ValueError("the Cartesian inertia is not positive definite")
    inverse = np.empty((n, n))
    lower_inverse(factor, inverse)
    return damping_from_factor(stiffness, factor, inverse, damping_ratio, np.eye(n))
