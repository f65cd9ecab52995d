"""The arm's kinematics from its robot file, with no simulator: the planner's and the runtime's.

:class:`Kinematics` holds the robot file's serial chain (:mod:`~..description.urdf`) with
the arm's base where the mount puts it in the rover frame. It solves inverse kinematics
for a tool point (a point fixed in the flange frame) by damped least squares, compiled in
one kernel (:func:`_solve`) on the compiled chain (:func:`~..control.chain.chain_terms`),
and answers whether the arm reaches a pose from a base pose: the reach depends only on the
target in the rover frame, so one answer serves every base pose with the same relative
target (cached).
:class:`RobotGeometry` adds the rover's map (the ground's height) and its rack: what a
process model may ask of the robot at plan time. Lengths in m, angles in rad.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable
from dataclasses import dataclass, field

import numba
import numpy as np
from numpy.typing import NDArray

from ..bodies import GeophoneGeometry
from ..control.chain import BASE_POSITION, BASE_ROTATION, MOUNT_SIZE, chain_terms, chain_terms_into
from ..control.geometry import (
    orientation_error,
    quat_conjugate,
    quat_multiply,
    rotate_z,
    yaw_quaternion,
)
from ..control.state import RobotState, state_layout
from ..description.robot import Posture, RobotDescription
from ..errors import InputError
from .lapack import dot, solve_in_place, times_transposed, transposed_times
from .localisation import Beacon

Vector = NDArray[np.float64]
BasePose = tuple[float, float, float]
#: Inverse-kinematics answers are shared between targets this close in the rover frame, m.
IK_RESOLUTION_M = 1e-4
#: A solution counts when the tool point lands this close to the target, m.
IK_TOLERANCE_M = 1e-3
#: Flange pointing down (x, y, z, w): the flange's z axis (the tool axis) along −z.
DOWN = np.array([1.0, 0.0, 0.0, 0.0])
#: The largest joint turn (rad) a move to a pose may make from the arm's own joints and
#: still count as a correction of its pose (:meth:`Kinematics.reach`): an IMU realign's
#: turn of the flange by 3.1° (the hand's grasp tilt, Apollo line) turned the shipped
#: 7-joint arms' joints by 0.07-0.08 rad, a re-seat's approach along a geophone kicked
#: over 0.39 rad (its posture from the ready one: a 4.8 rad swing of the wrist next to the
#: ground); their moves between poses turn a joint 1-3 rad.
CORRECTION_RAD = 0.5
#: The docking face to the spike's tip, m.
DOCK_TO_TIP_M = GeophoneGeometry().dock_to_tip_m
#: How far above a rack slot's face the arm must reach with the flange down, m (the
#: grasp's approach and lift).
RACK_CLEARANCE_M = 0.10


@numba.njit(cache=True, error_model="numpy")
def _solve(chain, mount, point, position, orientation, start, lower, upper):
    """Return joint angles and how far the tool point lands from ``position`` (m) by damped
    least squares from ``start`` (:meth:`Kinematics.solve`), the angles kept within
    ``lower`` and ``upper``.

    Written in element loops on the BLAS and LAPACK calls numba's ``np.dot`` and
    ``np.linalg.solve`` make (:mod:`.lapack`): the same numbers, in a fraction of the
    compile time (the wrappers and numba's shape messages of slice assignments)."""
    n = start.size
    _, _, at_position, at_orientation, _, _, at_jacobian, at_mass, size = state_layout(n)
    joints = np.zeros(2 * n)
    for i in range(n):
        joints[i] = start[i]
    offset = np.zeros(3)
    packed = np.empty(size)
    error = np.empty(6)
    product = np.empty((6, 6))  # J Jᵀ
    system = np.empty(36)  # J Jᵀ + damping, column-major as LAPACK reads it
    pivots = np.empty(6, np.int32)
    step = np.empty(n)
    scalars = np.empty(3)
    for _ in range(400):
        chain_terms_into(chain, joints, mount, point, offset, packed)
        turn = orientation_error(packed[at_orientation : at_orientation + 4], orientation)
        for r in range(3):
            error[r] = position[r] - packed[at_position + r]
            error[3 + r] = -turn[r]
        linear = math.sqrt(dot(error[:3], error[:3], scalars))
        if linear < 1e-6 and math.sqrt(dot(error[3:], error[3:], scalars)) < 1e-5:
            break
        j = packed[at_jacobian:at_mass].reshape(6, n)
        times_transposed(j, product, scalars)
        for c in range(6):
            for r in range(6):
                system[6 * c + r] = product[r, c] + (2.5e-3 if r == c else 0.0)
        solve_in_place(system, pivots, error)
        transposed_times(j, error, step, scalars)
        norm = math.sqrt(dot(step, step, scalars))
        if norm > 0.3:
            scale = 0.3 / norm
            for i in range(n):
                step[i] *= scale
        for i in range(n):
            joints[i] = _np_minimum(_np_maximum(joints[i] + step[i], lower[i]), upper[i])
    chain_terms_into(chain, joints, mount, point, offset, packed)
    for r in range(3):
        error[r] = packed[at_position + r] - position[r]
    miss = math.sqrt(dot(error[:3], error[:3], scalars))
    return joints[:n].copy(), miss


@numba.njit(cache=True, error_model="numpy")
def _np_maximum(a, b):
    """Return ``np.maximum(a, b)`` of two floats (a NaN wins, the first one first)."""
    if a != a or b != b:
        return a if a != a else b
    return a if a >= b else b


@numba.njit(cache=True, error_model="numpy")
def _np_minimum(a, b):
    """Return ``np.minimum(a, b)`` of two floats (a NaN wins, the first one first)."""
    if a != a or b != b:
        return a if a != a else b
    return a if a <= b else b


class Kinematics:
    """Forward and inverse kinematics of a robot file's arm in the rover frame."""

    def __init__(self, robot: RobotDescription) -> None:
        self.robot = robot
        self._chain = robot.arm.chain.packed()
        self._mount = np.zeros(MOUNT_SIZE)
        self._mount[BASE_POSITION : BASE_POSITION + 3] = robot.mount_position
        self._mount[BASE_ROTATION : BASE_ROTATION + 9] = robot.mount_rotation.ravel()
        self.lower_rad, self.upper_rad = robot.arm.lower_rad, robot.arm.upper_rad
        #: The docking face and the tip of a geophone docked as designed, flange frame, m.
        self.face = robot.dock_face_m.copy()
        self.nominal_tip = self.face + DOCK_TO_TIP_M * np.array([0.0, 0.0, 1.0])
        for point in (self.face, self.nominal_tip):
            point.flags.writeable = False
        self._cache: dict[tuple[int, ...], Vector | None] = {}
        self._turns: dict[bytes, tuple[Vector, tuple[int, ...]]] = {}
        self.ready: Vector | None = None  # a posture by tool pose is solved from zeros
        self.ready = self._posture(robot.ready, "ready")
        self.stowed = self._posture(robot.stowed, "stowed")
        self.check()

    def _posture(self, posture: Posture, name: str) -> Vector:
        """Return a posture's joint angles, solving for a tool pose; raise
        :class:`InputError` at the robot file's field if the arm cannot take it."""
        if posture.joints_rad is not None:
            q = np.array(posture.joints_rad)
            if np.any(q < self.lower_rad) or np.any(q > self.upper_rad):
                raise self._error(("postures", name, "joints_rad"), "outside the joint limits")
            return q
        target = np.array(posture.tool_xyz_m)
        q = self.solve(self.face, target, DOWN)
        if q is None:
            raise self._error(
                ("postures", name, "tool_xyz_m"),
                f"the arm cannot put its docking face at {_point(target)} m, flange down",
            )
        return q

    def _error(self, path: tuple[str | int, ...], message: str) -> InputError:
        robot = self.robot
        return InputError(robot.path, robot.line_of(path), ".".join(map(str, path)), message)

    def check(self) -> None:
        """Raise :class:`InputError` at the robot file's field unless the arm can point its
        flange down at each rack slot's face and :data:`RACK_CLEARANCE_M` above it."""
        for i, slot in enumerate(self.robot.rover.rack_slots_m):
            for lift in (0.0, RACK_CLEARANCE_M):
                target = np.array(slot) + np.array([0.0, 0.0, lift])
                if self.solve(self.face, target, DOWN) is None:
                    raise self._error(
                        ("rover", "rack_slots_m", i),
                        f"the arm cannot point its flange down at {_point(target)} m",
                    )

    def state(self, q: Vector, point: Vector) -> RobotState:
        """Return the chain's terms at rest at joint angles ``q`` for a flange-frame point,
        in the rover frame."""
        joints = np.concatenate([q, np.zeros_like(q)])
        packed = chain_terms(self._chain, joints, self._mount, point, np.zeros(3))
        return RobotState(packed, self.robot.dof, 0.0)

    def seed(self, target: Vector) -> Vector:
        """Return the ready posture turned about the first joint (the base's vertical
        axis) to face ``target`` (rover frame)."""
        seed = np.zeros(self.robot.dof) if self.ready is None else self.ready.copy()
        base = self.robot.mount_position
        seed[0] = math.atan2(target[1] - base[1], target[0] - base[0])
        seed[0] = (seed[0] + math.pi) % (2 * math.pi) - math.pi
        return seed

    def solve(
        self, point: Vector, position: Vector, orientation: Vector, rest: Vector | None = None
    ) -> Vector | None:
        """Return joint angles putting a flange-frame point at a pose in the rover frame,
        or None when the arm cannot (within :data:`IK_TOLERANCE_M` and strictly inside the
        joint limits).

        Damped least squares from ``rest`` (default: the ready posture facing the target),
        compiled (:func:`_solve`): the Jacobian's damped pseudo-inverse, steps of at most
        0.3 rad, inside the limits.
        """
        start = self.seed(position) if rest is None else rest
        # Fresh float arrays: the one compiled signature (a read-only one would be another).
        point, position, orientation, start = (
            np.array(v, dtype=float) for v in (point, position, orientation, start)
        )
        lower, upper = self.lower_rad + 1e-3, self.upper_rad - 1e-3
        chain, mount = self._chain, self._mount
        q, miss = _solve(chain, mount, point, position, orientation, start, lower, upper)
        ok = miss < IK_TOLERANCE_M and np.all((q > self.lower_rad) & (q < self.upper_rad))
        return q if ok else None

    def reach(
        self,
        position: Vector,
        orientation: Vector,
        point: Vector,
        base_pose: BasePose,
        ground_z: float,
        near: Vector | None = None,
    ) -> Vector | None:
        """Return joint angles putting a tool point at a world pose from a base pose (the
        rover frame's origin on the ground at ``ground_z``), or None if out of reach.

        The answer is solved from the ready posture facing the target (cached: what plan
        time checks). Given the arm's joints ``near`` (rad), a solution solved from them is
        returned instead when no joint turns more than :data:`CORRECTION_RAD` to it and it
        is nearer than that answer: a correction of the pose keeps the arm's configuration
        (a 7-joint arm has a family of solutions for a pose, and a fraction of a degree
        must not swing it to another member, the mirrored elbow and wrist); any larger move
        takes the posture plan time checked."""
        x, y, yaw = base_pose
        # The target in the rover frame and its cache key, in plain floats: Python's round
        # rounds half to even as np.round does.
        px, py, pz = np.asarray(position, dtype=float).tolist()
        dx, dy, dz = px - x, py - y, pz - ground_z
        rx, ry, _ = rotate_z((dx, dy, dz), -yaw).tolist()
        relative_orientation, turned = self._turned(orientation, yaw)
        tx, ty, tz = np.asarray(point, dtype=float).tolist()
        key = (
            round(rx / IK_RESOLUTION_M),
            round(ry / IK_RESOLUTION_M),
            round(dz / IK_RESOLUTION_M),
            *turned,
            round(tx / IK_RESOLUTION_M),
            round(ty / IK_RESOLUTION_M),
            round(tz / IK_RESOLUTION_M),
        )
        if key not in self._cache:
            self._cache[key] = self.solve(
                np.asarray(point, dtype=float), np.array([rx, ry, dz]), relative_orientation
            )
        nominal = self._cache[key]
        if near is None:
            return nominal
        local = self.solve(point, np.array([rx, ry, dz]), relative_orientation, near)
        if local is None or _turn(local, near) > CORRECTION_RAD:
            return nominal
        if nominal is not None and _turn(nominal, near) <= _turn(local, near):
            return nominal
        return local

    def _turned(self, orientation: Vector, yaw: float) -> tuple[Vector, tuple[int, ...]]:
        """Return a world orientation in the rover frame of a base heading ``yaw`` (rad),
        its w kept non-negative, and its part of a reach's cache key; kept by the bits of
        both (a base keeps its heading for several reaches)."""
        bits = struct.pack("5d", yaw, *np.asarray(orientation, dtype=float).tolist())
        if bits not in self._turns:
            relative = quat_multiply(quat_conjugate(yaw_quaternion(yaw)), orientation)
            if relative[3] < 0:
                relative = -relative
            self._turns[bits] = (relative, tuple(round(v * 1e5) for v in relative.tolist()))
        return self._turns[bits]

    def rack_faces(self, base_pose: BasePose, ground_z: float, capacity: int) -> list[Vector]:
        """Return the docking faces of the rack's first ``capacity`` slots (world, m) for a
        base pose on the ground at ``ground_z``."""
        x, y, yaw = base_pose
        origin = np.array([x, y, ground_z])
        slots = self.robot.rover.rack_slots_m[:capacity]
        return [origin + rotate_z(slot, yaw) for slot in slots]


def _turn(q: Vector, near: Vector) -> float:
    """Return the largest joint turn from ``near`` to ``q``, rad."""
    return float(np.abs(q - near).max())


def down(yaw: float) -> Vector:
    """Return the flange-down orientation turned with a base heading (rad)."""
    return quat_multiply(yaw_quaternion(yaw), DOWN)


def _point(p: Vector) -> str:
    return "(" + ", ".join(f"{v:.3f}" for v in p) + ")"


@dataclass(frozen=True)
class RobotGeometry:
    """What a process model may ask of the robot at plan time: its kinematics, the ground's
    height in its map (m), how many rack slots the mission loads and the beacon it sights."""

    kinematics: Kinematics
    height_at: Callable[[float, float], float] = field(default=lambda x, y: 0.0)
    rack_capacity: int | None = None
    #: The lander's beacon the rover can sight (its range is a plan-time limit), or None.
    beacon: Beacon | None = None
    #: :func:`down` by the bits of the heading (a base keeps its heading for several steps).
    _downs: dict[bytes, Vector] = field(default_factory=dict, init=False, repr=False, compare=False)

    @property
    def name(self) -> str:
        """Return the robot's name (its robot file's)."""
        return self.kinematics.robot.name

    def reach(
        self,
        position: Vector,
        orientation: Vector,
        point: Vector,
        base_pose: BasePose,
        near: Vector | None = None,
    ) -> Vector | None:
        """Return joint angles putting a flange-frame point at a believed pose from a
        believed base pose, or None if out of reach (``near``: :meth:`Kinematics.reach`)."""
        ground = float(self.height_at(base_pose[0], base_pose[1]))
        return self.kinematics.reach(position, orientation, point, base_pose, ground, near)

    def down(self, yaw: float) -> Vector:
        """Return the flange-down orientation at a base heading (rad)."""
        bits = struct.pack("d", yaw)
        if bits not in self._downs:
            self._downs[bits] = down(yaw)
        return self._downs[bits].copy()

    def rack_faces(self, base_pose: BasePose) -> list[Vector]:
        """Return the docking faces of the rack's slots in use for a believed base pose."""
        capacity = self.kinematics.robot.rover.rack_capacity
        used = capacity if self.rack_capacity is None else self.rack_capacity
        ground = float(self.height_at(base_pose[0], base_pose[1]))
        return self.kinematics.rack_faces(base_pose, ground, used)
