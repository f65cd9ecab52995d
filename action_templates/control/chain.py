"""The controllers' model of the arm: a serial chain of revolute joints, compiled.

For joint angles q (rad) and rates q̇ (rad/s), :func:`chain_terms` returns in one call what a
controller reads each step, all in the world frame, packed in one array
(:class:`~.state.RobotState`):

* the pose of a tool point fixed in the last link (m, quaternion x, y, z, w);
* its 6 × n Jacobian, linear rows over angular rows: column j is [z_j × (p − o_j); z_j] for
  joint axis z_j through o_j (m/rad, 1);
* the joint-space inertia M(q) by the composite-rigid-body algorithm (Featherstone 2008,
  §6.2, in world coordinates) (kg·m²);
* the bias torque C(q, q̇) q̇ + g(q) by recursive Newton–Euler with q̈ = 0, gravity entering
  as an upward acceleration of the base (Craig, *Introduction to Robotics*, 3rd ed., §6.5;
  Featherstone, *Rigid Body Dynamics Algorithms*, 2008, §5.3), plus the weight of a payload
  of known mass and centre of mass in the last link (N·m);
* the tool point's twist J q̇ (m/s, rad/s).

A link frame is its joint's frame (the URDF convention): link j sits at
X_j · Rot(a_j, q_j) in link j − 1, X_j fixed, a_j the unit axis; the base's pose is given.
Inertias are about each link's centre of mass, in its link frame. The numbers come from the
simulator's own model of the arm (:meth:`~..sim.arm.Arm.chain`); the tests hold this model
to PyBullet's Jacobian, mass matrix and inverse dynamics and to finite differences.

Compiled with numba (cached on disk): one call costs about a microsecond, where the same
terms from PyBullet's Python API cost over a hundred.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from .geometry import matrix_to_quat
from .state import state_layout
from .vec3 import add as _add
from .vec3 import cross as _cross
from .vec3 import dot as _dot
from .vec3 import scale as _scale
from .vec3 import sub as _sub

Vector = NDArray[np.float64]


#: Where the chain stands and what it carries, one array: the base's position (m) and
#: rotation matrix (row-major), the payload's mass (kg) and centre of mass in the last link
#: (m), gravity along −z (m/s²).
BASE_POSITION, BASE_ROTATION, PAYLOAD_MASS, PAYLOAD_COM, GRAVITY = 0, 3, 12, 13, 16
MOUNT_SIZE = 17


@dataclass(frozen=True)
class SerialChain:
    """A chain of n revolute joints (SI units, each link in its own frame).

    ``joint_rotation`` (n × 3 × 3) and ``joint_position`` (n × 3) place each joint's frame at
    zero angle in the previous link's frame (the first in the base's); ``axis`` (n × 3) is
    each joint's unit axis in its own frame; ``mass`` (n,) in kg, ``com`` (n × 3) in m and
    ``inertia`` (n × 3 × 3) in kg·m², about the centre of mass, in the link frame.
    """

    joint_rotation: Vector
    joint_position: Vector
    axis: Vector
    mass: Vector
    com: Vector
    inertia: Vector

    @property
    def dof(self) -> int:
        """Return the number of joints."""
        return int(self.mass.size)

    def packed(self) -> Vector:
        """Return the chain as :func:`chain_terms` reads it: a row per joint (its fixed
        rotation row-major, position, axis, mass, centre of mass, inertia row-major)."""
        n = self.dof
        return np.hstack(
            [
                self.joint_rotation.reshape(n, 9),
                self.joint_position,
                self.axis,
                self.mass.reshape(n, 1),
                self.com,
                self.inertia.reshape(n, 9),
            ]
        )


#: The columns of :meth:`SerialChain.packed`.
ROTATION, POSITION, AXIS, MASS, COM, INERTIA = 0, 9, 12, 15, 16, 19


@numba.njit(cache=True, error_model="numpy")
def _row(array, i):
    return (array[i, 0], array[i, 1], array[i, 2])


@numba.njit(cache=True, error_model="numpy")
def _at(array, i, column):
    return (array[i, column], array[i, column + 1], array[i, column + 2])


@numba.njit(cache=True, error_model="numpy")
def _vec(array):
    return (array[0], array[1], array[2])


@numba.njit(cache=True, error_model="numpy")
def _apply(matrix, v):
    """Return matrix @ v for a 3 × 3 array and a 3-tuple."""
    return (
        matrix[0, 0] * v[0] + matrix[0, 1] * v[1] + matrix[0, 2] * v[2],
        matrix[1, 0] * v[0] + matrix[1, 1] * v[1] + matrix[1, 2] * v[2],
        matrix[2, 0] * v[0] + matrix[2, 1] * v[1] + matrix[2, 2] * v[2],
    )


@numba.njit(cache=True, error_model="numpy")
def _link_frames(model, q, base_position, base_rotation, rotations, origins):
    """Write each link's world rotation (n × 3 × 3) and origin (n × 3)."""
    n = q.size
    previous = base_rotation
    origin = _vec(base_position)
    for j in range(n):
        origin = _add(origin, _apply(previous, _at(model, j, POSITION)))
        origins[j, 0], origins[j, 1], origins[j, 2] = origin
        # Rodrigues: G = c I + s [a]× + (1 − c) a aᵀ about the unit axis a.
        ax, ay, az = _at(model, j, AXIS)
        c, s = math.cos(q[j]), math.sin(q[j])
        t = 1.0 - c
        g = (
            (c + t * ax * ax, t * ax * ay - s * az, t * ax * az + s * ay),
            (t * ay * ax + s * az, c + t * ay * ay, t * ay * az - s * ax),
            (t * az * ax - s * ay, t * az * ay + s * ax, c + t * az * az),
        )
        x = ROTATION  # X_j, row-major in the model's row (indexed: a reshape costs 30 ns)
        for r in range(3):  # R_j = R_{j−1} X_j G
            p0, p1, p2 = previous[r, 0], previous[r, 1], previous[r, 2]
            f0 = p0 * model[j, x] + p1 * model[j, x + 3] + p2 * model[j, x + 6]
            f1 = p0 * model[j, x + 1] + p1 * model[j, x + 4] + p2 * model[j, x + 7]
            f2 = p0 * model[j, x + 2] + p1 * model[j, x + 5] + p2 * model[j, x + 8]
            for k in range(3):
                rotations[j, r, k] = f0 * g[0][k] + f1 * g[1][k] + f2 * g[2][k]
        previous = rotations[j]


