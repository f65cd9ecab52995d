"""CPU time, wall time and real-time factor of a whole deployment against the number of
receivers, and where the time goes: simulation (PyBullet steps), the arm's state, control
(the controllers' arithmetic), the soil plant, planning, and recording (rerun).

    python benchmarks/deployment.py [--sizes 1 2 4 8]

First the shipped default layout (``worlds/apollo14_ase.yaml``, as the README's quickstart
runs it, recorded), then receivers 3 m apart on a line on flat lunar regolith. CPU time is
the process's (all its threads, rerun's writer too), so other work on the machine does not
inflate it as it does the wall time. The shares come from one cProfile run per size
(profiling slows Python, so the times are taken in a separate, unprofiled run). Prints the
figures of this run; nothing is asserted.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import tempfile
import time
from pathlib import Path

import yaml

from action_templates.execution.service import deploy_network
from action_templates.network.layout import load_layout
from action_templates.paths import WORLDS_DIR
from action_templates.planning.planner import plan_network
from action_templates.recording.rerun_recorder import RerunRecorder
from action_templates.templates.registry import load_registry

#: Each share: the cumulative time of these functions (file, name) under cProfile. A motion
#: without a stop test reads the arm's state and computes its command in one compiled call
#: (robot/loop.py's ``command``); the others read the state (sim/arm.py's ``read``) and call
#: the controller's ``command`` apart: the robot's side of a step is their sum.
BUCKETS = {
    "simulation": (("world.py", "step"),),
    "arm state and control": (
        ("loop.py", "command"),
        ("arm.py", "read"),
        ("impedance.py", "command"),
        ("state_space.py", "command"),
    ),
    "soil plant": (("soil_plant.py", "step"),),
    "planning": (("planner.py", "plan_network"),),
    "recording": (("rerun_recorder.py", "__call__"),),
}


def layout_file(n: int, folder: Path) -> Path:
    """Write a flat line of ``n`` receivers and return its path."""
    data = yaml.safe_load((WORLDS_DIR / "apollo14_ase.yaml").read_text())
    data["receivers"] = [{"name": f"R{i}", "position": [3.0 * (i + 1), 0.0]} for i in range(n)]
    data["world"]["terrain"] = {
        "size_m": [3.0 * n + 8, 8],
        "resolution_m": 0.5,
        "roughness_m": 0.01,
        "craters": 0,
        "rocks": 0,
    }
    data["rover"] = {"rack_capacity": 4}
    path = folder / f"line_{n}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def run(path: Path, record: bool, folder: Path):
    """Plan and deploy once; return (CPU s, wall s, stepped simulated s, ok)."""
    registry = load_registry()
    began, began_cpu = time.perf_counter(), time.process_time()
    plan = plan_network(load_layout(path), registry)
    observers = []
    recorder = None
    if record:
        recorder = RerunRecorder(folder / "recording.rrd")
        observers.append(recorder)
    result = deploy_network(plan, registry, observers=observers)
    if recorder is not None:
        recorder.close()
    wall, cpu = time.perf_counter() - began, time.process_time() - began_cpu
    # Drives take simulated time without steps: left out of the stepped time the real-time
    # factor is taken over.
    driving = sum(step.measurements.get("drive_s", 0.0) for step in result.steps)
    simulated = sum(step.sim_time_s for step in result.steps) - driving
    return cpu, wall, simulated, result.ok


def shares(path: Path, folder: Path) -> dict[str, float]:
    """Return the cumulative seconds spent in each bucket under cProfile."""
    profile = cProfile.Profile()
    profile.enable()
    run(path, True, folder)
    profile.disable()
    stats = pstats.Stats(profile).stats
    totals = {"total": max(v[3] for v in stats.values())}
    for bucket, functions in BUCKETS.items():
        totals[bucket] = sum(
            v[3]
            for (f, _, name), v in stats.items()
            if any(f.endswith(file) and name == function for file, function in functions)
        )
    return totals


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 2, 4, 8])
    args = parser.parse_args()
    print(
        f"{'layout':>16} {'CPU s':>7} {'wall s':>7} {'stepped s':>12} {'RTF (CPU)':>9} "
        f"{'CPU/receiver s':>15}  time shares (profiled): " + ", ".join(BUCKETS)
    )
    apollo = WORLDS_DIR / "apollo14_ase.yaml"
    cases = [("apollo14_ase", apollo, len(load_layout(apollo).receivers))]
    for name, path, n in cases + [(f"line of {n}", None, n) for n in args.sizes]:
        with tempfile.TemporaryDirectory() as folder_name:
            folder = Path(folder_name)
            path = path or layout_file(n, folder)
            cpu, wall, simulated, ok = run(path, True, folder)
            parts = shares(path, folder)
        total = parts.pop("total")
        text = ", ".join(f"{100 * parts[b] / total:.0f} %" for b in BUCKETS)
        print(
            f"{name:>16} {cpu:>7.1f} {wall:>7.1f} {simulated:>12.1f} {simulated / cpu:>9.2f} "
            f"{cpu / n:>15.2f}  {text}{'' if ok else '  (some station failed)'}",
            flush=True,
        )


if __name__ == "__main__":
    main()
