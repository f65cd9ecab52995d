"""A deployment's kernels compiled in a second process on a first run
(:mod:`action_templates.control.ahead`): taken into the keyed cache kernel by kernel, never
over the parent's own files, and a failed child costs nothing but time."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

from action_templates.control import ahead
from action_templates.control.impedance import STEP_KERNEL

SCRIPT = """
from pathlib import Path
from types import SimpleNamespace

import numba

from action_templates.control import ahead

also = ("action_templates.sim.soil_plant:SOIL_KERNEL",)
ahead.compile_ahead("impedance_ff", also)
started = ahead._child is not None
kernels = ahead.ahead_kernels("impedance_ff", also)
for step in kernels:  # each looks up, waits for the child if it must, and loads
    step.compile()
cached = all(step.cached() for step in kernels)
# numba counts a kernel loaded from its cache a hit, one compiled here a miss.
hits = sum(sum(step.kernel.stats.cache_hits.values()) for step in kernels)
misses = sum(sum(step.kernel.stats.cache_misses.values()) for step in kernels)
folders = len(list(Path(numba.config.CACHE_DIR).parent.iterdir()))
print(started, cached, len(kernels), hits, misses, folders)
"""


def _run(cache_home: Path) -> list[str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env["XDG_CACHE_HOME"] = str(cache_home)
    done = subprocess.run(
        [sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True, check=False
    )
    assert done.returncode == 0, done.stderr
    return done.stdout.split()


def test_a_first_run_compiles_the_step_kernel_in_a_second_process(tmp_path: Path):
    # Cold: a child compiles the kernels (the soil plant's last, named by a higher layer);
    # the parent, waiting at once for the first, compiles the last itself and loads the
    # others from the cache; the child's folder is gone.
    started, cached, count, hits, misses, folders = _run(tmp_path)
    assert (started, cached, hits, misses, folders) == (
        "True",
        "True",
        str(int(count) - 1),
        "1",
        "1",
    )
    # Warm: no child, each loaded.
    assert _run(tmp_path) == ["False", "True", count, count, "0", "1"]


def test_the_merge_leaves_the_parents_own_files(tmp_path: Path):
    child, parent = tmp_path / "child", tmp_path / "parent"
    for name, text in [("a.nbi", "a"), ("a.1.nbc", "a1"), ("b.nbi", "b"), ("b.1.nbc", "b1")]:
        (child / "control_x").mkdir(parents=True, exist_ok=True)
        (child / "control_x" / name).write_text(text)
    (parent / "control_x").mkdir(parents=True)
    (parent / "control_x" / "b.nbi").write_text("own")
    (parent / "control_x" / "b.1.nbc").write_text("own1")
    ahead.merge(child, parent)
    found = {p.name: p.read_text() for p in (parent / "control_x").iterdir()}
    assert found == {"a.nbi": "a", "a.1.nbc": "a1", "b.nbi": "own", "b.1.nbc": "own1"}


def test_a_failed_child_leaves_nothing(tmp_path: Path):
    folder, cache = tmp_path / "key.ahead-1", tmp_path / "key"
    (folder / "key" / "control_x").mkdir(parents=True)
    (folder / "key" / "control_x" / "a.nbi").write_text("a")
    failing = subprocess.Popen([sys.executable, "-c", "raise SystemExit(3)"])
    ahead._child = ahead._Child(failing, folder, cache, [STEP_KERNEL])
    ahead.ready()
    assert ahead._child is None
    assert not folder.exists()
    assert not cache.exists()


def test_a_kernel_sealed_is_taken_while_the_child_compiles_the_next(tmp_path: Path):
    folder, cache = tmp_path / "key.ahead-1", tmp_path / "key"
    work = folder / "key"
    (work / "control_x").mkdir(parents=True)
    (work / "control_x" / "a.nbi").write_text("a")
    (work / "control_x" / "a.1.nbc").write_text("a1")
    ahead.seal(work, folder / "done-0")  # the child's first kernel
    (work / "control_x" / "b.nbi").write_text("b")  # its second, being written
    running = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    ahead._child = ahead._Child(running, folder, cache, [STEP_KERNEL, STEP_KERNEL])
    try:
        ahead.ready(0)
        assert ahead._child is not None and running.poll() is None
        assert sorted(p.name for p in (cache / "control_x").iterdir()) == ["a.1.nbc", "a.nbi"]
    finally:
        ahead._finish()
    assert ahead._child is None and running.poll() is not None
    assert not folder.exists()
    assert sorted(p.name for p in (cache / "control_x").iterdir()) == ["a.1.nbc", "a.nbi"]


def test_while_it_waits_the_parent_compiles_the_childs_last_kernel(tmp_path: Path):
    folder, cache = tmp_path / "key.ahead-1", tmp_path / "key"
    folder.mkdir()
    compiled: list[tuple[str, ...]] = []
    last = ahead.StepKernel(
        SimpleNamespace(_cache=SimpleNamespace(), compile=compiled.append), ("x",)
    )
    sealing = f"import os, time; time.sleep(0.5); os.mkdir({str(folder / 'done-0')!r})"
    child = subprocess.Popen([sys.executable, "-c", sealing + "; time.sleep(60)"])
    ahead._child = ahead._Child(child, folder, cache, [STEP_KERNEL, last])
    ahead.ready(0)  # the first kernel is not sealed yet: the parent compiles the last
    assert compiled == [("x",)]
    assert ahead._child is None and child.poll() is not None  # nothing more to give
    assert not folder.exists()
