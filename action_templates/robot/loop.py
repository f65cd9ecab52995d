"""The one 1 kHz loop: every motion of the arm, Cartesian or in joint space, runs here.

:meth:`MotionLoop.follow` tracks a target with a controller, one simulation step per
control step; :meth:`MotionLoop.line` drives a straight Cartesian line through it,
:meth:`MotionLoop.move_joints` a minimum-jerk joint path (its controller reads the path's
q, q̇, q̈ as the target) and :meth:`MotionLoop.idle` holds still. No other code steps the
simulation. Lengths in m, angles in rad, times in s.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from ..control.impedance import ImpedanceController, ImpedanceGains
from ..control.joint import JointController, joint_step, minimum_jerk
from ..control.state import CartesianTarget, CompiledStep, ControlOutput, RobotState
from ..control.trajectory import TrapezoidalMove
from ..sim.arm import StateReader
from ..sim.scene import DeploymentScene

Vector = NDArray[np.float64]
StepObserver = Callable[[float, RobotState, ControlOutput, Any], None]
#: How long a joint move settles after its path, s.
JOINT_SETTLE_S = 0.2


class _JointPath:
    """A controller that tracks a minimum-jerk joint path from ``start`` to ``goal`` (rad)
    over ``duration_s`` (s): the loop's target is the time on the path (s)."""

    def __init__(
        self, joint_controller: JointController, start: Vector, goal: Vector, duration_s: float
    ) -> None:
        self._torque = joint_controller.path_torque
        self._bandwidth = np.array([joint_controller.bandwidth_rad_s])
        self._start, self._delta, self._duration_s = start, goal - start, duration_s

    def compiled_step(self, dt: float) -> CompiledStep:
        """Return :meth:`command` fused with the arm's state (:func:`~..control.joint.joint_step`;
        the path's point from :func:`~..control.joint.minimum_jerk`, as :meth:`command`)."""
        del dt
        duration = self._duration_s
        return CompiledStep(
            joint_step,
            (self._start, self._delta, self._bandwidth),
            lambda t: minimum_jerk(duration, t),
        )

    def command(self, state: RobotState, target: float, dt: float) -> ControlOutput:
        """Return the computed torque towards the path's point at time ``target``."""
        return ControlOutput(
            self._torque(state, self._start, self._delta, *minimum_jerk(self._duration_s, target))
        )


class Reach(Protocol):
    """Joint angles putting the tool point at a believed pose, near given joint angles
    (rad), or None if out of reach (:meth:`.runtime.Robot.reach`)."""

    def __call__(self, position: Vector, orientation: Vector, *, near: Vector) -> Vector | None:
        """Return the joint angles, rad."""


def _fused_command(
    reader: StateReader, compiled: CompiledStep, limits: Vector, observed: bool
) -> tuple[Callable[[Any], tuple[RobotState, ControlOutput] | None], Vector]:
    """Return a function that reads the arm's state and computes a controller's command
    towards a target in one compiled call (:class:`~..control.state.CompiledStep`), and
    the array it leaves the torques clipped to ±``limits`` in (N·m). The function returns
    the state and the command, the numbers ``reader.read()`` and ``command(state, target,
    dt)`` give, when ``observed``; else None, and the state and the torques are written
    into arrays reused each step (nothing keeps them)."""
    force, fill, dof, size, empty = reader.force, reader.fill, reader.dof, reader.size, np.empty
    chain, joints, mount, tool, offset = reader.inputs
    kernel, arrays, parts = compiled
    packed, torque, clipped = np.empty(size), np.empty(dof), np.empty(dof)

    def command(target: Any) -> tuple[RobotState, ControlOutput] | None:
        tool_force = force()  # the wrist sensor first, then the joints, as the reader does
        fill()
        state, torques = (empty(size), empty(dof)) if observed else (packed, torque)
        if parts is None:
            targets = (target.position, target.orientation, target.velocity, target.acceleration)
        else:
            targets = parts(target)
        spring_z, feed_z = kernel(
            chain, joints, mount, tool, offset, state, *targets, *arrays, torques, limits, clipped
        )
        if not observed:
            return None
        return RobotState(state, dof, tool_force), ControlOutput(torques, feed_z, spring_z)

    return command, clipped


def _time_on_path(t: float) -> float:
    """Return a joint path's target at time ``t``: the time itself (:class:`_JointPath`)."""
    return t


