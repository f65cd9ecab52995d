"""Stiff Cartesian tracking, the paper's reference "state-space" controller.

Operational-space computed torque with integral action (Khatib 1987):

    a = ẍ_d + K_d (ẋ_d − ẋ) + K_p e + K_i ∫ e dt       (6-D: m/s² and rad/s²)
    τ = Jᵀ Λ a + τ_null + τ_bias

with e the pose error (position, and the quaternion orientation error). The integral runs
on all six axes: a static load at the tool (the soil) needs a wrench whose Λ-coupled
torques only a rotational integral can cancel; with translation alone they would tilt it.

The gains place a triple pole at −ω (K_p = 3ω², K_d = 3ω, K_i = ω³) on every axis,
ω = 50 rad/s,
about 8 Hz: the arm behaves like a position-controlled one, whose integral action removes
the steady-state error the soil force would leave (the paper measures under 1 mm). The
nullspace term is the impedance controller's.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numba
import numpy as np

from .ahead import TABLE, VECTOR, StepKernel
from .chain import chain_terms_into
from .damping import TaskInertia, design_parts, refresh_task_inertia, singular_inertia
from .geometry import orientation_error
from .impedance import task_torque
from .state import (
    CartesianTarget,
    CompiledStep,
    ControlOutput,
    RobotState,
    Vector,
    clip_torque,
    unpack,
)


@dataclass
class StateSpaceController:
    """Stiff PID tracking of the Cartesian line in operational space."""

    posture: Vector
    bandwidth_rad_s: float = 50.0
    nullspace_stiffness_nm_rad: float = 10.0
    nullspace_damping_nms_rad: float = 2.0
    integral_limit: float = 0.05
    _integral: Vector = field(default_factory=lambda: np.zeros(6), init=False, repr=False)
    _design: TaskInertia = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._design = TaskInertia(len(self.posture))

    name = "state_space"

    def reset(self) -> None:
        """Clear the integral of the pose error."""
        self._integral[:] = 0.0
        self._design.reset()

    def compiled_step(self, dt: float) -> CompiledStep:
        """Return :meth:`command` for steps of ``dt`` seconds fused with the arm's state
        (:func:`state_space_step`; its scalars and the posture packed as
        :func:`state_space_step` reads them, from the fields as they are now)."""
        settings = np.array(
            [
                dt,
                self.integral_limit,
                self.bandwidth_rad_s,
                self.nullspace_stiffness_nm_rad,
                self.nullspace_damping_nms_rad,
                *self.posture,
            ]
        )
        return CompiledStep(state_space_step, (self._integral, self._design.workspace, settings))

    def command(self, state: RobotState, target: CartesianTarget, dt: float) -> ControlOutput:
        """Return the joint torques for one control step of ``dt`` seconds."""
        torque = np.empty(len(self.posture))
        spring_z = state_space_torque(
            state.packed,
            target.position,
            target.orientation,
            target.velocity,
            target.acceleration,
            self._integral,
            self._design.workspace,
            dt,
            self.integral_limit,
            self.bandwidth_rad_s,
            self.posture,
            self.nullspace_stiffness_nm_rad,
            self.nullspace_damping_nms_rad,
            torque,
        )
        return ControlOutput(torque, 0.0, spring_z)


@numba.njit(cache=True, error_model="numpy")
def state_space_torque(
    state: Vector,
    target_position: Vector,
    target_orientation: Vector,
    target_velocity: Vector,
    target_acceleration: Vector,
    integral: Vector,
    design: Vector,
    dt: float,
    integral_limit: float,
    bandwidth: float,
    posture: Vector,
    nullspace_stiffness: float,
    nullspace_damping: float,
    torque_out: Vector,
) -> float:
    """Write the joint torques (N·m) into ``torque_out`` (no array for numba to box) and
    return the task wrench's vertical force (N) for one step,
    advancing the error's ``integral`` in place (module doc); ``state`` is the packed arm
    state (:class:`~.state.RobotState`). Λ and M⁻¹ Jᵀ are refreshed in place when a joint
    has moved over :data:`~.damping.REDESIGN_RAD` (``design``, a
    :class:`~.damping.TaskInertia` workspace)."""
    dof = posture.size
    q, dq, position, orientation, twist, bias_torque, jacobian, mass_matrix = unpack(state, dof)
    design_q, mobility_t, inertia, _, _, factor, factor_inverse = design_parts(design, dof)
    w = bandwidth
    turn = orientation_error(orientation, target_orientation)
    acceleration = np.empty(6)
    for i in range(6):
        error = target_position[i] - position[i] if i < 3 else -turn[i - 3]
        integral[i] = min(max(integral[i] + error * dt, -integral_limit), integral_limit)
        acceleration[i] = 3 * w * w * error + w**3 * integral[i] - 3 * w * twist[i]
        if i < 3:
            acceleration[i] += target_acceleration[i] + 3 * w * target_velocity[i]
    redesigned, regular = refresh_task_inertia(
        q, jacobian, mass_matrix, design_q, mobility_t, inertia, factor, factor_inverse
    )
    if redesigned and not regular:  # Λ: the mobility's pseudo-inverse
        singular_inertia(inertia)
    wrench = np.zeros(6)
    for i in range(6):
        for j in range(6):
            wrench[i] += inertia[i, j] * acceleration[j]
    task_torque(
        q,
        dq,
        bias_torque,
        jacobian,
        mobility_t,
        inertia,
        wrench,
        posture,
        nullspace_stiffness,
        nullspace_damping,
        torque_out,
    )
    return wrench[2]


@numba.njit(cache=True, error_model="numpy")
def state_space_step(
    chain: Vector,
    joints: Vector,
    mount: Vector,
    tool: Vector,
    offset: Vector,
    state: Vector,
    target_position: Vector,
    target_orientation: Vector,
    target_velocity: Vector,
    target_acceleration: Vector,
    integral: Vector,
    design: Vector,
    settings: Vector,
    torque_out: Vector,
    limits: Vector,
    clipped: Vector,
) -> tuple[float, float]:
    """Write the packed arm state into ``state`` (:func:`~.chain.chain_terms_into`), then
    :func:`state_space_torque` of it and the torques clipped to ±``limits`` into
    ``clipped`` (:func:`~.state.clip_torque`), and return its vertical force (N) and no
    feed-forward (0): one compiled call a step (:class:`~.state.CompiledStep`). ``settings``
    hold dt (s), the integral's limit, the bandwidth (rad/s), the nullspace stiffness and
    damping, then the posture (rad) (:meth:`StateSpaceController.compiled_step`)."""
    chain_terms_into(chain, joints, mount, tool, offset, state)
    spring_z = state_space_torque(
        state,
        target_position,
        target_orientation,
        target_velocity,
        target_acceleration,
        integral,
        design,
        settings[0],
        settings[1],
        settings[2],
        settings[5:],
        settings[3],
        settings[4],
        torque_out,
    )
    clip_torque(torque_out, limits, clipped)
    return spring_z, 0.0


#: The fused kernel and the argument types the loop passes it
#: (:meth:`StateSpaceController.compiled_step`): the chain's table, then 15
#: C-contiguous float arrays.
FUSED_KERNEL = StepKernel(state_space_step, (TABLE, *(VECTOR,) * 15))