@numba.njit(cache=True, error_model="numpy")
def chain_terms(
    model,
    joints,
    mount,
    tool_point,
    offset,
):
    """Return the packed arm state (:func:`~.state.state_layout`) for joint angles and
    rates ``joints`` (q then q̇): tool position, quaternion, twist, bias torque, Jacobian
    and M(q) (module doc).

    ``mount`` holds the base's pose, the payload and gravity (:data:`BASE_POSITION` …);
    ``tool_point`` is in the last link's frame (m); ``offset`` (m) is subtracted from the
    tool position (a shift of the observer's frame).
    """
    packed = np.empty(state_layout(joints.size // 2)[-1])
    chain_terms_into(model, joints, mount, tool_point, offset, packed)
    return packed


@numba.njit(cache=True, error_model="numpy")
def chain_terms_into(
    model,
    joints,
    mount,
    tool_point,
    offset,
    packed,
):
    """Write :func:`chain_terms`' packed arm state into ``packed`` (a new array of the
    layout's size, which the state then owns); return nothing. The 1 kHz loop's form: numba
    boxes a returned array with a Python call (about 0.4 µs), an array passed in costs a
    tenth of that."""
    base_position = mount[BASE_POSITION : BASE_POSITION + 3]
    base_rotation = mount[BASE_ROTATION : BASE_ROTATION + 9].reshape(3, 3)
    payload_mass, gravity = mount[PAYLOAD_MASS], mount[GRAVITY]
    payload_com = mount[PAYLOAD_COM : PAYLOAD_COM + 3]
    n = joints.size // 2
    q, dq = joints[:n], joints[n:]
    _, _, at_position, at_orientation, at_twist, at_bias, at_jacobian, at_mass, size = state_layout(
        n
    )
    for k in range(2 * n):  # an element loop: a slice assignment compiles numba's message
        packed[k] = joints[k]
    # The working arrays (world frame), each allocated in its shape (20 ns; a reshaped view
    # of one block costs 30 ns): link rotations, origins, axes, centres of mass, inertias,
    # angular velocities and accelerations, joint accelerations.
    rotations = np.empty((n, 3, 3))
    origins = np.empty((n, 3))
    axes = np.empty((n, 3))
    coms = np.empty((n, 3))
    inertias = np.empty((n, 3, 3))
    omega = np.empty((n, 3))
    alpha = np.empty((n, 3))
    accel = np.empty((n, 3))
    turned = np.empty((3, 3))
    body_inertia = np.empty((3, 3))
    _link_frames(model, q, base_position, base_rotation, rotations, origins)
    for j in range(n):
        rotation = rotations[j]
        axes[j, 0], axes[j, 1], axes[j, 2] = _apply(rotation, _at(model, j, AXIS))
        coms[j, 0], coms[j, 1], coms[j, 2] = _add(
            _row(origins, j), _apply(rotation, _at(model, j, COM))
        )
        for a in range(3):  # I Rᵀ, then R (I Rᵀ); I row-major in the model's row
            i0, i1, i2 = (
                model[j, INERTIA + 3 * a],
                model[j, INERTIA + 3 * a + 1],
                model[j, INERTIA + 3 * a + 2],
            )
            for k in range(3):
                turned[a, k] = i0 * rotation[k, 0] + i1 * rotation[k, 1] + i2 * rotation[k, 2]
        for r in range(3):
            for k in range(3):
                inertias[j, r, k] = (
                    rotation[r, 0] * turned[0, k]
                    + rotation[r, 1] * turned[1, k]
                    + rotation[r, 2] * turned[2, k]
                )

    last = n - 1
    point = _add(_row(origins, last), _apply(rotations[last], _vec(tool_point)))
    jacobian = packed[at_jacobian:at_mass].reshape(6, n)
    twist = packed[at_twist:at_bias]
    twist[:] = 0.0
    for j in range(n):
        z = _row(axes, j)
        v = _cross(z, _sub(point, _row(origins, j)))
        for r in range(3):
            jacobian[r, j] = v[r]
            jacobian[3 + r, j] = z[r]
            twist[r] += v[r] * dq[j]
            twist[3 + r] += z[r] * dq[j]

    # M by composite rigid bodies: links j..n−1 as one body (mass, centre, inertia about it);
    # a unit q̈_b moves composite b about joint b's axis, which takes the force
    # f = m_c z_b × (c_c − o_b) and the moment I_c z_b about c_c; M_ab = z_a · (moment
    # about o_a) for a ≤ b.
    mass_matrix = packed[at_mass:size].reshape(n, n)
    body_mass = 0.0
    body_centre = (0.0, 0.0, 0.0)
    body_inertia[:] = 0.0
    for b in range(n - 1, -1, -1):
        total = body_mass + model[b, MASS]
        link_centre = _row(coms, b)
        centre = _scale(
            1.0 / total, _add(_scale(body_mass, body_centre), _scale(model[b, MASS], link_centre))
        )
        # Parallel axes: the link's and the old composite's inertia about the new centre.
        d = _sub(link_centre, centre)
        e = _sub(body_centre, centre)
        dd, ee = _dot(d, d), _dot(e, e)
        for r in range(3):
            for k in range(3):
                shift = model[b, MASS] * ((dd if r == k else 0.0) - d[r] * d[k])
                shift += body_mass * ((ee if r == k else 0.0) - e[r] * e[k])
                body_inertia[r, k] += inertias[b, r, k] + shift
        body_mass, body_centre = total, centre
        z_b = _row(axes, b)
        force = _scale(body_mass, _cross(z_b, _sub(body_centre, _row(origins, b))))
        moment = _apply(body_inertia, z_b)
        for a in range(b + 1):
            about = _add(moment, _cross(_sub(body_centre, _row(origins, a)), force))
            mass_matrix[a, b] = mass_matrix[b, a] = _dot(_row(axes, a), about)

    # Newton–Euler with q̈ = 0, outward: each link's angular velocity and acceleration and
    # its joint origin's acceleration; the base accelerates up (gravity on every link).
    w = (0.0, 0.0, 0.0)
    dw = (0.0, 0.0, 0.0)
    acc = (0.0, 0.0, gravity)
    origin = _vec(base_position)
    for j in range(n):
        r = _sub(_row(origins, j), origin)
        acc = _add(acc, _add(_cross(dw, r), _cross(w, _cross(w, r))))
        spin = _scale(dq[j], _row(axes, j))
        dw = _add(dw, _cross(w, spin))
        w = _add(w, spin)
        omega[j, 0], omega[j, 1], omega[j, 2] = w
        alpha[j, 0], alpha[j, 1], alpha[j, 2] = dw
        accel[j, 0], accel[j, 1], accel[j, 2] = acc
        origin = _row(origins, j)
    # Inward: the force and the moment about its joint's origin each link passes on.
    bias = packed[at_bias:at_jacobian]
    passed_force = (0.0, 0.0, 0.0)
    passed_moment = (0.0, 0.0, 0.0)
    for j in range(n - 1, -1, -1):
        o_j = _row(origins, j)
        r_c = _sub(_row(coms, j), o_j)
        w, dw = _row(omega, j), _row(alpha, j)
        a_c = _add(_row(accel, j), _add(_cross(dw, r_c), _cross(w, _cross(w, r_c))))
        force = _scale(model[j, MASS], a_c)
        moment = _add(
            _apply(inertias[j], dw), _cross(w, _apply(inertias[j], w))
        )  # about the centre of mass
        moment = _add(_add(moment, passed_moment), _cross(r_c, force))
        if j < n - 1:
            moment = _add(moment, _cross(_sub(_row(origins, j + 1), o_j), passed_force))
        passed_force = _add(force, passed_force)
        passed_moment = moment
        bias[j] = _dot(_row(axes, j), moment)
    if payload_mass > 0.0:  # its weight, through the linear Jacobian at its centre
        at = _add(_row(origins, last), _apply(rotations[last], _vec(payload_com)))
        weight = payload_mass * gravity
        for j in range(n):
            lift = _cross(_row(axes, j), _sub(at, _row(origins, j)))
            bias[j] += lift[2] * weight

    for r in range(3):
        packed[at_position + r] = point[r] - offset[r]
    quaternion = matrix_to_quat(rotations[last])
    for r in range(4):
        packed[at_orientation + r] = quaternion[r]
