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

import numba
import numpy as np
from numpy.typing import NDArray

from .small_linalg import (
    cholesky,
    cholesky_solve,
    lower_inverse,
    product,
    symmetric_eigen,
    symmetric_product,
)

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
    (:func:`design_parts`)."""

    def __init__(self, dof: int) -> None:
        self.dof = dof
        self.workspace = np.zeros(design_size(dof))
        self.reset()

    def reset(self) -> None:
        """Forget the design: the next step computes it afresh."""
        design_q, _, _, _, modes = design_parts(self.workspace, self.dof)
        design_q[:] = np.nan
        modes[:] = np.eye(TASK)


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
    for k in range(q.size):  # noqa: SIM110 (a loop compiles to no temporaries; any() does not)
        if not abs(q[k] - design_q[k]) <= REDESIGN_RAD:  # NaN: never designed
            return True
    return False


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
    mobility = symmetric_product(jacobian, mobility_t)  # J M⁻¹ Jᵀ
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
    inertia = symmetric_product(inverse.T, inverse)  # L⁻ᵀ L⁻¹
    return mobility_t, inertia, inverse.T, root.T, True


@numba.njit(cache=True, error_model="numpy")
def refresh_task_inertia(
    q: Vector,
    jacobian: Vector,
    mass_matrix: Vector,
    design_q: Vector,
    mobility_t: Vector,
    inertia: Vector,
) -> tuple[bool, Vector, Vector, bool]:
    """Recompute M⁻¹ Jᵀ and Λ into a design's views (:func:`design_parts`) from the arm's
    q, J and M when :func:`needs_redesign` says so, and remember the joint angles; return
    whether it did, Λ's factor F and F⁻¹ (:func:`operational_inertia`), and whether the arm
    is regular."""
    if not needs_redesign(q, design_q):
        nothing = mass_matrix[:0, :0]  # a view: no allocation on the steps that reuse it
        return False, nothing, nothing, True
    fresh_mobility_t, fresh_inertia, factor, factor_inverse, regular = operational_inertia(
        jacobian, mass_matrix
    )
    mobility_t[:] = fresh_mobility_t
    inertia[:] = fresh_inertia
    design_q[:] = q
    return True, factor, factor_inverse, regular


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
    reduced = symmetric_product(factor_inverse, product(stiffness, factor_inverse.T))
    eigenvalues = symmetric_eigen(reduced, modes)  # F⁻¹ K F⁻ᵀ = U diag(λ) Uᵀ
    shape = product(factor, modes)  # F U
    gains = 2.0 * ratio * np.sqrt(np.maximum(eigenvalues, 0.0))
    return symmetric_product(shape * gains, shape.T)  # F U diag(2ξ√λ) Uᵀ Fᵀ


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
