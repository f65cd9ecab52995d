"""Allow ``python -m action_templates``.

``python -m`` puts the working folder first on ``sys.path``, so a ``rasterio.py`` or a
``*.dist-info`` entry point there would be imported as if installed. It is removed before
anything else is imported, as ``python -P`` does (Python docs, "Command line and
environment": ``-P``). :func:`main` is the command's entry point (the process starts it
through :func:`run`, as the ``action-templates`` console script does): it alone lets the
command handle SIGINT and SIGTERM
(:func:`~action_templates.execution.interrupts.handle_signals`), and a Ctrl-C that reaches
it (while the project is still being imported, or outside a run) ends with one line and
status 130; :func:`action_templates.cli.main` called in-process lets Ctrl-C through.

:func:`run` then ends the process with what the interpreter's own exit does that matters —
the ``atexit`` handlers (rerun's shutdown, logging's, coverage's, ``weakref.finalize``'s)
and the flush of stdout and stderr — and ``os._exit``, skipping the teardown of every
module and object: that cost a warm ``deploy-network`` about 0.6 s of CPU and a ``plan``
0.3–0.5 s (loaded machine). It exits the ordinary way when another non-daemon thread still
runs, stdout or stderr cannot be flushed (a reader gone, a stream closed), or a profiler or
tracer is watching (``python -m cProfile``, whose results are written after the command).
"""

import atexit
import os
import sys
import threading

_first = sys.path[0] if sys.path and not sys.flags.safe_path else None
if _first is not None and os.path.realpath(_first or os.curdir) == os.path.realpath(os.curdir):
    del sys.path[0]


def main() -> int:
    """Import the command line and run it with its signal handlers; a Ctrl-C not handled by a
    run is one line, 130."""
    try:
        from .cli import main as cli_main
        from .execution.interrupts import handle_signals

        handle_signals()
        return cli_main()
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


def run() -> None:
    """Run :func:`main` as the process and end it with its status (module doc)."""
    status = main()
    others = [t for t in threading.enumerate() if t is not threading.main_thread()]
    # A profiler or tracer (``python -m cProfile -m action_templates``, coverage) writes
    # its results after this returns: the ordinary exit then.
    observed = sys.getprofile() is not None or sys.gettrace() is not None
    if not observed and not any(t.is_alive() and not t.daemon for t in others):
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        except (OSError, ValueError):  # a reader gone, a stream closed: the ordinary exit
            sys.exit(status)
        atexit._run_exitfuncs()  # what the ordinary exit runs (and then forgets: once only)
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(status)
    sys.exit(status)


if __name__ == "__main__":
    run()
