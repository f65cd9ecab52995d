"""Time one control step of the robot runtime's loop against a bare ``stepSimulation`` in
the same scene, and the real-time factor of one insertion.

    python benchmarks/insertion.py [--steps N] [--rounds R]

Like for like: every timing starts from the same saved simulator state (the arm holding the
geophone with its tip in the soil), and the three — state_space, impedance_ff, bare — are
interleaved over ``R`` rounds of N / R steps, so drift of the machine's speed falls on all
of them. Prints ratios measured in this one run; nothing is asserted.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from action_templates.control.factory import make_controller
from action_templates.control.state import CartesianTarget
from action_templates.experiment.insertion import InsertionSettings, bench_robot, run_insertion
from action_templates.experiment.suite import SuiteSettings, feed_forward_law, soil_truth
from action_templates.robot.frames import DOWN, NOMINAL_TIP
from action_templates.soil.parameters import resolve_soil


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--soil", default="clay_particles")
    args = parser.parse_args()
    soil = resolve_soil(args.soil)
    settings = SuiteSettings()
    truth = soil_truth(soil, settings)
    law, _ = feed_forward_law(soil, truth, settings)

    robot = bench_robot(truth)
    try:
        start = np.array([0.55, 0.0, robot.height_at(0.55, 0.0)])
        q0 = robot.reach(start, DOWN, NOMINAL_TIP)
        robot.scene.arm.reset(q0)
        robot.hand_over("g1")
        robot.scene.start_soil("g1")
        target = CartesianTarget(start - np.array([0.0, 0.0, 0.02]), DOWN)
        world = robot.scene.world
        # Settle into the soil under control first, then time everything from that state.
        robot.follow(
            make_controller("state_space", q0, law, float(start[2])), lambda t: target, 0.2
        )
        saved = world.save_state()
        per_round = max(1, args.steps // args.rounds)
        duration = per_round * robot.scene.timestep_s
        names = ("state_space", "impedance_ff")
        totals = dict.fromkeys([*names, "bare"], 0.0)
        for _ in range(args.rounds):
            for name in names:
                world.restore_state(saved)
                controller = make_controller(name, q0, law, float(start[2]))
                began = time.perf_counter()
                robot.follow(controller, lambda t: target, duration)
                totals[name] += time.perf_counter() - began
            world.restore_state(saved)
            began = time.perf_counter()
            for _ in range(per_round):
                world.step()
            totals["bare"] += time.perf_counter() - began
        steps = per_round * args.rounds
        results = {name: totals[name] / steps for name in names}
        bare = totals["bare"] / steps
    finally:
        robot.close()

    print(f"bare stepSimulation (arm + docked geophone): {bare * 1e6:8.1f} µs")
    for name, step in results.items():
        print(
            f"{name:>13} control step incl. plant: {step * 1e6:8.1f} µs = {step / bare:6.1f} × bare"
        )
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
