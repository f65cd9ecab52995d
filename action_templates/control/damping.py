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

from .small_linalg import (
    cholesky,
    cholesky_solve,
    copy_into,
    lower_inverse,
    product,
    symmetric_eigen,
    symmetric_product,
    transposed,
)

Vector = NDArray[np.float64]

#: Below this ratio of the mobility's smallest to largest pivot the arm counts as singular.
SINGULAR_RCOND = 1e-6
#: Λ(q), M⁻¹ Jᵀ and the damping design are kept until a joint has moved this far from where
#: they were computed, rad: Λ changes by about 0.1 % over it. An insertion at 38 mm/s
#: computes them every 10–20 ms, a free-space move at 0.1 m/s every few steps.
REDESIGN_RAD = 1e-3


class TaskInertia:
    """Λ, M⁻¹ Jᵀ, the damping D and its modes, Λ's factor F and F⁻¹, of the joint angles
    they were computed at (NaN: not yet), in one array the compiled controllers refresh in
    place (:func:`design_parts`)."""

    def __init__(self, dof: int) -> None:
        self.dof = dof
        self.workspace = np.zeros(design_size(dof))
        self.reset()

    def reset(self) -> None:
        """Forget the design: the next step computes it afresh."""
        design_q, _, _, _, modes, _, _ = design_parts(self.workspace, self.dof)
        design_q[:] = np.nan
        modes[:] = np.eye(TASK)


#: The task space's dimension: position and orientation.
TASK = 6


@numba.njit(cache=True, error_model="numpy")
def design_size(dof: int) -> int:
    """Return the length of a :class:`TaskInertia` workspace for ``dof`` joints."""
    return dof + dof * TASK + 5 * TASK * TASK


@numba.njit(cache=True, error_model="numpy")
def design_parts(
    workspace: Vector, dof: int
) -> tuple[Vector, Vector, Vector, Vector, Vector, Vector, Vector]:
    """Return views of a design workspace: joint angles of the design, M⁻¹ Jᵀ (n × 6), Λ,
    D, D's modes, Λ's factor F and F⁻¹ (6 × 6 each; :func:`operational_inertia`)."""
    mobility = dof
    inertia = mobility + dof * TASK
    damping = inertia + TASK * TASK
    modes = damping + TASK * TASK
    factor = modes + TASK * TASK
    factor_inverse = factor + TASK * TASK
    return (
        workspace[:mobility],
        workspace[mobility:inertia].reshape(dof, TASK),
        workspace[inertia:damping].reshape(TASK, TASK),
        workspace[damping:modes].reshape(TASK, TASK),
        workspace[modes:factor].reshape(TASK, TASK),
        workspace[factor:factor_inverse].reshape(TASK, TASK),
        workspace[factor_inverse : factor_inverse + TASK * TASK].reshape(TASK, TASK),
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
    jacobian: Vector,
    mass_matrix: Vector,
    mobility_t: Vector,
    inertia: Vector,
    factor: Vector,
    factor_inverse: Vector,
) -> bool:
    """Write M⁻¹ Jᵀ, Λ and a factor F with Λ = F Fᵀ and F⁻¹ into the arrays given; return
    whether the arm is regular.

    Near a singularity (the mobility's Cholesky fails, or its squared smallest pivot falls
    below ``SINGULAR_RCOND`` × its largest diagonal entry) ``inertia`` receives the mobility
    J M⁻¹ Jᵀ itself (:func:`singular_inertia` pseudo-inverts it in place) and F, F⁻¹ are
    left alone.
    """
    n, dof = jacobian.shape
    joint_factor = np.empty((dof, dof))
    if not cholesky(mass_matrix, joint_factor):
        raise ValueError("the joint-space inertia is not positive definite")
    cholesky_solve(joint_factor, transposed(jacobian), mobility_t)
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
        copy_into(mobility, inertia)
        return False
    inverse = np.empty((n, n))
    lower_inverse(root, inverse)
    factor_t = transposed(inverse)  # F = L⁻ᵀ
    copy_into(symmetric_product(factor_t, inverse), inertia)  # L⁻ᵀ L⁻¹
    copy_into(factor_t, factor)
    copy_into(transposed(root), factor_inverse)  # F⁻¹ = Lᵀ
    return True


