"""A robot file's arm, torque-controlled in PyBullet.

The arm's URDF is loaded with a fixed base; the default velocity motors of its chain's
joints are switched off (VELOCITY_CONTROL with zero force), the URDF's joint damping and
PyBullet's default link damping are set to zero so that inverse dynamics matches the
simulated arm, and torques, clipped to the joints' limits, are set every step
(TORQUE_CONTROL lasts one step). Joints outside the chain (a gripper's fingers) are held
where they stand by position motors.

The controllers' view of the arm — tool pose, Jacobian, mass matrix, bias torque — comes
from a compiled serial-chain model (:mod:`~..control.chain`) built from the kinematics and
inertias PyBullet loaded (:meth:`Arm.tree`; PyBullet may recompute a link's inertia from
its collision shapes, so the file's numbers are not the simulated ones), not from
PyBullet's own queries: one call of about a microsecond for what three queries did in over
a hundred. The tests hold the model to those queries. Lengths in m, angles in rad, torques
in N·m.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from ..control.chain import (
    BASE_POSITION,
    BASE_ROTATION,
    GRAVITY,
    MOUNT_SIZE,
    PAYLOAD_COM,
    PAYLOAD_MASS,
    chain_terms,
    chain_terms_into,
)
from ..control.geometry import matrix_to_quat
from ..control.state import RobotState, clip_torque, state_size
from ..description.robot import RobotDescription
from ..description.urdf import Inertial, Joint, KinematicTree
from .bullet import pybullet

Vector = NDArray[np.float64]

#: No offset of the observer's frame, m.
ORIGIN = np.zeros(3)
ORIGIN.flags.writeable = False
#: PyBullet's joint types by their names in a URDF.
_JOINT_KINDS = {
    pybullet.JOINT_REVOLUTE: "revolute",
    pybullet.JOINT_PRISMATIC: "prismatic",
    pybullet.JOINT_FIXED: "fixed",
}
#: The force a position motor holds a joint outside the chain with, N or N·m.
HOLD_FORCE = 50.0


class StateReader(NamedTuple):
    """What reads the arm's state (:meth:`Arm.state_reader`): ``read()`` returns it; a
    compiled step does the same from the parts — ``force()`` (the wrist sensor, N, read
    first), ``fill()`` (the joint angles and rates from PyBullet into ``inputs[1]``), then
    :func:`~..control.chain.chain_terms_into` of ``inputs`` (chain, joints, mount, tool
    point, offset) into a packed state of ``size`` numbers for ``dof`` joints."""

    read: Callable[[], RobotState]
    force: Callable[[], float]
    fill: Callable[[], None]
    inputs: tuple[Vector, Vector, Vector, Vector, Vector]
    dof: int
    size: int


class Arm:
    """The simulated arm: kinematics, dynamics and torque commands for a tool point."""

    def __init__(self, client: int, robot: RobotDescription) -> None:
        self.client = client
        self.robot = robot
        self.body = pybullet.loadURDF(
            str(robot.arm_urdf), useFixedBase=True, physicsClientId=client
        )
        count = pybullet.getNumJoints(self.body, physicsClientId=client)
        infos = [pybullet.getJointInfo(self.body, j, physicsClientId=client) for j in range(count)]
        index = {info[1].decode(): j for j, info in enumerate(infos)}
        links = {info[12].decode(): j for j, info in enumerate(infos)}
        links[pybullet.getBodyInfo(self.body, physicsClientId=client)[0].decode()] = -1
        self.joints = [index[name] for name in robot.arm.joint_names]
        self._dof = len(self.joints)
        self.flange_link = links[robot.flange_link]
        for j in range(count):
            pybullet.changeDynamics(
                self.body,
                j,
                jointDamping=0.0,
                linearDamping=0.0,
                angularDamping=0.0,
                physicsClientId=client,
            )
            if j in self.joints:
                mode = {"controlMode": pybullet.VELOCITY_CONTROL, "force": 0.0}
            else:  # a finger: held where it stands, as the chain's model lumps it
                mode = {"controlMode": pybullet.POSITION_CONTROL, "force": HOLD_FORCE}
            pybullet.setJointMotorControl2(self.body, j, physicsClientId=client, **mode)
        self.lower_rad, self.upper_rad = robot.arm.lower_rad, robot.arm.upper_rad
        self.torque_limits_nm = robot.torque_limits_nm
        info = pybullet.getDynamicsInfo(self.body, self.flange_link, physicsClientId=client)
        self._inertial_position = np.array(info[3])
        self._inertial_rotation = _matrix(info[4])
        self.model = self.tree().arm(robot.base_link, robot.flange_link).chain
        root = pybullet.getDynamicsInfo(self.body, -1, physicsClientId=client)
        self._root_inertial = (_matrix(root[4]), np.array(root[3]))
        self._chain = self.model.packed()
        #: The base's pose, the payload and gravity as the chain reads them.
        self._mount = np.zeros(MOUNT_SIZE)
        self._mount[GRAVITY] = -float(
            pybullet.getPhysicsEngineParameters(physicsClientId=client)["gravityAccelerationZ"]
        )
        #: q then q̇ as the last :meth:`robot_state` read them (rad, rad/s), reused each step.
        self._joints = np.zeros(2 * self._dof)
        self._state_size = state_size(self._dof)
        self._torque = np.zeros(self._dof)
        self.place(np.zeros(3), np.eye(3))

    def tree(self) -> KinematicTree:
        """Return the arm's links and joints as PyBullet holds them.

        PyBullet gives each joint's frame relative to its parent's centre-of-mass frame
        and each link's inertia as a diagonal in a principal frame placed in the link
        frame; the tree has them in the link frames, as a URDF does."""
        client, body = self.client, self.body
        names = {-1: pybullet.getBodyInfo(body, physicsClientId=client)[0].decode()}
        inertials: dict[str, Inertial] = {}
        frames: dict[int, tuple[Vector, Vector]] = {}  # each link's centre-of-mass frame
        joints: dict[str, Joint] = {}
        for j in range(-1, pybullet.getNumJoints(body, physicsClientId=client)):
            dynamics = pybullet.getDynamicsInfo(body, j, physicsClientId=client)
            principal, com = _matrix(dynamics[4]), np.array(dynamics[3])
            frames[j] = (principal, com)
            if j >= 0:
                info = pybullet.getJointInfo(body, j, physicsClientId=client)
                names[j] = info[12].decode()
                parent_rotation, parent_com = frames[info[16]]
                axis = np.array(info[13], dtype=float)
                norm = float(np.linalg.norm(axis))
                joints[names[j]] = Joint(
                    info[1].decode(),
                    _JOINT_KINDS.get(info[2], "other"),
                    names[info[16]],
                    names[j],
                    # PyBullet reports the joint frame's orientation inverted (the tests).
                    parent_rotation @ _matrix(info[15]).T,
                    parent_com + parent_rotation @ np.array(info[14]),
                    axis / norm if norm > 0 else np.array([0.0, 0.0, 1.0]),
                    info[8],
                    info[9],
                    info[10],
                )
            inertials[names[j]] = Inertial(
                dynamics[0], com, principal @ np.diag(dynamics[2]) @ principal.T
            )
        return KinematicTree(names[-1], inertials, joints)

    def place(self, rover_position: Vector, rover_rotation: Vector) -> None:
        """Put the arm where its mount stands on a rover at a world position (m) and
        rotation matrix (the rover frame's origin and axes).

        PyBullet places a body by its root link's centre of mass: the root is put where
        the robot file's mount puts it."""
        rover_rotation = np.asarray(rover_rotation, dtype=float)
        rover_position = np.asarray(rover_position, dtype=float)
        root_rotation, root_position = self.robot.arm_root_in_rover()
        root_rotation = rover_rotation @ root_rotation
        root_position = rover_position + rover_rotation @ root_position
        inertial_rotation, inertial_position = self._root_inertial
        pybullet.resetBasePositionAndOrientation(
            self.body,
            (root_position + root_rotation @ inertial_position).tolist(),
            _quaternion(root_rotation @ inertial_rotation),
            physicsClientId=self.client,
        )
        base_position = rover_position + rover_rotation @ self.robot.mount_position
        self._mount[BASE_POSITION : BASE_POSITION + 3] = base_position
        self._mount[BASE_ROTATION : BASE_ROTATION + 9] = (
            rover_rotation @ self.robot.mount_rotation
        ).ravel()

    @property
    def gravity_m_s2(self) -> float:
        """Return the world's gravity, m/s² (along −z)."""
        return float(self._mount[GRAVITY])

    def state(
        self,
        joints: Vector,
        point_link: Vector,
        offset: Vector = ORIGIN,
        tool_force_z: float = 0.0,
    ) -> RobotState:
        """Return the controller's view of the arm at joint angles and rates ``joints``
        (q then q̇) for a point in the flange link's frame (:func:`~..control.chain.chain_terms`)."""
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
        """Return a link-7 point's world position and the flange link's quaternion, the point's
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
        """Return the number of joints."""
        return self._dof

    def joint_limits(self) -> tuple[Vector, Vector]:
        """Return the lower and upper joint limits, rad."""
        return self.lower_rad, self.upper_rad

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
        """Return a point given in the flange link's frame in its inertial (centre-of-mass) frame.

        PyBullet's constraints take their frames relative to the centre of mass; its
        Jacobian takes the point in the link frame itself (checked against finite
        differences in the tests)."""
        return self._inertial_rotation.T @ (np.asarray(point_link) - self._inertial_position)

    def flange_pose(self) -> tuple[Vector, Vector]:
        """Return the flange link's frame position (m) and quaternion (x, y, z, w) in the world."""
        state = pybullet.getLinkState(
            self.body, self.flange_link, computeForwardKinematics=True, physicsClientId=self.client
        )
        return np.array(state[4]), np.array(state[5])

    def point_pose(self, point_link: Vector) -> tuple[Vector, Vector]:
        """Return the world position of a point in the flange's frame and its orientation."""
        position, orientation = self.flange_pose()
        return position + _matrix(orientation) @ np.asarray(point_link), orientation

    def jacobian(self, q: Vector, point_link: Vector) -> Vector:
        """Return the 6 × n Jacobian (linear over angular rows) of a point in the flange frame."""
        return self.terms(q, np.zeros(self.dof), point_link)[2]

    def bias_torque(self, q: Vector, dq: Vector) -> Vector:
        """Return gravity, Coriolis and centrifugal torques, plus the payload's weight, N·m."""
        return self.terms(q, dq, np.zeros(3))[4]

    def set_payload(self, mass_kg: float, com_link_m: Vector) -> None:
        """Declare a tool of ``mass_kg`` with its centre of mass in the flange link's frame (m)."""
        self._mount[PAYLOAD_MASS] = mass_kg
        self._mount[PAYLOAD_COM : PAYLOAD_COM + 3] = com_link_m

    def robot_state(
        self,
        tool_point_link: Vector,
        offset: Vector | None = None,
        tool_force_z: float = 0.0,
    ) -> RobotState:
        """Return the controller's view of the arm for a tool point in the flange link's frame.

        ``offset`` (m) is subtracted from the tool position (the odometry error, so that the
        state is in the believed world); ``tool_force_z`` is the wrist sensor's reading (N).
        """
        return self.state_reader(tool_point_link, offset, lambda: tool_force_z).read()

    def state_reader(
        self,
        tool_point_link: Vector,
        offset: Vector | None = None,
        tool_force_z: Callable[[], float] | None = None,
    ) -> StateReader:
        """Return what reads :meth:`robot_state` now, each time it is called.

        What a reading needs is looked up once, here (the 1 kHz loop takes one reader a
        motion: an attribute looked up costs every step); the arrays are read where they
        stand, so a rover moved (:meth:`place`), a payload declared (:meth:`set_payload`) or
        an offset changed in place shows in the next reading. ``tool_force_z`` reads the
        wrist sensor (N; 0 without it), before the joints, as :meth:`robot_state` did. The
        tool point is copied into a writable array (a read-only one, as a held spike's tip
        is, would be another numba type: a second compile of the chain's kernel).
        """
        body, joints, client, get_states = (
            self.body,
            self.joints,
            self.client,
            pybullet.getJointStates,
        )
        buffer, dof, size = self._joints, self._dof, self._state_size
        chain, mount, empty = self._chain, self._mount, np.empty
        tool = np.array(tool_point_link, dtype=np.float64)
        offset = np.zeros(3) if offset is None else offset
        force = (lambda: 0.0) if tool_force_z is None else tool_force_z

        def fill() -> None:
            # The client by position: a keyword costs 0.1 µs, and this runs every millisecond.
            states = get_states(body, joints, client)
            for i, joint in enumerate(states):  # filled in place: 0.35 µs less than an array
                buffer[i] = joint[0]  # built from lists (the kernel copies it)
                buffer[dof + i] = joint[1]

        def read() -> RobotState:
            tool_force = force()
            fill()
            packed = empty(size)  # the state's own; filled by the kernel
            chain_terms_into(chain, buffer, mount, tool, offset, packed)
            return RobotState(packed, dof, tool_force)

        return StateReader(read, force, fill, (chain, buffer, mount, tool, offset), dof, size)

    def apply_torque(self, torque: Vector) -> None:
        """Command joint torques (N·m), clipped to the joints' limits, for the next step."""
        self.torque_command()(torque)

    def torque_command(self, clipped: bool = False) -> Callable[[Vector], None]:
        """Return a function that does :meth:`apply_torque`, its lookups made once; with
        ``clipped``, one that sends torques clipped already (a fused control step clips them
        in its compiled call: :class:`~..control.state.CompiledStep`).

        Every argument of PyBullet's call by position: its keywords cost 0.45 µs a call. The
        target positions and velocities it then takes (zeros) and the gains (zeros) are not
        read in torque control (the arm moves as under the ``forces=`` call, bit for bit:
        tests/test_sim.py)."""
        body, joints, client, mode = self.body, self.joints, self.client, pybullet.TORQUE_CONTROL
        out, limits, command = (
            self._torque,
            self.torque_limits_nm,
            pybullet.setJointMotorControlArray,
        )
        unread = [0.0] * self._dof

        def send(torque: Vector) -> None:
            command(body, joints, mode, unread, unread, torque.tolist(), unread, unread, client)

        def apply(torque: Vector) -> None:
            clip_torque(torque, limits, out)
            command(body, joints, mode, unread, unread, out.tolist(), unread, unread, client)

        return send if clipped else apply


def _matrix(quaternion) -> Vector:
    """Return the rotation matrix of a PyBullet quaternion (x, y, z, w)."""
    return np.array(pybullet.getMatrixFromQuaternion(quaternion)).reshape(3, 3)


def _quaternion(matrix: Vector) -> list[float]:
    """Return a rotation matrix as a quaternion (x, y, z, w) list."""
    return matrix_to_quat(np.ascontiguousarray(matrix)).tolist()
