"""The figure worker: a deployment's figures drawn in a second process are the bytes this
process draws, and a worker that cannot start or dies leaves no figure undrawn."""

from __future__ import annotations

import pickle
import subprocess
import sys
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pytest

from action_templates.execution.figure_worker import FigureJob, FigureWorker, draw
from action_templates.execution.map_input import MapInput
from action_templates.execution.network import NetworkRun, stations_of
from action_templates.execution.shot_gathers import Gather, GatherTrace, Shot
from action_templates.network.layout import load_layout
from action_templates.paths import PROJECT_ROOT, WORLDS_DIR
from action_templates.planning.planner import plan_network
from action_templates.survey.refraction import TwoLayer
from action_templates.templates.registry import load_registry


@pytest.fixture(scope="module")
def jobs() -> list[tuple[str, tuple]]:
    """The map of the Apollo line as planned and a record section of one trace."""
    plan = plan_network(load_layout(WORLDS_DIR / "apollo14_ase.yaml"), load_registry())
    run = NetworkRun(plan, stations=stations_of(plan), seed=plan.layout.seed)
    shot = Shot(0, "source", "s", (0.0, 0.0, 0.0), datetime(2030, 1, 1, tzinfo=UTC))
    counts = (np.sin(np.arange(650) / 5.0) * 100).astype(np.int32)
    trace = GatherTrace("G1", "G1", 1, (3.0, 0.0, 0.0), 3.0, counts, 0.03)
    gather = Gather(shot, (trace,), 0.3, 0.002)
    return [
        ("map", (MapInput.of(run),)),
        ("record_section", ([gather], TwoLayer(), "record section", None)),
    ]


def _here(jobs, folder: Path) -> list[bytes]:
    return [draw(FigureJob(n, a, folder / f"{n}.png")).read_bytes() for n, a in jobs]


def test_the_workers_figures_are_the_bytes_drawn_here(jobs, tmp_path: Path):
    worker = FigureWorker()
    (tmp_path / "worker").mkdir()
    for name, arguments in jobs:
        worker.ask(name, arguments, tmp_path / "worker" / f"{name}.png")
    assert worker.asked(tmp_path / "worker" / "map.png")
    paths = worker.finish()
    assert [p.name for p in paths] == ["map.png", "record_section.png"]
    assert [p.read_bytes() for p in paths] == _here(jobs, tmp_path)
    assert not worker.asked(tmp_path / "worker" / "map.png")  # forgotten once finished


@pytest.mark.parametrize("fault", ["not started", "stopped", "died"])
def test_a_figure_the_worker_did_not_save_is_drawn_here(jobs, tmp_path: Path, fault: str):
    worker = FigureWorker(start=fault != "not started")
    (tmp_path / "worker").mkdir()
    if fault == "died":  # before it was asked anything: the pipe breaks, or no answer comes
        assert worker._process is not None
        worker._process.kill()
        worker._process.wait()
    for name, arguments in jobs:
        worker.ask(name, arguments, tmp_path / "worker" / f"{name}.png")
    if fault == "stopped":
        worker.stop()
    paths = worker.finish()
    assert [p.read_bytes() for p in paths] == _here(jobs, tmp_path)


def test_a_figure_the_worker_cannot_write_fails_here_as_it_would_have(jobs, tmp_path: Path):
    """Its folder is a file: the worker answers nothing, and the figure, drawn here, raises
    what drawing it here raises (no figure lost in silence)."""
    (tmp_path / "taken").write_text("a file, not a folder")
    name, arguments = jobs[1]
    job = FigureJob(name, arguments, tmp_path / "taken" / "record_section.png")
    with pytest.raises(OSError) as here:
        draw(job)
    worker = FigureWorker()
    worker.ask(job.name, job.arguments, job.path)
    with pytest.raises(type(here.value)):
        worker.finish()


def test_a_worker_whose_input_is_cut_short_ends():
    """A job cut short (its sender died mid-write) ends the worker, which waits no more."""
    process = subprocess.Popen(
        [sys.executable, "-m", "action_templates.execution.figure_worker"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        cwd=PROJECT_ROOT,
    )
    assert process.stdin is not None and process.stdout is not None
    process.stdin.write(pickle.dumps(("x" * 1000,))[:20])
    process.stdin.close()
    assert process.stdout.read() == b""  # no answer, and the pipe closes: it ended
    assert process.wait() == 0