@numba.njit(cache=True, error_model="numpy")
def singular_inertia(inertia: Vector) -> None:
    """Turn the mobility that :func:`operational_inertia` leaves in ``inertia`` at a
    singularity into Λ, its pseudo-inverse (singular values under ``SINGULAR_RCOND`` × the
    largest dropped)."""
    copy_into(np.linalg.pinv(inertia, SINGULAR_RCOND), inertia)  # type: ignore[arg-type]


@numba.njit(cache=True, error_model="numpy")
def refresh_task_inertia(
    q: Vector,
    jacobian: Vector,
    mass_matrix: Vector,
    design_q: Vector,
    mobility_t: Vector,
    inertia: Vector,
    factor: Vector,
    factor_inverse: Vector,
) -> tuple[bool, bool]:
    """Recompute M⁻¹ Jᵀ, Λ, F and F⁻¹ into a design's views (:func:`design_parts`,
    :func:`operational_inertia`) from the arm's q, J and M when :func:`needs_redesign` says
    so, and remember the joint angles; return whether it did and whether the arm is
    regular."""
    if not needs_redesign(q, design_q):
        return False, True
    regular = operational_inertia(
        jacobian, mass_matrix, mobility_t, inertia, factor, factor_inverse
    )
    for k in range(q.size):
        design_q[k] = q[k]
    return True, regular


@numba.njit(cache=True, error_model="numpy")
def cartesian_inertia(jacobian: Vector, mass_matrix: Vector) -> Vector:
    """Return Λ = (J M⁻¹ Jᵀ)⁻¹, pseudo-inverted near singularities."""
    n, dof = jacobian.shape
    inertia = np.empty((n, n))
    parts = np.empty((dof, n)), np.empty((n, n)), np.empty((n, n))
    if not operational_inertia(jacobian, mass_matrix, parts[0], inertia, parts[1], parts[2]):
        singular_inertia(inertia)
    return inertia


@numba.njit(cache=True, error_model="numpy")
def damping_from_factor(
    stiffness: Vector,
    factor: Vector,
    factor_inverse: Vector,
    ratio: float,
    modes: Vector,
    damping: Vector,
) -> None:
    """Write D for Λ = F Fᵀ (module doc) into ``damping``; ``modes`` (orthogonal, n × n) is
    a warm start for the eigenvectors U and leaves holding them."""
    reduced = symmetric_product(factor_inverse, product(stiffness, transposed(factor_inverse)))
    eigenvalues = symmetric_eigen(reduced, modes)  # F⁻¹ K F⁻ᵀ = U diag(λ) Uᵀ
    shape = product(factor, modes)  # F U
    n = eigenvalues.size
    scaled = np.empty((n, n))  # F U diag(2ξ√λ)
    for j in range(n):
        gain = 2.0 * ratio * math.sqrt(0.0 if eigenvalues[j] < 0.0 else eigenvalues[j])
        for i in range(n):
            scaled[i, j] = shape[i, j] * gain
    copy_into(symmetric_product(scaled, transposed(shape)), damping)  # … Uᵀ Fᵀ


@numba.njit(cache=True, error_model="numpy")
def double_diagonal_damping(stiffness: Vector, inertia: Vector, damping_ratio: float) -> Vector:
    """Return D with damping ratio ξ on every mode of (Λ, K), from Λ itself."""
    n = inertia.shape[0]
    factor = np.empty((n, n))
    if not cholesky(inertia, factor):
        raise ValueError("the Cartesian inertia is not positive definite")
    inverse = np.empty((n, n))
    lower_inverse(factor, inverse)
    damping = np.empty((n, n))
    damping_from_factor(stiffness, factor, inverse, damping_ratio, np.eye(n), damping)
    return damping
