"""A deployment's control kernels compiled ahead, in a second process, while it plans.

numba compiles one kernel at a time in one process, and a first run of ``deploy-network``
spends most of its time compiling: the planner's inverse kinematics first, then, as the
robot starts moving, the arm's state with a spike held, the joint-space path and the
controller's step kernel (about 13 s of CPU together). With two cores the two can overlap:
:func:`compile_ahead`, called as the command starts, starts ``sys.executable -m
action_templates.control.ahead NAME``, which compiles :func:`deployment_kernels` for the
controller ``NAME`` into a private folder beside the keyed cache
(:mod:`action_templates.kernel_cache`). In this process, the first time numba looks one of
them up in its cache (the kernel's first call), :func:`ready` waits for the child and moves
its files into the keyed folder, never over a file already there; the lookup then finds
the kernel. So the two processes never write one file (numba's index of a kernel is read,
changed and written back: two writers could lose an entry), and a child that fails or is
killed costs only time: what it did not leave, this process compiles as before. A warm run
starts no child (the controller's kernel is in the keyed folder already).
"""

from __future__ import annotations

import atexit
import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numba

#: How long :func:`ready` waits for the child before it stops it and compiles itself, s.
CHILD_TIMEOUT_S = 600.0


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

    def wait_for_child(self) -> None:
        """Make numba's cache lookup of the kernel for :attr:`arguments` (its first call in
        this process) call :func:`ready` first."""
        cache = self.kernel._cache
        look_up = cache.load_overload

        def load_overload(signature: Any, target_context: Any) -> Any:
            if tuple(signature) == self.arguments:
                ready()
            return look_up(signature, target_context)

        cache.load_overload = load_overload

    def look_up_plainly(self) -> None:
        """Undo :meth:`wait_for_child`."""
        vars(self.kernel._cache).pop("load_overload", None)


def deployment_kernels(controller: str) -> list[StepKernel]:
    """Return the kernels a deployment with ``controller`` compiles once its robot moves
    (those not compiled by then: the planner compiles the rest), in the order it calls
    them: the arm's state (:meth:`~..sim.arm.Arm.state_reader`; the contact search's), a
    joint move's step (:func:`~.joint.joint_step`), a line's step with the default
    impedance (:func:`~.impedance.impedance_step`), the controller's step kernel."""
    from . import impedance, joint
    from .chain import chain_terms_into
    from .registry import controller_kind

    arm_state = (numba.types.float64[:, ::1], *(numba.types.float64[::1],) * 5)
    found = [StepKernel(chain_terms_into, arm_state), joint.FUSED_KERNEL, impedance.FUSED_KERNEL]
    step = controller_kind(controller).kernel
    return found if step is None or step in found else [*found, step]


@dataclass
class _Child:
    """The compiling process, the folder it writes, and the kernels it compiles."""

    process: subprocess.Popen[bytes]
    folder: Path
    cache: Path
    kernels: list[StepKernel]


_child: _Child | None = None


def compile_ahead(controller: str | None) -> None:
    """Start compiling :func:`deployment_kernels` for ``controller`` (a known name; None:
    the templates' own, nothing started) in a second process, unless numba runs without
    compiling, the controller's kernel is cached already, or a child runs already."""
    global _child
    if controller is None or _child is not None:
        return
    config: Any = numba.config  # its settings: plain attributes, untyped
    # Without a cache folder (numba's cache beside the sources) none to compile beside.
    kernels = [] if config.DISABLE_JIT or not config.CACHE_DIR else deployment_kernels(controller)
    if not kernels or kernels[-1].cached():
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
            [sys.executable, "-m", __name__, controller],
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    except OSError:
        shutil.rmtree(folder, ignore_errors=True)
        return
    _child = _Child(process, folder, cache, kernels)
    for step in kernels:
        step.wait_for_child()
    atexit.register(_finish, wait=False)


def ready() -> None:
    """Wait for the child, if one compiles (numba's ``numba:compile`` event meanwhile: the
    progress bar says so), and take what it compiled into the keyed cache."""
    child = _child
    if child is None:
        return
    from numba.core import event

    step = child.kernels[-1]
    details = {"dispatcher": step.kernel, "args": step.arguments, "return_type": None}
    with event.trigger_event("numba:compile", data=details):
        _finish(wait=True)


def _finish(wait: bool) -> None:
    """Take the child's files if it has ended (after waiting for it, if ``wait``), else
    stop it; remove its folder; let numba look the kernels up plainly again."""
    global _child
    child, _child = _child, None
    if child is None:
        return
    for step in child.kernels:
        step.look_up_plainly()
    try:
        code = child.process.wait(CHILD_TIMEOUT_S if wait else 0)
    except subprocess.TimeoutExpired:
        child.process.kill()
        child.process.wait()
    else:
        if code == 0:
            merge(child.folder / child.cache.name, child.cache)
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


def main(argv: list[str]) -> int:
    """Compile :func:`deployment_kernels` for the controller ``argv[0]`` (the child's work)."""
    for step in deployment_kernels(argv[0]):
        step.compile()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
