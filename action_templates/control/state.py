"""What a controller reads each step and what it is asked to track (SI units, world frame)."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

Vector = NDArray[np.float64]


@numba.njit(cache=True, error_model="numpy")
def state_layout(dof: int) -> tuple[int, int, int, int, int, int, int, int, int]:
    """Return where each part of a packed arm state starts, and its size, for ``dof`` joints:
    q, q̇, tool position, quaternion, twist, bias torque, Jacobian (6 × n, row-major),
    mass matrix (n × n, row-major)."""
    q, dq = 0, dof
    position = 2 * dof
    orientation = position + 3
    twist = orientation + 4
    bias = twist + 6
    jacobian = bias + dof
    mass = jacobian + 6 * dof
    return q, dq, position, orientation, twist, bias, jacobian, mass, mass + dof * dof


@numba.njit(cache=True, error_model="numpy")
def unpack(
    packed: Vector, dof: int
) -> tuple[Vector, Vector, Vector, Vector, Vector, Vector, Vector, Vector]:
    """Return views of a packed arm state: q, q̇, position, quaternion, twist, bias torque,
    Jacobian (6 × n) and mass matrix (n × n)."""
    q, dq, position, orientation, twist, bias, jacobian, mass, size = state_layout(dof)
    return (
        packed[q:dq],
        packed[dq:position],
        packed[position:orientation],
        packed[orientation:twist],
        packed[twist:bias],
        packed[bias:jacobian],
        packed[jacobian:mass].reshape(6, dof),
        packed[mass:size].reshape(dof, dof),
    )


@numba.njit(cache=True, error_model="numpy")
def clip_torque(torque: Vector, limits: Vector, out: Vector) -> None:
    """Fill ``out`` with ``torque`` clipped to ±``limits`` (N·m), as ``np.clip`` does (a NaN
    stays NaN). Compiled, and returning nothing (a returned array costs numba a Python call
    to box it): numpy's clip took about 2 µs of the 1 kHz loop."""
    for i in range(torque.size):
        value, limit = torque[i], limits[i]
        out[i] = -limit if value < -limit else (limit if value > limit else value)


_layout = functools.cache(state_layout)  # the Python side's lookup, without a dispatch


def state_size(dof: int) -> int:
    """Return the length of a packed arm state for ``dof`` joints."""
    return _layout(dof)[-1]


class RobotState:
    """The arm at one instant, with the tool point's pose and its Jacobian.

    ``jacobian`` is 6 × n, linear rows over angular rows, for the tool point (m/rad per rad);
    ``bias_torque`` (N·m) holds gravity, Coriolis and centrifugal torques and the known
    payload's weight: the torque that keeps the arm where it is; ``twist`` is the tool's
    linear and angular velocity J q̇ (m/s, rad/s). ``tool_force_z`` is the vertical force
    the wrist's sensor reads, tared for the payload (N, up positive).

    The numbers live in one flat array, ``packed`` (:func:`state_layout`), which the
    compiled controllers take whole; the named parts are views of it.
    """

    __slots__ = ("dof", "packed", "tool_force_z")

    def __init__(self, packed: Vector, dof: int, tool_force_z: float = 0.0) -> None:
        self.packed = packed
        self.dof = dof
        self.tool_force_z = tool_force_z

    def _part(self, index: int, size: int) -> Vector:
        start = _layout(self.dof)[index]
        return self.packed[start : start + size]

    @property
    def q(self) -> Vector:
        """Return the joint angles, rad."""
        return self.packed[: self.dof]

    @property
    def dq(self) -> Vector:
        """Return the joint rates, rad/s."""
        return self.packed[self.dof : 2 * self.dof]

    @property
    def position(self) -> Vector:
        """Return the tool point's position, m."""
        return self._part(2, 3)

    @property
    def orientation(self) -> Vector:
        """Return the last link's orientation, quaternion x, y, z, w."""
        return self._part(3, 4)

    @property
    def twist(self) -> Vector:
        """Return the tool point's linear and angular velocity, m/s and rad/s."""
        return self._part(4, 6)

    @property
    def bias_torque(self) -> Vector:
        """Return the bias torque, N·m."""
        return self._part(5, self.dof)

    @property
    def jacobian(self) -> Vector:
        """Return the tool point's 6 × n Jacobian."""
        return self._part(6, 6 * self.dof).reshape(6, self.dof)

    @property
    def mass_matrix(self) -> Vector:
        """Return the joint-space inertia, kg·m²."""
        return self._part(7, self.dof * self.dof).reshape(self.dof, self.dof)


class CartesianTarget:
    """The desired tool pose, velocity and acceleration at one instant: ``position`` (m),
    ``orientation`` (quaternion x, y, z, w), ``velocity`` (m/s), ``acceleration`` (m/s²;
    both zero unless given). A plain class with slots, not a frozen dataclass: a line's
    target is made every step, and a frozen dataclass's fields cost about 1 µs to set."""

    __slots__ = ("acceleration", "orientation", "position", "velocity")

    def __init__(
        self,
        position: Vector,
        orientation: Vector,
        velocity: Vector | None = None,
        acceleration: Vector | None = None,
    ) -> None:
        self.position = position
        self.orientation = orientation
        self.velocity = np.zeros(3) if velocity is None else velocity
        self.acceleration = np.zeros(3) if acceleration is None else acceleration


class CompiledStep(NamedTuple):
    """A controller's step fused with the arm's state into one compiled call, for a loop
    that tests nothing between the two: ``kernel(chain, joints, mount, tool, offset,
    packed, *targets, *arrays, torque, limits, clipped)`` writes the packed arm state
    (:func:`~.chain.chain_terms_into`), the joint torques (N·m) and them clipped to
    ±``limits`` (:func:`clip_torque`), and returns the spring's and the feed-forward's
    vertical forces (N), as :class:`ControlOutput` holds them. ``targets`` are what
    ``targets(target)`` returns for the loop's target of the step; None: a
    :class:`CartesianTarget`'s position, orientation, velocity and acceleration."""

    kernel: Callable[..., tuple[float, float]]
    arrays: tuple[Vector, ...]
    targets: Callable[[Any], tuple[Any, ...]] | None = None


class ControlOutput(NamedTuple):
    """Joint torques (N·m) and the vertical forces behind them (N, +z up)."""

    torque: Vector
    feed_forward_z: float = 0.0
    spring_z: float = 0.0
