"""``action_templates.__main__.run`` ends the process with the command's status after what the
ordinary exit does that matters (the ``atexit`` handlers, the flush of stdout), skipping the
interpreter's teardown, and exits the ordinary way while another thread still runs."""

from __future__ import annotations

import subprocess
import sys

START = (
    "import atexit, sys, threading, time\n"
    "atexit.register(lambda: print('atexit ran', flush=True))\n"
    "sys.argv = ['action-templates', 'plan', 'no_such_layout.yaml']\n"
    "{before}"
    "from action_templates.__main__ import run\n"
    "print('buffered, not flushed')\n"
    "run()\n"
    "print('after run')\n"
)


def _started(before: str = "") -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", START.format(before=before)], capture_output=True, text=True
    )


def test_run_ends_the_process_with_the_commands_status_after_the_atexit_handlers():
    done = _started()
    assert done.returncode == 2  # the missing layout: bad input
    assert "no such file" in done.stderr
    assert done.stdout.splitlines() == ["buffered, not flushed", "atexit ran"]


def test_run_waits_for_a_thread_that_still_runs_as_the_ordinary_exit_does():
    thread = (
        "def late():\n"
        "    time.sleep(2.0)  # still running when the command is done\n"
        "    print('thread done', flush=True)\n"
        "threading.Thread(target=late).start()\n"
    )
    done = _started(thread)
    assert done.returncode == 2
    assert done.stdout.splitlines() == ["buffered, not flushed", "thread done", "atexit ran"]


def test_a_profiled_command_exits_the_ordinary_way_so_the_profile_is_written(tmp_path):
    profile = tmp_path / "plan.prof"
    command = [sys.executable, "-m", "cProfile", "-o", str(profile), "-m", "action_templates"]
    done = subprocess.run([*command, "plan", "no_such_layout.yaml"], capture_output=True)
    assert b"no such file" in done.stderr  # cProfile itself ends with 0 after a SystemExit
    assert profile.stat().st_size > 0
