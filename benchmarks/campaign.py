"""Campaign throughput: insertion trials per CPU-second, and the speed-up of 1 → 2 local
worker processes and of a Dask LocalCluster with two single-threaded workers.

    python benchmarks/campaign.py [--trials N] [--soil clay_particles]

The trials are a campaign's (``campaign --soil SOIL --vary soil.c1=30% --vary
soil.c2=30%``, impedance_ff, 90 mm): the same trials every time, through the same runner
and executors the CLI uses. Trials per CPU-second are taken in this process, one after
another (``time.process_time``); the pools are timed by the wall clock from submitting the
first trial to the last result, workers started beforehand (a pool's start-up is printed
apart), and include the runner's warming the kernels up in this process (0.3 s from the
cache). Prints the figures of this one run; nothing is asserted.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from action_templates.campaign.draws import parse_variation
from action_templates.campaign.executors import DaskExecutor, LocalPoolExecutor
from action_templates.campaign.runner import run_campaign
from action_templates.campaign.trials import InsertionTrial, run_trial
from action_templates.soil.parameters import resolve_soil


def trials_for(soil_name: str, count: int) -> list[InsertionTrial]:
    """Return ``count`` trials of the campaign this benchmark times."""
    soil = resolve_soil(soil_name)
    variations = (parse_variation("soil.c1=30%"), parse_variation("soil.c2=30%"))
    return [
        InsertionTrial(str(soil.path), "impedance_ff", trial, 1, variations)
        for trial in range(count)
    ]


def timed(executor, trials: list[InsertionTrial]) -> float:
    """Return the wall seconds ``executor`` takes to run the trials through the runner."""
    with tempfile.TemporaryDirectory() as folder:
        began = time.perf_counter()
        rows = run_campaign(trials, executor, Path(folder))
        wall = time.perf_counter() - began
    assert len(rows) == len(trials)
    return wall


def warm(executor, trials: list[InsertionTrial], workers: int) -> float:
    """Start the workers (one trial each, compiling or loading the kernels); return s."""
    began = time.perf_counter()
    list(executor.run(run_trial, trials[:workers]))
    return time.perf_counter() - began


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=16)
    parser.add_argument("--soil", default="clay_particles")
    args = parser.parse_args()
    trials = trials_for(args.soil, args.trials)

    run_trial(trials[0])  # the kernels compiled or loaded, the soil files read
    began = time.process_time()
    for trial in trials:
        run_trial(trial)
    cpu = time.process_time() - began
    print(f"{args.trials} trials ({args.soil}, impedance_ff, 90 mm, C1 and C2 ±30 %)")
    print(f"  serial, this process: {args.trials / cpu:.2f} trials per CPU-second")

    walls = {}
    for workers in (1, 2):
        with LocalPoolExecutor(workers) as executor:
            start = warm(executor, trials, workers)
            walls[f"local pool, {workers} worker(s)"] = timed(executor, trials)
        print(f"  local pool of {workers}: started in {start:.1f} s")
    from distributed import LocalCluster

    with (
        LocalCluster(n_workers=2, threads_per_worker=1, processes=True) as cluster,
        DaskExecutor(cluster.scheduler_address) as executor,
    ):
        start = warm(executor, trials, 2)
        walls["Dask LocalCluster, 2 workers"] = timed(executor, trials)
    print(f"  Dask LocalCluster of 2: workers warmed in {start:.1f} s")
    base = walls["local pool, 1 worker(s)"]
    for name, wall in walls.items():
        print(
            f"  {name:>30}: {wall:6.1f} s wall, {args.trials / wall:5.2f} trials/s, "
            f"speed-up {base / wall:4.2f} × over one local worker"
        )


if __name__ == "__main__":
    main()
