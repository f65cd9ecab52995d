"""The KUKA LBR iiwa 7-DoF arm of ``pybullet_data``, torque-controlled.

The default velocity motors are switched off (VELOCITY_CONTROL with zero force), the URDF's
joint damping and PyBullet's default link damping are set to zero so that inverse dynamics
matches the simulated arm, and torques are set every step (TORQUE_CONTROL lasts one step).

The controllers' view of the arm — tool pose, Jacobian, mass matrix, bias torque — comes
from a compiled serial-chain model (:mod:`~..control.chain`) built from the kinematics and
inertias PyBullet loaded, not from PyBullet's own queries: one call of about a microsecond
for what three queries did in over a hundred. The tests hold the model to those queries.
Lengths in m, angles in rad, torques in N·m.
"""

from __future__ import annotations

import numpy as np
import pybullet
from numpy.typing import NDArray

from ..control.chain import (
    BASE_POSITION,
    BASE_ROTATION,
    GRAVITY,
    MOUNT_SIZE,
    PAYLOAD_COM,
    PAYLOAD_MASS,
    SerialChain,
    chain_terms,
)
from ..control.geometry import orientation_error
from ..control.state import RobotState

Vector = NDArray[np.float64]

#: No offset of the observer's frame, m.
ORIGIN = np.zeros(3)
#: The arm's model: KUKA's LBR iiwa 7-DoF light-weight arm as ``pybullet_data`` ships it.
ARM_URDF = "kuka_iiwa/model.urdf"
ORIGIN.flags.writeable = False
#: A posture with the flange pointing down in front of the base, rad.
READY_POSTURE = np.array([0.0, 0.55, 0.0, -1.55, 0.0, 1.05, 0.0])


