"""The long fuzz run: mutated layouts, templates and soil files through the CLI in-process.

    python benchmarks/fuzz.py [--layouts 10000] [--templates 2000] [--soils 2000] [--seed 0]

Every input is one seeded mutation (``tests/fuzzing.py``: the kinds, stratified round-robin)
of a shipped file, run through ``plan``, ``templates validate`` or ``soil predict`` as
``action_templates.cli.main`` in this process. Prints per family and mutation kind: inputs
tried, answered cleanly (exit 0, 2 or 3; for 2 one line naming the file), tracebacks (exit
4), other unclean answers and inputs that took longer than ``--timeout`` seconds; then the
distinct exceptions of the tracebacks. Exit status 1 if any input was not answered cleanly.
"""

from __future__ import annotations

import argparse
import random
import signal
import sys
import tempfile
import time
from collections import Counter, defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from fuzzing import FAMILIES, Workspace, answer, command, kinds_for, mutate


class TimedOut(Exception):
    """An input took longer than the run's timeout."""


def _alarm(signum: int, frame: object) -> None:
    raise TimedOut


def run_family(
    family: str, count: int, workspace: Workspace, seed: int, timeout_s: float
) -> tuple[dict[str, Counter], Counter]:
    """Run ``count`` mutated files of ``family``; return counts per kind and the exceptions."""
    rng = random.Random(f"{seed}-{family}")
    kinds = kinds_for(family)
    counts: dict[str, Counter] = defaultdict(Counter)
    exceptions: Counter = Counter()
    for i in range(count):
        kind = kinds[i % len(kinds)]
        source = rng.choice(FAMILIES[family])
        path = workspace.write(family, source, mutate(source, kind, rng, family))
        signal.setitimer(signal.ITIMER_REAL, timeout_s)
        try:
            result = answer(command(family, path), path)
        except TimedOut:
            counts[kind]["tried"] += 1
            counts[kind]["timeout"] += 1
            continue
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            workspace.restore(family, source)
        counts[kind]["tried"] += 1
        if result.clean:
            counts[kind]["clean"] += 1
        elif result.traceback:
            counts[kind]["traceback"] += 1
            lines = result.stderr.strip().splitlines()
            last = next((x for x in reversed(lines) if "Error" in x or "Exception" in x), None)
            last = last or " | ".join(lines[-3:])
            exceptions[(family, kind, last[:160])] += 1
        else:
            counts[kind]["unclean"] += 1
            exceptions[(family, kind, f"exit {result.status}: {result.stderr[:160]!r}")] += 1
    return counts, exceptions


def main() -> int:
    """Run the families and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--layouts", type=int, default=10_000)
    parser.add_argument("--templates", type=int, default=2_000)
    parser.add_argument("--soils", type=int, default=2_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--timeout", type=float, default=30.0, metavar="S")
    args = parser.parse_args()
    signal.signal(signal.SIGALRM, _alarm)
    bad = 0
    with tempfile.TemporaryDirectory() as scratch:
        workspace = Workspace(Path(scratch))
        for family, count in (
            ("layout", args.layouts),
            ("template", args.templates),
            ("soil", args.soils),
        ):
            began = time.perf_counter()
            counts, exceptions = run_family(family, count, workspace, args.seed, args.timeout)
            took = time.perf_counter() - began
            total = sum(counts.values(), Counter())
            print(f"\n{family}: {total['tried']} inputs in {took:.0f} s")
            print(
                f"  {'kind':<20}{'tried':>7}{'clean':>7}{'tracebacks':>11}{'other':>7}{'slow':>6}"
            )
            for kind, c in [*counts.items(), ("total", total)]:
                print(
                    f"  {kind:<20}{c['tried']:>7}{c['clean']:>7}{c['traceback']:>11}"
                    f"{c['unclean']:>7}{c['timeout']:>6}"
                )
            for (_, kind, text), n in exceptions.most_common():
                print(f"    {n:5d} × {kind}: {text}")
            bad += total["tried"] - total["clean"]
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
