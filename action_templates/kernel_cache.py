"""Where numba keeps the compiled kernels: a folder keyed by every kernel source.

Numba checks a cached kernel against its own file's time stamp only (numba docs, "Notes on
Caching", limitations: invalidation "fails to recognize changes in symbols defined in a
different file", and globals are frozen as constants); the kernels here call kernels in other
files (``control/vec3.py`` from ``control/chain.py`` and ``sim/soil_plant.py``), so an edit to
a callee could run old machine code. The cache therefore lives in a folder named by a hash
of every kernel source (each file that imports numba, and the package's modules it imports
from, whose constants numba freezes into the code), numba's version and Python's:
``$XDG_CACHE_HOME/action-templates/numba/KEY`` (``~/.cache`` without ``XDG_CACHE_HOME``),
or ``$NUMBA_CACHE_DIR/KEY`` when the user sets numba's own variable. An edit to any of
those files compiles every kernel afresh, once.

Numba reads ``NUMBA_CACHE_DIR`` when ``numba.core.config`` is first imported: the package's
``__init__`` calls :func:`key_before_numba`, which sets it as numba's import starts (a finder
on ``sys.meta_path``), so that a command that compiles nothing (``--help``, ``templates
list``) neither hashes the sources nor imports numba. Worker processes inherit the folder.
A first ``deploy-network`` compiles its control kernels in a second process into a folder
beside it, ``KEY.ahead-…``, moved in and removed as the run needs them
(:mod:`action_templates.control.ahead`).
"""

from __future__ import annotations

import functools
import os
import re
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

PACKAGE_DIR = Path(__file__).resolve().parent
#: A module that defines compiled kernels: it imports numba.
_KERNEL_MODULE = re.compile(r"^import numba$", re.MULTILINE)
#: A relative import at the start of a line (the dots, the module path after them).
_RELATIVE_IMPORT = re.compile(r"^\s*from (\.+)([\w.]*) import", re.MULTILINE)
#: The key's length in hex digits (64 bits: no two sources in one cache collide).
KEY_DIGITS = 16


def _imported(path: Path, text: str) -> set[Path]:
    """Return the package's source files ``text`` (the file ``path``) imports relatively."""
    found = set()
    for dots, module in _RELATIVE_IMPORT.findall(text):
        base = path.parent
        for _ in range(len(dots) - 1):
            base = base.parent
        target = base.joinpath(*module.split(".")) if module else base
        for candidate in (target.with_suffix(".py"), target / "__init__.py"):
            if candidate.is_file():
                found.add(candidate)
    return found


def kernel_sources(package: Path = PACKAGE_DIR) -> list[Path]:
    """Return every file the compiled kernels depend on, sorted: each module below
    ``package`` that imports numba, and the package's modules each imports from."""
    sources: set[Path] = set()
    for path in package.rglob("*.py"):
        text = path.read_text(encoding="utf-8")
        if _KERNEL_MODULE.search(text):
            sources |= {path, *_imported(path, text)}
    return sorted(sources)


def cache_key(package: Path = PACKAGE_DIR) -> str:
    """Return the hash of the kernel sources (their paths below ``package`` and their
    bytes), numba's version and Python's, as :data:`KEY_DIGITS` hex digits."""
    import hashlib  # here, as numba's import starts: a command that compiles nothing
    from importlib import metadata  # imports neither (their import is most of the cost)

    try:
        numba_version = metadata.version("numba")
    except metadata.PackageNotFoundError:  # its import, about to start, says so
        numba_version = "not installed"
    digest = hashlib.sha256()
    digest.update(f"numba {numba_version} python {sys.version}\n".encode())
    for path in kernel_sources(package):
        digest.update(f"{path.relative_to(package).as_posix()}\n".encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:KEY_DIGITS]


def cache_dir(key: str) -> Path:
    """Return the folder for the kernels of ``key``: below ``NUMBA_CACHE_DIR`` when the user
    set it (already the keyed folder, when this process inherited it), else below the user's
    cache folder."""
    given = os.environ.get("NUMBA_CACHE_DIR")
    if given:
        return Path(given) if Path(given).name == key else Path(given) / key
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "action-templates" / "numba" / key


class _BeforeNumba:
    """A ``sys.meta_path`` finder that keys numba's cache as numba's import starts, then
    steps aside (it finds nothing itself)."""

    def find_spec(self, name: str, path: object = None, target: object = None) -> None:
        """Key the cache when ``name`` is numba; let the other finders find every module."""
        if name == "numba":
            sys.meta_path.remove(self)
            use_keyed_cache()


def key_before_numba() -> None:
    """Key numba's cache now if numba is imported already, else as its import starts."""
    if "numba" in sys.modules:
        use_keyed_cache()
    elif not any(isinstance(finder, _BeforeNumba) for finder in sys.meta_path):
        sys.meta_path.insert(0, _BeforeNumba())


def use_keyed_cache() -> Path:
    """Point numba's cache at the folder keyed by the kernel sources, before any kernel is
    compiled or loaded; return it."""
    folder = cache_dir(cache_key())
    os.environ["NUMBA_CACHE_DIR"] = str(folder)
    config: Any = sys.modules.get("numba.core.config")  # numba's settings: plain attributes
    if config is not None:  # numba came first (a user's script): its setting, read at import
        config.CACHE_DIR = str(folder)
    return folder


class CompileWatch:
    """Numba's compiles seen as they happen (its ``numba:compile`` events, which a kernel
    loaded from the cache does not raise): ``on_change(True)`` when a kernel called from
    Python starts compiling (with the kernels it calls), ``on_change(False)`` when it is
    done; :attr:`seconds` is the wall time spent compiling so far."""

    def __init__(self, on_change: Callable[[bool], None]) -> None:
        self.on_change = on_change
        self.seconds = 0.0
        self._depth = 0  # the kernels compiling now: the outer one and its callees
        self._started = 0.0
        self._listener: object | None = None

    def compiling(self) -> bool:
        """Return whether a kernel is compiling now."""
        return self._depth > 0

    def began(self) -> None:
        """Numba starts compiling a kernel (the outer one, or a callee of it)."""
        self._depth += 1
        if self._depth == 1:
            self._started = time.monotonic()
            self.on_change(True)

    def ended(self) -> None:
        """Numba is done compiling a kernel."""
        self._depth -= 1
        if self._depth == 0:
            self.seconds += time.monotonic() - self._started
            self.on_change(False)

    def start(self) -> None:
        """Watch the compiles from now on (importing numba: a command that shows progress
        runs kernels, most often after its display starts)."""
        if self._listener is None:
            from numba.core import event

            self._listener = _forwarder()(self)
            event.register("numba:compile", self._listener)

    def stop(self) -> None:
        """Stop watching."""
        if self._listener is not None:
            from numba.core import event

            event.unregister("numba:compile", self._listener)
            self._listener = None


@functools.cache
def _forwarder() -> type:
    """Return numba's event listener class, its events forwarded to a :class:`CompileWatch`
    (numba's ``register`` takes its own ``Listener`` only)."""
    from numba.core import event

    class Forwarder(event.Listener):
        def __init__(self, watch: CompileWatch) -> None:
            self.watch = watch

        def on_start(self, event: object) -> None:
            self.watch.began()

        def on_end(self, event: object) -> None:
            self.watch.ended()

    return Forwarder