class MotionLoop:
    """The arm's motions at the control rate, on a scene, from the robot's own state."""

    def __init__(
        self,
        scene: DeploymentScene,
        state_reader: Callable[[], StateReader],
        reach: Reach,
        gains: ImpedanceGains,
        joint_controller: JointController | None = None,
    ) -> None:
        self._scene = scene
        #: Returns a reader of the robot's own state for what it holds now (one a motion).
        self._state_reader = state_reader
        self._reach = reach
        #: The impedance gains a line is followed with by default (the robot file's).
        self.gains = gains
        self.joint_controller = joint_controller or JointController()

    def follow(
        self,
        controller,
        target_at: Callable[[float], Any],
        duration_s: float,
        on_step: StepObserver | None = None,
        stop_when: Callable[[RobotState], bool] | None = None,
    ) -> bool:
        """Track ``target_at(t)`` with ``controller`` for ``duration_s`` seconds at 1 kHz.

        ``on_step(t, state, output, target)`` sees every step after it ran. Return False if
        ``stop_when(state)`` ended the motion early, else True.

        Without a stop test, a controller that offers ``compiled_step(dt)`` (the shipped
        ones but impedance_aff, and joint paths) is stepped in one compiled call — the
        arm's state, the command, the clip (:class:`~..control.state.CompiledStep`) — with
        the same numbers; any other runs its ``command`` on the state read apart.
        """
        timestep = self._scene.timestep_s
        # What every step calls, looked up once: nothing grasps, releases, starts the soil or
        # drives during a motion.
        reader = self._state_reader()
        fuse = getattr(controller, "compiled_step", None) if stop_when is None else None
        compiled = None if fuse is None else fuse(timestep)
        step = self._scene.stepper(clipped=compiled is not None)
        if compiled is not None:  # nothing tested between the state and the command
            limits = self._scene.arm.torque_limits_nm
            fused, clipped = _fused_command(reader, compiled, limits, on_step is not None)
        robot_state, command = reader.read, controller.command
        for i in range(round(duration_s / timestep)):
            t = i * timestep
            if compiled is not None:
                target = target_at(t)
                seen = fused(target)
                step(clipped)
                if on_step is not None and seen is not None:
                    on_step(t, *seen, target)
                continue
            state = robot_state()
            if stop_when is not None and stop_when(state):
                return False
            target = target_at(t)
            output = command(state, target, timestep)
            step(output.torque)
            if on_step is not None:
                on_step(t, state, output, target)
        return True

    def idle(self, duration_s: float) -> None:
        """Hold the joints where they are (gravity compensation and joint damping) a while."""
        q = self._state_reader().read().q.copy()
        # A path that never starts (s, ṡ, s̈ = 0 at every t): q_d = q, q̇_d = q̈_d = 0 exactly.
        hold = _JointPath(self.joint_controller, q, q, math.inf)
        self.follow(hold, _time_on_path, duration_s)

    def move_joints(self, goal: Vector, duration_s: float | None = None) -> None:
        """Move along a minimum-jerk joint path to ``goal`` (rad), then let it settle."""
        start = self._scene.arm.joint_state()[0]
        if duration_s is None:
            duration_s = max(0.5, float(np.abs(goal - start).max()) / 0.6)
        path = _JointPath(self.joint_controller, start, np.asarray(goal, dtype=float), duration_s)
        self.follow(path, _time_on_path, duration_s + JOINT_SETTLE_S)

    def move_to(self, position: Vector, orientation: Vector) -> bool:
        """Move the tool point to a believed pose along a joint path; False if out of reach.

        The joint angles are the reach's answer given the arm's own: a correction of the
        pose moves the joints a little (:meth:`.kinematics.Kinematics.reach`)."""
        q = self._reach(position, orientation, near=self._scene.arm.joint_state()[0])
        if q is None:
            return False
        self.move_joints(q)
        return True

    def line(
        self,
        goal: Vector,
        orientation: Vector,
        speed_m_s: float,
        controller=None,
        settle_s: float = 0.2,
        on_step: StepObserver | None = None,
        stop_when: Callable[[RobotState], bool] | None = None,
    ) -> bool:
        """Move the tool point straight to ``goal`` at an average ``speed_m_s``, then settle.

        The path is a trapezoidal velocity profile (ramps of 0.2 s, shorter for short
        moves); the controller defaults to impedance with the robot's gains. Return False
        if ``stop_when(state)`` stopped the motion early.
        """
        state = self._state_reader().read()
        start = state.position
        if controller is None:
            controller = ImpedanceController(state.q, self.gains)
        distance = float(np.linalg.norm(goal - start))
        if distance < 1e-6:
            still = CartesianTarget(goal, orientation)
            hold = lambda t: still  # noqa: E731
            return self.follow(controller, hold, settle_s, on_step, stop_when)
        direction = (goal - start) / distance
        move = TrapezoidalMove(distance, speed_m_s, min(0.2, distance / speed_m_s / 3))

        def target(t: float) -> CartesianTarget:
            covered, speed, acceleration = move.at(t)
            return CartesianTarget(
                start + direction * covered,
                orientation,
                direction * speed,
                direction * acceleration,
            )

        return self.follow(controller, target, move.duration_s + settle_s, on_step, stop_when)
