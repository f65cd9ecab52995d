"""Cartesian impedance control (paper eq. 1), optionally with the feed-forward of eq. 7.

    f_c = −K_x (x − x_d) − D_x (ẋ − ẋ_d) + Λ ẍ_d     [N, N·m]
    τ   = Jᵀ (f_c + f_d) + τ_null + τ_bias

K_x is diagonal (translational N/m, rotational N·m/rad); the orientation error comes from
quaternions (:func:`~.geometry.orientation_error`); D_x is designed by double
diagonalisation on the Cartesian inertia Λ(q) at every step (:mod:`.damping`). The damping
acts on the velocity error ẋ − ẋ_d and Λ ẍ_d feeds the desired acceleration forward: the
tracking form of eq. 1 (Ott 2008, *Cartesian Impedance Control of Redundant and
Flexible-Joint Robots*); the paper's regulation form is ẋ_d = ẍ_d = 0. Without it the arm
lags in the speed-up and overshoots in the slow-down, and plastic soil keeps the overshoot.
The nullspace term holds the elbow near a posture q₀ without disturbing the tool:
τ_null = Nᵀ (k_n (q₀ − q) − d_n q̇), N = I − J̄ J, J̄ = M⁻¹ Jᵀ Λ (dynamically
consistent). τ_bias holds gravity, Coriolis and the payload's weight.

Default gains. 1000 N/m translational stiffness: compliant, as the task needs — a spike
meeting a rock 10 mm off the line is pushed with 10 N, not the hundreds of newtons of a
position-controlled arm — yet stiff enough that the arm's own errors stay at a millimetre;
it lies inside the range Cartesian impedance controllers of light-weight arms are run at
for contact tasks (a few hundred to a few thousand N/m). 50 N·m/rad rotational stiffness
keeps the spike within a fraction of a degree of its target axis against the lateral
soil forces. Damping ratio 0.7 on every mode. None of these is tuned per soil.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numba
import numpy as np

from ..soil.tabulated import TabulatedForce
from .ahead import TABLE, VECTOR, StepKernel
from .chain import chain_terms_into
from .damping import TaskInertia, damping_from_factor, design_parts, refresh_task_inertia
from .feed_forward import AdaptiveFeedForward, SoilFeedForward, feed_forward_z
from .geometry import orientation_error
from .state import (
    CartesianTarget,
    CompiledStep,
    ControlOutput,
    RobotState,
    Vector,
    clip_torque,
    unpack,
)


@dataclass(frozen=True)
class ImpedanceGains:
    """Diagonal stiffness (N/m, N·m/rad), damping ratio and nullspace gains."""

    translational_n_m: tuple[float, float, float] = (1000.0, 1000.0, 1000.0)
    rotational_nm_rad: tuple[float, float, float] = (50.0, 50.0, 50.0)
    damping_ratio: float = 0.7
    nullspace_stiffness_nm_rad: float = 10.0
    nullspace_damping_nms_rad: float = 2.0

    def __post_init__(self) -> None:
        if min(*self.translational_n_m, *self.rotational_nm_rad) <= 0:
            raise ValueError("stiffnesses must be positive")
        if not 0.0 < self.damping_ratio <= 2.0:
            raise ValueError("damping ratio must lie in (0, 2]")

    def packed(self) -> Vector:
        """Return K_x's diagonal (N/m, N·m/rad), the damping ratio and the nullspace
        stiffness and damping, as the compiled controller reads them."""
        return np.array(
            [
                *self.translational_n_m,
                *self.rotational_nm_rad,
                self.damping_ratio,
                self.nullspace_stiffness_nm_rad,
                self.nullspace_damping_nms_rad,
            ]
        )


@numba.njit(cache=True, error_model="numpy")
def task_torque(
    q: Vector,
    dq: Vector,
    bias_torque: Vector,
    jacobian: Vector,
    mobility_t: Vector,
    inertia: Vector,
    wrench: Vector,
    posture: Vector,
    nullspace_stiffness: float,
    nullspace_damping: float,
    torque: Vector,
) -> None:
    """Write τ = Jᵀ f + Nᵀ (k (q₀ − q) − d q̇) + τ_bias (N·m) into ``torque`` for a task
    wrench f (N, N·m), with the dynamically consistent projector N = I − J̄ J,
    J̄ = M⁻¹ Jᵀ Λ: Nᵀ h = h − Jᵀ Λ (M⁻¹ Jᵀ)ᵀ h; the arm's parts from
    :func:`~.state.unpack`, Λ and M⁻¹ Jᵀ from :func:`~.damping.design_parts`."""
    dof = posture.size
    n = jacobian.shape[0]
    # torque: h, then + τ_bias + Jᵀ (f − Λ (M⁻¹ Jᵀ)ᵀ h)
    for k in range(dof):
        torque[k] = nullspace_stiffness * (posture[k] - q[k]) - nullspace_damping * dq[k]
    seen = np.zeros(n)  # (M⁻¹ Jᵀ)ᵀ h
    for i in range(n):
        for k in range(dof):
            seen[i] += mobility_t[k, i] * torque[k]
    net = np.empty(n)
    for i in range(n):
        net[i] = wrench[i]
        for j in range(n):
            net[i] -= inertia[i, j] * seen[j]
    for k in range(dof):
        torque[k] += bias_torque[k]
        for i in range(n):
            torque[k] += jacobian[i, k] * net[i]


#: Where the impedance kernel's settings start in its one array (:func:`impedance_settings`):
#: the gains (:meth:`ImpedanceGains.packed`, 9), the surface height (m), the feed-forward's
#: scale θ, the joint count, then the posture q₀ (rad), the law's depths (m), its forces (N).
GAINS, SURFACE_Z, FEED_SCALE, DOF, POSTURE = 0, 9, 10, 11, 12


def impedance_settings(
    gains: Vector, surface_z: float, scale: float, posture: Vector, law: TabulatedForce
) -> Vector:
    """Return what the impedance kernel reads besides the state, the target and the design,
    in one array (:data:`GAINS` …): one argument instead of six, each costing numba's
    dispatch about 0.06 µs a step."""
    head = [*gains, surface_z, scale, float(len(posture))]
    return np.concatenate([head, posture, law.depth_m, law.force_n])


@numba.njit(cache=True, error_model="numpy")
def impedance_torque(
    state: Vector,
    target_position: Vector,
    target_orientation: Vector,
    target_velocity: Vector,
    target_acceleration: Vector,
    settings: Vector,
    design: Vector,
    torque_out: Vector,
) -> tuple[float, float]:
    """Write eq. 1's joint torques (N·m) into ``torque_out`` and return its spring's vertical
    force and the feed-forward f_d,3 (N) for one step (module doc) from a packed arm
    ``state`` (:class:`~.state.RobotState`; the torques written into an array passed in: a
    returned array costs numba a Python call to box it);
    ``settings`` (:func:`impedance_settings`) hold K_x's diagonal, the damping ratio and the
    nullspace stiffness and damping (:meth:`ImpedanceGains.packed`), the posture, and what
    f_d,3 is made of: eq. 7 for the sampled law, the surface height (m) and the scale θ
    (0: none; :func:`~.feed_forward.feed_forward_z`). Λ, M⁻¹ Jᵀ, D and D's modes (a warm
    start for the next design) in ``design`` (:class:`~.damping.TaskInertia`) are refreshed
    in place when a joint has moved over :data:`~.damping.REDESIGN_RAD`."""
    dof = int(settings[DOF])
    gains = settings[GAINS:SURFACE_Z]
    posture = settings[POSTURE : POSTURE + dof]
    samples = (settings.size - POSTURE - dof) // 2
    law_depth_m = settings[POSTURE + dof : POSTURE + dof + samples]
    law_force_n = settings[POSTURE + dof + samples :]
    surface_z, feed_scale = settings[SURFACE_Z], settings[FEED_SCALE]
    q, dq, position, orientation, twist, bias_torque, jacobian, mass_matrix = unpack(state, dof)
    design_q, mobility_t, inertia, damping, modes, factor, factor_inverse = design_parts(
        design, dof
    )
    stiffness, damping_ratio = gains[:6], gains[6]
    nullspace_stiffness, nullspace_damping = gains[7], gains[8]
    turn = orientation_error(orientation, target_orientation)
    spring = np.empty(6)  # −K e
    velocity_error = np.empty(6)
    for i in range(6):
        error = position[i] - target_position[i] if i < 3 else turn[i - 3]
        spring[i] = -stiffness[i] * error
        velocity_error[i] = twist[i] - target_velocity[i] if i < 3 else twist[i]
    redesigned, regular = refresh_task_inertia(
        q, jacobian, mass_matrix, design_q, mobility_t, inertia, factor, factor_inverse
    )
    if redesigned:
        if not regular:
            raise ValueError("the arm is at a kinematic singularity: no Cartesian damping")
        stiffness_matrix = np.zeros((6, 6))  # K_x
        for i in range(6):
            stiffness_matrix[i, i] = stiffness[i]
        damping_from_factor(stiffness_matrix, factor, factor_inverse, damping_ratio, modes, damping)
    wrench = spring.copy()  # − D (ẋ − ẋ_d) + Λ ẍ_d, and the feed-forward
    for i in range(6):
        for j in range(6):
            wrench[i] -= damping[i, j] * velocity_error[j]
        for j in range(3):
            wrench[i] += inertia[i, j] * target_acceleration[j]
    feed_z = feed_forward_z(target_position[2], surface_z, feed_scale, law_depth_m, law_force_n)
    wrench[2] += feed_z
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
    return spring[2], feed_z


@numba.njit(cache=True, error_model="numpy")
def impedance_step(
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
    settings: Vector,
    design: Vector,
    torque_out: Vector,
    limits: Vector,
    clipped: Vector,
) -> tuple[float, float]:
    """Write the packed arm state into ``state`` (:func:`~.chain.chain_terms_into`), then
    :func:`impedance_torque` of it and the torques clipped to ±``limits`` into ``clipped``
    (:func:`~.state.clip_torque`): one compiled call a step (:class:`~.state.CompiledStep`)
    instead of three and the Python between them."""
    chain_terms_into(chain, joints, mount, tool, offset, state)
    forces = impedance_torque(
        state,
        target_position,
        target_orientation,
        target_velocity,
        target_acceleration,
        settings,
        design,
        torque_out,
    )
    clip_torque(torque_out, limits, clipped)
    return forces


#: The kernel and the argument types :meth:`ImpedanceController.command` passes: eight
#: C-contiguous float arrays.
STEP_KERNEL = StepKernel(impedance_torque, (VECTOR,) * 8)
#: The fused kernel and the argument types the loop passes it
#: (:meth:`ImpedanceController.compiled_step`): the chain's table, then 14 C-contiguous
#: float arrays.
FUSED_KERNEL = StepKernel(impedance_step, (TABLE, *(VECTOR,) * 14))


@dataclass
class ImpedanceController:
    """Eq. 1 in 6-DoF; with ``feed_forward`` set, the paper's impedance_ff."""

    posture: Vector
    gains: ImpedanceGains = field(default_factory=ImpedanceGains)
    feed_forward: SoilFeedForward | AdaptiveFeedForward | None = None
    _settings: Vector = field(init=False, repr=False)
    _design: TaskInertia = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._design = TaskInertia(len(self.posture))
        feed = self.feed_forward
        # Without a feed-forward the kernel takes θ = 0 and a law it never reads.
        law = feed.law if feed is not None else TabulatedForce("none", np.zeros(2), np.zeros(2))
        self._settings = impedance_settings(
            self.gains.packed(),
            0.0 if feed is None else feed.surface_z,
            0.0 if feed is None else feed.scale,
            np.asarray(self.posture, dtype=float),
            law,
        )
        #: Whether θ may change as the controller runs: any feed-forward but eq. 7's fixed law
        #: is updated and read every step.
        self._learns = feed is not None and not isinstance(feed, SoilFeedForward)

    @property
    def name(self) -> str:
        """Return ``impedance``, or the name its feed-forward gives (``impedance_ff``,
        ``impedance_aff``)."""
        return "impedance" if self.feed_forward is None else self.feed_forward.controller_name

    def reset(self) -> None:
        """Start the feed-forward's estimate again, if it has one."""
        self._design.reset()
        if self.feed_forward is not None:
            self.feed_forward.reset()

    def compiled_step(self, dt: float) -> CompiledStep | None:
        """Return :meth:`command` fused with the arm's state (:func:`impedance_step`), or
        None when the feed-forward learns (it updates θ in Python from each state, between
        the state and the kernel)."""
        del dt
        if self._learns:
            return None
        return CompiledStep(impedance_step, (self._settings, self._design.workspace))

    def command(self, state: RobotState, target: CartesianTarget, dt: float) -> ControlOutput:
        """Return the joint torques for one control step of ``dt`` seconds."""
        del dt
        settings = self._settings
        feed = self.feed_forward
        if self._learns and feed is not None:  # a fixed law's θ stays as packed
            feed.update(state)
            settings[FEED_SCALE] = feed.scale
        torque = np.empty(len(self.posture))
        spring_z, feed_z = impedance_torque(
            state.packed,
            target.position,
            target.orientation,
            target.velocity,
            target.acceleration,
            settings,
            self._design.workspace,
            torque,
        )
        return ControlOutput(torque, feed_z, spring_z)
