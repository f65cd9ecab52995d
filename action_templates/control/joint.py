"""Joint-space motion for free-space transfers: a minimum-jerk path and computed torque."""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from .chain import chain_terms_into
from .state import RobotState, Vector, clip_torque, unpack


def minimum_jerk(duration_s: float, t: float) -> tuple[float, float, float]:
    """Return the share s of a minimum-jerk path covered at time ``t`` (s) of ``duration_s``
    and its rates ṡ (1/s), s̈ (1/s²): the path from q₀ to q₁ is q₀ + s (q₁ − q₀)."""
    tau = min(max(t / duration_s, 0.0), 1.0)
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    ds = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / duration_s
    dds = (60 * tau - 180 * tau**2 + 120 * tau**3) / duration_s**2
    return s, ds, dds


@dataclass(frozen=True)
class JointController:
    """τ = M(q) (q̈_d + K_d (q̇_d − q̇) + K_p (q_d − q)) + τ_bias, K_p = ω², K_d = 2ω."""

    bandwidth_rad_s: float = 30.0

    def torque(self, state: RobotState, q: Vector, dq: Vector, ddq: Vector) -> Vector:
        """Return joint torques (N·m) tracking q, q̇, q̈ (rad, rad/s, rad/s²)."""
        return computed_torque(state.packed, q, dq, ddq, self.bandwidth_rad_s)

    def path_torque(
        self, state: RobotState, start: Vector, delta: Vector, s: float, ds: float, dds: float
    ) -> Vector:
        """Return joint torques (N·m) tracking the point s, ṡ, s̈ of the path
        ``start`` + s ``delta`` (rad; :func:`minimum_jerk`): one compiled call."""
        torque = np.empty(start.size)
        path_torque(state.packed, start, delta, s, ds, dds, self.bandwidth_rad_s, torque)
        return torque


@numba.njit(cache=True, error_model="numpy")
def path_torque(
    state: Vector,
    start: Vector,
    delta: Vector,
    s: float,
    ds: float,
    dds: float,
    bandwidth: float,
    torque_out: Vector,
) -> None:
    """Write :func:`computed_torque` towards q_d = q₀ + s Δ, q̇_d = ṡ Δ, q̈_d = s̈ Δ into
    ``torque_out`` (an array passed in: a returned one costs numba a Python call to box)."""
    torque = computed_torque(state, start + s * delta, ds * delta, dds * delta, bandwidth)
    for k in range(torque.size):  # an element loop: a slice assignment compiles numba's message
        torque_out[k] = torque[k]


@numba.njit(cache=True, error_model="numpy")
def joint_step(
    chain: Vector,
    joints: Vector,
    mount: Vector,
    tool: Vector,
    offset: Vector,
    state: Vector,
    s: float,
    ds: float,
    dds: float,
    start: Vector,
    delta: Vector,
    bandwidth: Vector,
    torque_out: Vector,
    limits: Vector,
    clipped: Vector,
) -> tuple[float, float]:
    """Write the packed arm state into ``state`` (:func:`~.chain.chain_terms_into`), then
    :func:`path_torque` of it at the path's point s, ṡ, s̈ with the bandwidth
    ``bandwidth[0]`` (rad/s), and the torques clipped to ±``limits`` into ``clipped``
    (:func:`~.state.clip_torque`); return no spring and no feed-forward force (0, 0): one
    compiled call a step (:class:`~.state.CompiledStep`)."""
    chain_terms_into(chain, joints, mount, tool, offset, state)
    path_torque(state, start, delta, s, ds, dds, bandwidth[0], torque_out)
    clip_torque(torque_out, limits, clipped)
    return 0.0, 0.0


@numba.njit(cache=True, error_model="numpy")
def computed_torque(
    state: Vector, q_d: Vector, dq_d: Vector, ddq_d: Vector, bandwidth: float
) -> Vector:
    """Return M(q) (q̈_d + 2ω (q̇_d − q̇) + ω² (q_d − q)) + τ_bias from a packed arm state."""
    q, dq, _, _, _, bias, _, mass_matrix = unpack(state, q_d.size)
    w = bandwidth
    return mass_matrix @ (ddq_d + 2 * w * (dq_d - dq) + w * w * (q_d - q)) + bias
