"""What a controller reads each step and what it is asked to track (SI units, world frame)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

Vector = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class RobotState:
    """The arm at one instant, with the tool point's pose and its Jacobian.

    ``jacobian`` is 6 × n, linear rows over angular rows, for the tool point (m/rad per rad);
    ``bias_torque`` (N·m) holds gravity, Coriolis and centrifugal torques and the known
    payload's weight: the torque that keeps the arm where it is; ``twist`` is the tool's
    linear and angular velocity J q̇ (m/s, rad/s). ``tool_force_z`` is the vertical force
    the wrist's sensor reads, tared for the payload (N, up positive).
    """

    q: Vector
    dq: Vector
    position: Vector
    orientation: Vector  # quaternion x, y, z, w
    jacobian: Vector
    mass_matrix: Vector
    bias_torque: Vector
    twist: Vector
    tool_force_z: float = 0.0


@dataclass(frozen=True)
class CartesianTarget:
    """The desired tool pose, velocity and acceleration at one instant."""

    position: Vector
    orientation: Vector  # quaternion x, y, z, w
    velocity: Vector = field(default_factory=lambda: np.zeros(3))
    acceleration: Vector = field(default_factory=lambda: np.zeros(3))


@dataclass(frozen=True)
class ControlOutput:
    """Joint torques (N·m) and the vertical forces behind them (N, +z up)."""

    torque: Vector
    feed_forward_z: float = 0.0
    spring_z: float = 0.0
