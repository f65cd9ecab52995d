"""A deployment's kernels compiled ahead, in a second process, while it plans.

numba compiles one kernel at a time in one process, and a first run of ``deploy-network``
spends most of its time compiling: the arm's state and the planner's inverse kinematics
first, then, as the robot starts moving, the joint-space path, a line's impedance step (the
longest, 14 s of CPU with the arm's chain it calls) and the controller's step kernel, and
kernels of higher layers a command names (the soil plant's). With two cores the two can
overlap: the line's step and what follows it in a second process, the rest here as it is
called (:func:`deployment_kernels`). :func:`compile_ahead`,
called as the command starts, starts ``sys.executable -m action_templates.control.ahead
NAME [MODULE:ATTRIBUTE ...]``, which compiles :func:`deployment_kernels` for the controller
``NAME``, then each named :class:`StepKernel`, in the order the run calls them, into a
private folder beside the keyed cache (:mod:`action_templates.kernel_cache`). After each
kernel the child moves what it wrote into a folder of its own, ``done-K``, renamed into
place last, and goes on. In this process, the first time numba looks kernel K up in its
cache (its first call), :func:`ready` waits for ``done-K`` (not for the kernels after it)
and moves the files of ``done-0`` … ``done-K`` into the keyed folder, never over a file
already there; the lookup then finds the kernel. So the two processes never write one file
(numba's index of a kernel is read, changed and written back: two writers could lose an
entry), never read a folder being written, and a child that fails or is killed costs only
time: what it did not leave, this process compiles as before. At its first wait, this
process compiles the child's last kernel itself, if one comes after the awaited one (it
would only wait; the child is stopped once it has nothing more to give). A warm run starts no child
(every kernel is in the keyed folder already).
"""

from __future__ import annotations

import atexit
import importlib
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numba

#: How long :func:`ready` waits for the child before it stops it and compiles itself, s.
CHILD_TIMEOUT_S = 600.0
#: How often :func:`ready` looks for the kernel it waits for, s.
POLL_S = 0.02
#: The numba types of a kernel's arguments: a C-contiguous float vector (the arm's packed
#: state, targets, gains, workspaces) and the chain's C-contiguous table of joints.
VECTOR = numba.types.float64[::1]
TABLE = numba.types.float64[:, ::1]


@dataclass(frozen=True)
class StepKernel:
    """A compiled kernel (a numba dispatcher) and the numba types of the arguments its
    controller passes each step: what :func:`compile_ahead` compiles."""

    kernel: Any
    arguments: tuple[Any, ...]

    def compile(self) -> None:
        """Compile the kernel for :attr:`arguments` into numba's cache (or load it)."""
        self.kernel.compile(self.arguments)

    def cached(self) -> bool:
        """Return whether numba's cache folder holds an index for the kernel (a warm run)."""
        return Path(self.kernel._cache._cache_file._index_path).is_file()

    def wait_for_child(self, place: int) -> None:
        """Make numba's cache lookup of the kernel for :attr:`arguments` (its first call in
        this process) call :func:`ready` for the child's kernel ``place`` first."""
        cache = self.kernel._cache
        look_up = cache.load_overload

        def load_overload(signature: Any, target_context: Any) -> Any:
            if tuple(signature) == self.arguments:
                ready(place)
            return look_up(signature, target_context)

        cache.load_overload = load_overload

    def look_up_plainly(self) -> None:
        """Undo :meth:`wait_for_child`."""
        vars(self.kernel._cache).pop("load_overload", None)


def deployment_kernels(controller: str) -> list[StepKernel]:
    """Return the kernels a deployment with ``controller`` compiles in a second process,
    in the order it calls them: a line's step with the default impedance
    (:func:`~.impedance.impedance_step`, 10 s of CPU on top of the arm's chain it calls),
    then the controller's step kernel. This process compiles the others as it calls them:
    the arm's state (4 s) as the planner needs it, a joint move's step (3 s) as the run
    starts, while the child still compiles the line's step (one cold Apollo deployment
    ends 3-4 s sooner than when the child compiled the arm's state and the joint step
    first and this process waited for them)."""
    from . import impedance
    from .registry import controller_kind

    found = [impedance.FUSED_KERNEL]
    step = controller_kind(controller).kernel
    return found if step is None or step in found else [*found, step]


def named_kernel(reference: str) -> StepKernel:
    """Return the :class:`StepKernel` ``module:ATTRIBUTE`` names (a higher layer's kernel,
    which this package may not import by name)."""
    module, _, attribute = reference.partition(":")
    found = getattr(importlib.import_module(module), attribute)
    if not isinstance(found, StepKernel):
        raise TypeError(f"{reference} is not a StepKernel")
    return found


def ahead_kernels(controller: str, also: Sequence[str]) -> list[StepKernel]:
    """Return what the child compiles, in order: :func:`deployment_kernels` for
    ``controller``, then the kernels ``also`` names (:func:`named_kernel`)."""
    return [*deployment_kernels(controller), *map(named_kernel, also)]


@dataclass
class _Child:
    """The compiling process, the folder it writes, the kernels it compiles, how many of
    them this process has taken and whether it compiled the child's last itself."""

    process: subprocess.Popen[bytes]
    folder: Path
    cache: Path
    kernels: list[StepKernel]
    taken: int = 0
    compiled_here: bool = False


_child: _Child | None = None