class Arm:
    """The simulated arm: kinematics, dynamics and torque commands for a tool point."""

    def __init__(self, client: int, base_position: tuple[float, float, float] = (0, 0, 0)):
        self.client = client
        self.body = pybullet.loadURDF(
            ARM_URDF,
            basePosition=base_position,
            useFixedBase=True,
            physicsClientId=client,
        )
        self.joints = list(range(pybullet.getNumJoints(self.body, physicsClientId=client)))
        self._dof = len(self.joints)
        self.flange_link = self.joints[-1]
        for j in self.joints:
            pybullet.changeDynamics(
                self.body,
                j,
                jointDamping=0.0,
                linearDamping=0.0,
                angularDamping=0.0,
                physicsClientId=client,
            )
            pybullet.setJointMotorControl2(
                self.body, j, pybullet.VELOCITY_CONTROL, force=0.0, physicsClientId=client
            )
        info = pybullet.getDynamicsInfo(self.body, self.flange_link, physicsClientId=client)
        self._inertial_position = np.array(info[3])
        self._inertial_rotation = _matrix(info[4])
        self.model = self._serial_chain()
        self._chain = self.model.packed()
        #: The base's pose, the payload and gravity as the chain reads them.
        self._mount = np.zeros(MOUNT_SIZE)
        self._mount[GRAVITY] = -float(
            pybullet.getPhysicsEngineParameters(physicsClientId=client)["gravityAccelerationZ"]
        )
        self._read_base_pose()
        #: q then q̇ as the last :meth:`robot_state` read them (rad, rad/s), reused each step.
        self._joints = np.zeros(2 * self._dof)

    def _serial_chain(self) -> SerialChain:
        """Return the arm's kinematics and inertias as PyBullet holds them.

        PyBullet gives each joint's frame relative to its parent's centre-of-mass frame
        (the base's pose is that frame's) and each link's inertia as a diagonal in a
        principal frame placed in the link frame."""
        client = self.client
        n = len(self.joints)
        joint_rotation, joint_position = np.empty((n, 3, 3)), np.empty((n, 3))
        axis, mass = np.empty((n, 3)), np.empty(n)
        com, inertia = np.empty((n, 3)), np.empty((n, 3, 3))
        frames = {-1: (np.eye(3), np.zeros(3))}  # each link's centre-of-mass frame in it
        for j in self.joints:
            info = pybullet.getJointInfo(self.body, j, physicsClientId=client)
            parent_rotation, parent_com = frames[info[16]]
            joint_position[j] = parent_com + parent_rotation @ np.array(info[14])
            # PyBullet reports the joint frame's orientation inverted (checked in the tests).
            joint_rotation[j] = parent_rotation @ _matrix(info[15]).T
            axis[j] = np.array(info[13]) / np.linalg.norm(info[13])
            dynamics = pybullet.getDynamicsInfo(self.body, j, physicsClientId=client)
            principal = _matrix(dynamics[4])
            mass[j], com[j] = dynamics[0], dynamics[3]
            inertia[j] = principal @ np.diag(dynamics[2]) @ principal.T
            frames[j] = (principal, com[j])
        return SerialChain(joint_rotation, joint_position, axis, mass, com, inertia)

    def _read_base_pose(self) -> None:
        position, orientation = pybullet.getBasePositionAndOrientation(
            self.body, physicsClientId=self.client
        )
        self._mount[BASE_POSITION : BASE_POSITION + 3] = position
        self._mount[BASE_ROTATION : BASE_ROTATION + 9] = _matrix(orientation).ravel()

    @property
    def gravity_m_s2(self) -> float:
        """Return the world's gravity, m/s² (along −z)."""
        return float(self._mount[GRAVITY])

    def set_base_pose(self, position: Vector, orientation: Vector) -> None:
        """Put the arm's base at a world position (m) and quaternion (x, y, z, w)."""
        pybullet.resetBasePositionAndOrientation(
            self.body, list(position), list(orientation), physicsClientId=self.client
        )
        self._read_base_pose()

    def state(
        self,
        joints: Vector,
        point_link: Vector,
        offset: Vector = ORIGIN,
        tool_force_z: float = 0.0,
    ) -> RobotState:
        """Return the controller's view of the arm at joint angles and rates ``joints``
        (q then q̇) for a point in link 7's frame (:func:`~..control.chain.chain_terms`)."""
        packed = chain_terms(
            self._chain,
            joints,
            self._mount,
            point_link,
            offset,
        )
        return RobotState(packed, self._dof, tool_force_z)

    def terms(
        self, q: Vector, dq: Vector, point_link: Vector
    ) -> tuple[Vector, Vector, Vector, Vector, Vector, Vector]:
        """Return a link-7 point's world position and link 7's quaternion, the point's
        Jacobian, M(q), the bias torque with the payload's weight, and the point's twist."""
        state = self.state(np.concatenate([q, dq]), np.asarray(point_link, dtype=float))
        return (
            state.position,
            state.orientation,
            state.jacobian,
            state.mass_matrix,
            state.bias_torque,
            state.twist,
        )

    @property
    def dof(self) -> int:
        """Return the number of joints (7)."""
        return self._dof

    def joint_limits(self) -> tuple[Vector, Vector]:
        """Return the lower and upper joint limits, rad."""
        info = [
            pybullet.getJointInfo(self.body, j, physicsClientId=self.client) for j in self.joints
        ]
        return np.array([i[8] for i in info]), np.array([i[9] for i in info])

    def reset(self, q: Vector, dq: Vector | None = None) -> None:
        """Put the arm at joint angles ``q`` (rad), at rest or moving at ``dq`` (rad/s)."""
        rates = np.zeros(len(self.joints)) if dq is None else dq
        for j, angle, rate in zip(self.joints, q, rates, strict=True):
            pybullet.resetJointState(
                self.body, j, float(angle), float(rate), physicsClientId=self.client
            )

    def joint_state(self) -> tuple[Vector, Vector]:
        """Return joint angles (rad) and velocities (rad/s)."""
        states = pybullet.getJointStates(self.body, self.joints, physicsClientId=self.client)
        return np.array([s[0] for s in states]), np.array([s[1] for s in states])

    def link_point_in_inertial_frame(self, point_link: Vector) -> Vector:
        """Return a point given in link 7's frame in its inertial (centre-of-mass) frame.

        PyBullet's constraints take their frames relative to the centre of mass; its
        Jacobian takes the point in the link frame itself (checked against finite
        differences in the tests)."""
        return self._inertial_rotation.T @ (np.asarray(point_link) - self._inertial_position)

    def flange_pose(self) -> tuple[Vector, Vector]:
        """Return link 7's frame position (m) and quaternion (x, y, z, w) in the world."""
        state = pybullet.getLinkState(
            self.body, self.flange_link, computeForwardKinematics=True, physicsClientId=self.client
        )
        return np.array(state[4]), np.array(state[5])

    def point_pose(self, point_link: Vector) -> tuple[Vector, Vector]:
        """Return the world position of a point in link 7's frame and link 7's orientation."""
        position, orientation = self.flange_pose()
        return position + _matrix(orientation) @ np.asarray(point_link), orientation

    def jacobian(self, q: Vector, point_link: Vector) -> Vector:
        """Return the 6 × n Jacobian (linear over angular rows) of a point in link 7's frame."""
        return self.terms(q, np.zeros(self.dof), point_link)[2]

    def bias_torque(self, q: Vector, dq: Vector) -> Vector:
        """Return gravity, Coriolis and centrifugal torques, plus the payload's weight, N·m."""
        return self.terms(q, dq, np.zeros(3))[4]

    def set_payload(self, mass_kg: float, com_link_m: Vector) -> None:
        """Declare a tool of ``mass_kg`` with its centre of mass in link 7's frame (m)."""
        self._mount[PAYLOAD_MASS] = mass_kg
        self._mount[PAYLOAD_COM : PAYLOAD_COM + 3] = com_link_m

    def robot_state(
        self,
        tool_point_link: Vector,
        offset: Vector | None = None,
        tool_force_z: float = 0.0,
    ) -> RobotState:
        """Return the controller's view of the arm for a tool point in link 7's frame.

        ``offset`` (m) is subtracted from the tool position (the odometry error, so that the
        state is in the believed world); ``tool_force_z`` is the wrist sensor's reading (N).
        """
        # The client by position: a keyword costs 0.1 µs, and this runs every millisecond.
        states = pybullet.getJointStates(self.body, self.joints, self.client)
        joints, dof = self._joints, self._dof  # filled in place: 0.35 µs less than an array
        for i, joint in enumerate(states):  # built from lists (chain_terms copies it)
            joints[i] = joint[0]
            joints[dof + i] = joint[1]
        return self.state(
            joints, tool_point_link, ORIGIN if offset is None else offset, tool_force_z
        )

    def apply_torque(self, torque: Vector) -> None:
        """Command joint torques (N·m) for the next step."""
        pybullet.setJointMotorControlArray(
            self.body,
            self.joints,
            pybullet.TORQUE_CONTROL,
            forces=torque.tolist(),
            physicsClientId=self.client,
        )

    def seed_posture(self, position: Vector) -> Vector:
        """Return the ready posture turned about the base axis to face ``position``."""
        base, base_orientation = pybullet.getBasePositionAndOrientation(
            self.body, physicsClientId=self.client
        )
        yaw = pybullet.getEulerFromQuaternion(base_orientation)[2]
        seed = READY_POSTURE.copy()
        seed[0] = np.arctan2(position[1] - base[1], position[0] - base[0]) - yaw
        seed[0] = (seed[0] + np.pi) % (2 * np.pi) - np.pi
        return seed

    def inverse_kinematics(
        self, point_link: Vector, position: Vector, orientation: Vector, rest: Vector | None = None
    ) -> Vector:
        """Return joint angles putting a point of link 7 at a pose, found by damped least squares.

        Starts from ``rest`` (default: the ready posture facing the target), iterates the
        Jacobian's damped pseudo-inverse with steps of at most 0.3 rad inside the joint limits,
        and leaves the arm at the result.
        """
        q = np.asarray(self.seed_posture(position) if rest is None else rest, dtype=float)
        lower, upper = self.joint_limits()
        lower, upper = lower + 1e-3, upper - 1e-3
        still = np.zeros(self.dof)
        for _ in range(400):
            current, current_orientation, j, *_ = self.terms(q, still, point_link)
            error = np.concatenate(
                [position - current, -orientation_error(current_orientation, orientation)]
            )
            if np.linalg.norm(error[:3]) < 1e-6 and np.linalg.norm(error[3:]) < 1e-5:
                break
            step = j.T @ np.linalg.solve(j @ j.T + 2.5e-3 * np.eye(6), error)
            norm = float(np.linalg.norm(step))
            if norm > 0.3:  # far from the goal the linearisation is poor: small steps
                step *= 0.3 / norm
            q = np.clip(q + step, lower, upper)
        self.reset(q)
        return q


def _matrix(quaternion) -> Vector:
    """Return the rotation matrix of a PyBullet quaternion (x, y, z, w)."""
    return np.array(pybullet.getMatrixFromQuaternion(quaternion)).reshape(3, 3)
