"""A deployment's control kernels compiled in a second process on a first run
(:mod:`action_templates.control.ahead`): taken into the keyed cache, never over the
parent's own files, and a failed child costs nothing but time."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from action_templates.control import ahead
from action_templates.control.impedance import STEP_KERNEL

SCRIPT = """
from pathlib import Path

import numba
from numba.core import event

from action_templates.control import ahead

compiles = []


class Seen(event.Listener):
    def on_start(self, ev):
        compiles.append(ev.data["dispatcher"].py_func.__name__)

    def on_end(self, ev):
        pass


ahead.compile_ahead("impedance_ff")
started = ahead._child is not None
event.register("numba:compile", Seen())
kernels = ahead.deployment_kernels("impedance_ff")
for step in kernels:  # the first looks up, waits for the child (the one compile seen here)
    step.compile()  # and each is loaded from the cache the child filled
cached = all(step.cached() for step in kernels)
folders = len(list(Path(numba.config.CACHE_DIR).parent.iterdir()))
print(started, cached, ",".join(compiles) or "none", folders)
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
    # Cold: a child compiles; the parent compiles none of its kernels, and its folder is gone.
    assert _run(tmp_path) == ["True", "True", "impedance_torque", "1"]
    # Warm: no child, nothing compiled, nothing waited for.
    assert _run(tmp_path) == ["False", "True", "none", "1"]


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