def compile_ahead(controller: str | None, also: Sequence[str] = ()) -> None:
    """Start compiling :func:`ahead_kernels` for ``controller`` (a known name; None: the
    templates' own, nothing started) and ``also`` (``module:ATTRIBUTE`` names of kernels
    the command calls after the controller's) in a second process, unless numba runs
    without compiling, every kernel is cached already, or a child runs already."""
    global _child
    if controller is None or _child is not None:
        return
    config: Any = numba.config  # its settings: plain attributes, untyped
    # Without a cache folder (numba's cache beside the sources) none to compile beside.
    off = config.DISABLE_JIT or not config.CACHE_DIR
    kernels = [] if off else ahead_kernels(controller, also)
    if all(step.cached() for step in kernels):
        return
    cache = Path(config.CACHE_DIR)
    try:
        cache.mkdir(parents=True, exist_ok=True)
        folder = Path(tempfile.mkdtemp(prefix=f"{cache.name}.ahead-", dir=cache.parent))
    except OSError:  # a cache that cannot be written: nothing ahead
        return
    env = {**os.environ, "NUMBA_CACHE_DIR": str(folder / cache.name)}
    try:
        process = subprocess.Popen(
            [sys.executable, "-m", __name__, controller, *also],
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    except OSError:
        shutil.rmtree(folder, ignore_errors=True)
        return
    _child = _Child(process, folder, cache, kernels)
    for place, step in enumerate(kernels):
        step.wait_for_child(place)
    atexit.register(_finish)


def ready(place: int | None = None) -> None:
    """Wait for the child to have compiled its kernel ``place`` (None: all), if one
    compiles (numba's ``numba:compile`` event meanwhile: the progress bar says so), and
    take what it compiled up to that kernel into the keyed cache."""
    child = _child
    if child is None:
        return
    from numba.core import event

    last = len(child.kernels) - 1 if place is None else place
    if _take(child) and child.taken <= last:
        step = child.kernels[last]
        details = {"dispatcher": step.kernel, "args": step.arguments, "return_type": None}
        with event.trigger_event("numba:compile", data=details):
            _compile_the_last_here(child, last)
            deadline = time.monotonic() + CHILD_TIMEOUT_S
            while time.monotonic() < deadline:
                time.sleep(POLL_S)
                if not _take(child) or child.taken > last:
                    break
    if child.taken <= last or child.taken == len(child.kernels):
        _finish()  # it failed, or it has nothing more to give


def _compile_the_last_here(child: _Child, waited_for: int) -> None:
    """Compile the child's last kernel in this process at the first wait, if it comes
    after the one waited for: this process would only wait (the child, going in order,
    reaches it last). Once: a later wait may be short, and a kernel before the last long."""
    if not child.compiled_here and len(child.kernels) - 1 > waited_for:
        child.compiled_here = True
        step = child.kernels.pop()  # the child's copy is never taken
        step.look_up_plainly()
        step.compile()


def _take(child: _Child) -> bool:
    """Take the child's finished kernels into the keyed cache; return whether more may
    come (it runs)."""
    running = child.process.poll() is None  # first: a kernel sealed before it ended is seen
    while child.taken < len(child.kernels):
        sealed = child.folder / f"done-{child.taken}"
        if not sealed.is_dir():
            return running
        merge(sealed, child.cache)
        child.kernels[child.taken].look_up_plainly()
        child.taken += 1
    return False


def _finish() -> None:
    """Take what the child finished, stop it if it runs, remove its folder and let numba
    look the kernels up plainly again."""
    global _child
    child, _child = _child, None
    if child is None:
        return
    _take(child)
    for step in child.kernels:
        step.look_up_plainly()
    if child.process.poll() is None:
        child.process.kill()
    child.process.wait()
    shutil.rmtree(child.folder, ignore_errors=True)


def merge(source: Path, target: Path) -> None:
    """Move each kernel's cache files (its ``.nbi`` index, then its ``.nbc`` data) from
    the folder ``source`` into the same place below ``target``, leaving every kernel whose
    index ``target`` holds already (its own files are never touched)."""
    for index in sorted(source.rglob("*.nbi")):
        place = target / index.relative_to(source)
        if place.exists():
            continue
        place.parent.mkdir(parents=True, exist_ok=True)
        for data in index.parent.glob(f"{index.stem}.*.nbc"):
            os.replace(data, place.parent / data.name)
        os.replace(index, place)  # last: an index never names data not there yet


def seal(work: Path, sealed: Path) -> None:
    """Move every kernel's files from the folder ``work`` into the new folder ``sealed``,
    which appears in one rename when they are all there."""
    partial = sealed.with_name(sealed.name + ".partial")
    partial.mkdir()
    if work.is_dir():
        merge(work, partial)
    os.replace(partial, sealed)


def main(argv: list[str]) -> int:
    """Compile :func:`ahead_kernels` for the controller ``argv[0]`` and the kernels
    ``argv[1:]`` names, sealing each kernel's files in ``done-K`` beside numba's cache
    folder (the child's work)."""
    config: Any = numba.config
    work = Path(config.CACHE_DIR)
    for place, step in enumerate(ahead_kernels(argv[0], argv[1:])):
        step.compile()
        seal(work, work.parent / f"done-{place}")
    return 0


if __name__ == "__main__":
    # The module by its name, not this __main__ copy: the kernels named are its StepKernels.
    sys.exit(importlib.import_module("action_templates.control.ahead").main(sys.argv[1:]))
