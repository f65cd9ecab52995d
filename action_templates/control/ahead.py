"""A controller's step kernel compiled ahead, in a second process, while a deployment plans.

numba compiles one kernel at a time in one process, and a first run of ``deploy-network``
spends most of its time compiling: the planner's inverse kinematics first, the impedance
controller's step kernel (about 9 s of CPU) only when the first insertion starts. With two
cores the two can overlap: :func:`compile_ahead`, called as the command starts, starts
``sys.executable -m action_templates.control.ahead NAME``, which compiles the kernel of the
controller ``NAME`` (its kind's :class:`StepKernel`) into a private folder beside the keyed
cache (:mod:`action_templates.kernel_cache`); :func:`ready`, called when a controller is
built, waits for it and moves its files into the keyed folder, never over a file already
there. So the two processes never write one file (numba's index of a kernel is read,
changed and written back: two writers could lose an entry), and a child that fails or is
killed costs only time: what it did not leave, the parent compiles as before. A warm run
starts no child (the kernel's index is in the keyed folder already).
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


@dataclass
class _Child:
    """The compiling process, the folder it writes, and the kernel it compiles."""

    process: subprocess.Popen[bytes]
    folder: Path
    cache: Path
    step: StepKernel


_child: _Child | None = None


def compile_ahead(controller: str | None) -> None:
    """Start compiling the step kernel of ``controller`` (a known name; None: the templates'
    own, nothing started) in a second process, unless numba runs without compiling, the
    kernel is cached already, or a child runs already."""
    global _child
    if controller is None or _child is not None:
        return
    from .registry import controller_kind

    step = controller_kind(controller).kernel
    if step is None:
        return
    import numba  # noqa: F401 (its settings below: plain attributes, untyped)

    config: Any = sys.modules["numba.core.config"]
    if config.DISABLE_JIT or step.cached():
        return
    cache = Path(config.CACHE_DIR)
    folder = Path(tempfile.mkdtemp(prefix=f"{cache.name}.ahead-", dir=cache.parent))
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
    _child = _Child(process, folder, cache, step)
    atexit.register(_finish, wait=False)


def ready() -> None:
    """Wait for the child, if one compiles (numba's ``numba:compile`` event meanwhile: the
    progress bar says so), and take what it compiled into the keyed cache."""
    child = _child
    if child is None:
        return
    from numba.core import event

    step = child.step
    details = {"dispatcher": step.kernel, "args": step.arguments, "return_type": None}
    with event.trigger_event("numba:compile", data=details):
        _finish(wait=True)


def _finish(wait: bool) -> None:
    """Take the child's files if it has ended (after waiting for it, if ``wait``), else
    stop it; remove its folder."""
    global _child
    child, _child = _child, None
    if child is None:
        return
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
    """Compile the step kernel of the controller ``argv[0]`` (the child's work)."""
    from .registry import controller_kind

    step = controller_kind(argv[0]).kernel
    if step is not None:
        step.compile()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
