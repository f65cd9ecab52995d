"""Time one control step of the robot runtime's loop against a bare ``stepSimulation`` in
the same scene, and the real-time factor of one insertion.

    python benchmarks/insertion.py [--steps N] [--rounds R]

Like for like: every timing starts from the same saved simulator state (the arm holding the
geophone with its tip in the soil), and the six — state_space, impedance_ff, impedance_ff
with an observer of each step (as the insert template records one: the loop then keeps
each step's state and command), the flat loop below, the floor, bare — are interleaved
over ``R`` rounds of N / R steps, so drift of the machine's speed falls on all of them.
The floor is the PyBullet calls a step must make from Python, with nothing computed: what
no Python loop can go below; "kernels, no layers" adds impedance_ff's compiled work (the
sensor's reading, the joint state, the fused kernel, the soil plant's kernel) to it in one
flat loop: what the step would cost without the runtime's Python layers. Prints ratios
measured in this one run (each step over bare and over the floor, and the µs it adds to
the floor), by the wall clock and by the thread's CPU time (which leaves out the waits of
a shared machine); nothing is asserted.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pybullet

from action_templates.control.factory import make_controller
from action_templates.control.state import CartesianTarget
from action_templates.description.robot import resolve_robot
from action_templates.experiment.insertion import (
    InsertionSettings,
    bench_robot,
    run_insertion,
    spike_on_the_surface,
)
from action_templates.experiment.suite import SuiteSettings, feed_forward_law, soil_truth
from action_templates.robot.kinematics import DOWN
from action_templates.sim.soil_plant import FORCE, TORQUE, soil_reaction
from action_templates.soil.parameters import resolve_soil


def _floor_calls(robot):
    """Return a loop making the PyBullet calls a control step with the soil plant makes —
    joint states, the dock's force, the geophone's pose and velocity, the soil's force and
    torque, the joint torques, the step — with fixed arguments and nothing computed."""
    arm = robot.scene.arm
    geophone = robot.scene.geophones["g1"]
    client, body, joints, dock = arm.client, arm.body, arm.joints, geophone._dock
    zero3, torques, unread = [0.0, 0.0, 0.0], [0.0] * arm.dof, [0.0] * arm.dof

    world, torque_control = pybullet.WORLD_FRAME, pybullet.TORQUE_CONTROL

    def loop(steps: int) -> None:  # the calls as the runtime makes them (client by position)
        for _ in range(steps):
            pybullet.getJointStates(body, joints, client)
            pybullet.getConstraintState(dock, client)
            position, _ = pybullet.getBasePositionAndOrientation(geophone.body, client)
            pybullet.getBaseVelocity(geophone.body, client)
            pybullet.applyExternalForce(geophone.body, -1, zero3, position, world, client)
            pybullet.applyExternalTorque(geophone.body, -1, zero3, world, client)
            pybullet.setJointMotorControlArray(
                body, joints, torque_control, unread, unread, torques, unread, unread, client
            )
            pybullet.stepSimulation(client)

    return loop


def _kernel_calls(robot, controller, target):
    """Return :func:`_floor_calls`' loop with the compiled work of a fused step added —
    the wrist sensor's reading, the joint state filled in, the controller's fused kernel,
    the soil plant's kernel and its force and torque sent, the clipped torques sent — in
    one flat Python loop: what a step costs with no Python layer between the runtime and
    the kernels (the project's loop is this plus its layers)."""
    arm = robot.scene.arm
    geophone = robot.scene.geophones["g1"]
    plant = robot.scene.plants["g1"].state
    reader = robot.state_reader()
    kernel, arrays, _ = controller.compiled_step(robot.scene.timestep_s)
    chain, joints, mount, tool, offset = reader.inputs
    dof = arm.dof
    packed, torque, clipped = np.empty(reader.size), np.empty(dof), np.empty(dof)
    targets = (target.position, target.orientation, target.velocity, target.acceleration)
    arguments = (chain, joints, mount, tool, offset, packed, *targets, *arrays)
    outputs = (torque, arm.torque_limits_nm, clipped)
    client, body, indices, housing = arm.client, arm.body, arm.joints, geophone.body
    unread, force_sensor = [0.0] * dof, reader.force
    world, torque_control = pybullet.WORLD_FRAME, pybullet.TORQUE_CONTROL

    def loop(steps: int) -> None:
        for _ in range(steps):
            force_sensor()
            for i, joint in enumerate(pybullet.getJointStates(body, indices, client)):
                joints[i] = joint[0]
                joints[dof + i] = joint[1]
            kernel(*arguments, *outputs)
            position, orientation = pybullet.getBasePositionAndOrientation(housing, client)
            linear, angular = pybullet.getBaseVelocity(housing, client)
            if soil_reaction(position, orientation, linear, angular, plant.packed):
                numbers = plant.report.tolist()
                pybullet.applyExternalForce(
                    housing, -1, numbers[FORCE : FORCE + 3], position, world, client
                )
                turn = numbers[TORQUE : TORQUE + 3]
                pybullet.applyExternalTorque(housing, -1, turn, world, client)
            sent = clipped.tolist()
            pybullet.setJointMotorControlArray(
                body, indices, torque_control, unread, unread, sent, unread, unread, client
            )
            pybullet.stepSimulation(client)

    return loop


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--soil", default="clay_particles")
    parser.add_argument("--robot", default=None, help="a shipped robot or a robot file")
    parser.add_argument(
        "--push-mm",
        type=float,
        default=20.0,
        help="how far below the surface the held target lies, mm (the xArm 6 reaches a "
        "kinematic singularity under impedance at 20: use 2)",
    )
    args = parser.parse_args()
    soil = resolve_soil(args.soil)
    settings = SuiteSettings()
    truth = soil_truth(soil, settings)
    law, _ = feed_forward_law(soil, truth, settings)

    description = resolve_robot(args.robot)
    print(f"robot {description.name} ({description.dof} joints)")
    robot = bench_robot(truth, robot=description)
    try:
        start, q0, _ = spike_on_the_surface(robot, InsertionSettings(robot=description))
        target = CartesianTarget(start - np.array([0.0, 0.0, args.push_mm / 1000]), DOWN)
        world = robot.scene.world
        # Settle into the soil under control first, then time everything from that state.
        robot.motion.follow(
            make_controller("state_space", q0, law, float(start[2]), robot.gains),
            lambda t: target,
            0.2,
        )
        saved = world.save_state()
        per_round = max(1, args.steps // args.rounds)
        duration = per_round * robot.scene.timestep_s
        names = ("state_space", "impedance_ff")
        # Each controller's first step loads its compiled kernels (from numba's cache on disk,
        # or compiles them on a fresh install): timed apart, then left out.
        first = {}
        for name in names:
            world.restore_state(saved)
            controller = make_controller(name, q0, law, float(start[2]), robot.gains)
            began = time.perf_counter()
            robot.motion.follow(controller, lambda t: target, robot.scene.timestep_s)
            first[name] = time.perf_counter() - began
        clocks = {"wall": time.perf_counter, "CPU": time.thread_time}
        # A motion something observes step by step (the insert template records each step)
        # keeps every step's state and command: the loop allocates them; unobserved, it
        # reuses its arrays. The observer here does nothing.
        observed = "impedance_ff observed"
        # The same PyBullet calls and impedance_ff's compiled kernels in one flat loop.
        flat = "kernels, no layers"
        steppers = (*names, observed, flat)
        totals = {clock: dict.fromkeys([*steppers, "floor", "bare"], 0.0) for clock in clocks}

        def timed(name: str, run, *arguments) -> None:
            began = {clock: read() for clock, read in clocks.items()}
            run(*arguments)
            for clock, read in clocks.items():
                totals[clock][name] += read() - began[clock]

        floor = _floor_calls(robot)

        def hold(t: float) -> CartesianTarget:
            return target

        def ignore(t: float, state, output, target) -> None:
            """Observe a step and keep nothing."""

        def bare_steps(steps: int) -> None:
            for _ in range(steps):
                pybullet.stepSimulation(world.client)

        for _ in range(args.rounds):
            for name in names:
                world.restore_state(saved)
                controller = make_controller(name, q0, law, float(start[2]), robot.gains)
                timed(name, robot.motion.follow, controller, hold, duration)
            world.restore_state(saved)
            controller = make_controller("impedance_ff", q0, law, float(start[2]), robot.gains)
            timed(observed, robot.motion.follow, controller, hold, duration, ignore)
            world.restore_state(saved)
            controller = make_controller("impedance_ff", q0, law, float(start[2]), robot.gains)
            timed(flat, _kernel_calls(robot, controller, target), per_round)
            world.restore_state(saved)
            timed("floor", floor, per_round)
            world.restore_state(saved)
            timed("bare", bare_steps, per_round)
        steps = per_round * args.rounds
    finally:
        robot.close()

    for name, seconds in first.items():
        print(f"{name:>13} first step (its kernels loaded or compiled): {seconds * 1e3:8.1f} ms")
    for clock, measured in totals.items():
        # The wall clock is the figure; the thread's CPU time leaves out the time the process
        # waited for a core, what a machine shared with other jobs adds.
        bare = measured["bare"] / steps
        floor_step = measured["floor"] / steps
        print(f"{clock}: bare stepSimulation (arm + docked geophone): {bare * 1e6:8.1f} µs")
        for name in (*steppers, "floor"):
            step = measured[name] / steps
            label = {"floor": "the PyBullet calls alone", flat: "impedance_ff's calls"}.get(
                name, "control step incl. plant"
            )
            line = f"{name:>13} {label:>24}: {step * 1e6:8.1f} µs = {step / bare:6.2f} × bare"
            if name != "floor":  # what the step adds to the calls it must make
                over = (step - floor_step) * 1e6
                line += f" = {step / floor_step:5.2f} × floor ({over:5.1f} µs over it)"
            print(line)
    began = time.perf_counter()
    result = run_insertion("impedance_ff", truth, law, InsertionSettings())
    wall = time.perf_counter() - began
    simulated = float(result.trace.time_s[-1])
    print(
        f"one insertion ({args.soil}, impedance_ff): {simulated:.2f} s simulated in {wall:.2f} s"
        f" wall = real-time factor {simulated / wall:.2f}"
    )


if __name__ == "__main__":
    main()
