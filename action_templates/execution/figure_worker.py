"""Draw a deployment's figures in a second process, while the run goes on.

Matplotlib's import (about 0.4 s) and the figures' drawing (the map about 0.45 s, the record
section 0.25 s) are CPU a deployment spends after its last station, on one core of two.
:class:`FigureWorker`, made as the deployment starts, starts ``sys.executable -m
action_templates.execution.figure_worker``, which imports :mod:`.figures` and draws a small
figure at once (Matplotlib's fonts and the PNG encoder loaded), then draws each figure asked
of it, in order — pickled on its standard input: a name of :data:`.figures.FIGURES`, the
arguments, the path — saves it as :func:`~..files.outputs.save_figure` does (atomically) and
answers the path on its standard output. It reads its input in a thread of its own, so that
a figure asked while it draws another never holds this process up. :meth:`FigureWorker.finish`
waits for the answers and draws here, the same way, every figure not answered (the worker
could not start, died, or failed: a figure that fails here too raises as it always did).
The figures are the same bytes either way (tests/test_figure_worker.py).
"""

from __future__ import annotations

import io
import pickle
import queue
import subprocess
import sys
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from ..files.outputs import save_figure


@dataclass(frozen=True)
class FigureJob:
    """A figure to draw: its name in :data:`.figures.FIGURES`, its arguments, its file."""

    name: str
    arguments: tuple[Any, ...]
    path: Path


def draw(job: FigureJob) -> Path:
    """Draw ``job`` in this process and save it; return its path."""
    from .figures import FIGURES

    figure: Any = FIGURES[job.name]
    return save_figure(figure(*job.arguments), job.path)


class FigureWorker:
    """A second process drawing figures (module doc); with ``start`` False, or if it cannot
    start, this process draws them in :meth:`finish`."""

    def __init__(self, start: bool = True) -> None:
        self._jobs: list[FigureJob] = []
        self._process: subprocess.Popen[bytes] | None = None
        if start:
            try:
                self._process = subprocess.Popen(
                    [sys.executable, "-m", __name__],
                    stdin=subprocess.PIPE,
                    stdout=subprocess.PIPE,
                    stderr=subprocess.DEVNULL,
                )
            except OSError:
                self._process = None

    def asked(self, path: Path) -> bool:
        """Return whether a figure was asked for at ``path``."""
        return any(job.path == path for job in self._jobs)

    def ask(self, name: str, arguments: tuple[Any, ...], path: Path) -> None:
        """Ask for figure ``name`` of ``arguments`` saved at ``path`` (drawn by the worker,
        or here by :meth:`finish`)."""
        job = FigureJob(name, arguments, path)
        self._jobs.append(job)
        process = self._process
        if process is None or process.stdin is None:
            return
        try:
            pickle.dump(job, process.stdin, protocol=pickle.HIGHEST_PROTOCOL)
            process.stdin.flush()
        except (OSError, pickle.PicklingError, AttributeError, TypeError):
            self.stop()  # what it did not answer is drawn here

    def finish(self) -> list[Path]:
        """Wait for the worker and draw here what it did not save; return the paths asked
        for, in order, and forget them (a later figure is drawn here)."""
        saved = self._answers()
        jobs, self._jobs = self._jobs, []
        return [job.path if job.path in saved else draw(job) for job in jobs]

    def _answers(self) -> set[Path]:
        """Close the worker's input; return the paths it answered (each saved before its
        answer) once it has ended."""
        process, self._process = self._process, None
        if process is None or process.stdin is None or process.stdout is None:
            return set()
        saved: set[Path] = set()
        try:
            process.stdin.close()
            while True:
                saved.add(pickle.load(process.stdout))
        except (EOFError, OSError, pickle.UnpicklingError):
            pass
        process.wait()
        return saved

    def stop(self) -> None:
        """Stop the worker (a run stopped half-way): :meth:`finish` then draws here."""
        process, self._process = self._process, None
        if process is not None:
            process.kill()
            process.wait()


def _warm_up() -> None:
    """Draw and encode a small figure with text: Matplotlib's fonts and the PNG encoder
    loaded before the figures that count."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=(1, 1))
    figure.subplots().set_title("warm")
    figure.savefig(io.BytesIO(), format="png", bbox_inches="tight")


def _serve(jobs: IO[bytes], answers: IO[bytes]) -> None:
    """Draw every job read from ``jobs``, in order, answering each path on ``answers``;
    the jobs are read by a thread as they come."""
    asked: queue.Queue[FigureJob | None] = queue.Queue()

    def read() -> None:
        try:
            while True:
                asked.put(pickle.load(jobs))
        except (EOFError, OSError, pickle.UnpicklingError):
            pass  # the input's end, or a job cut short (its sender died)
        finally:  # whatever ended the input, draw no more: the worker ends
            asked.put(None)

    threading.Thread(target=read, daemon=True).start()
    _warm_up()
    while (job := asked.get()) is not None:
        pickle.dump(draw(job), answers, protocol=pickle.HIGHEST_PROTOCOL)
        answers.flush()


if __name__ == "__main__":
    from . import figures  # noqa: F401  (the import is the point: before any job comes)

    _serve(sys.stdin.buffer, sys.stdout.buffer)
