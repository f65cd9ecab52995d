"""Bounds on what an input file may ask for, so a run never starts work it cannot finish.

Each limit has a default here; ``ACTION_TEMPLATES_LIMITS`` overrides them for users who mean
it, as comma-separated ``NAME=VALUE`` pairs, e.g.
``ACTION_TEMPLATES_LIMITS=cells=50e6,receivers=5000``. A file over a limit is refused before
any work, with the estimate and the limit.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, fields, replace

from .errors import InputError

ENVIRONMENT_VARIABLE = "ACTION_TEMPLATES_LIMITS"


@dataclass(frozen=True)
class Limits:
    """The limits (counts, or bytes and characters where named so)."""

    file_bytes: int = 8 * 2**20  # an input file's size
    yaml_nodes: int = 200_000  # YAML nodes after expanding aliases
    yaml_depth: int = 64  # nesting of YAML collections
    string_chars: int = 10_000  # one YAML string
    cells: int = 1_000_000  # terrain grid points (the height grid or the route's 1 m grid)
    feature_cells: int = 1_000_000_000  # grid points × (rocks + craters): each is drawn on all
    rocks: int = 10_000
    craters: int = 1_000
    receivers: int = 2_000
    shots: int = 2_000  # a self-survey's shots
    sim_seconds: int = 600  # simulated time one process-model parameter asks for, s
    trials: int = 1_000_000  # a campaign's trials, over its controllers and depths
    workers: int = 256  # a campaign's local worker processes

    def check(self, name: str, estimate: float, file: str, line: int | None, field: str) -> None:
        """Raise :class:`InputError` if ``estimate`` exceeds limit ``name``."""
        limit = getattr(self, name)
        if estimate > limit:
            raise InputError(
                file,
                line,
                field,
                f"asks for {estimate:.3g} {name.replace('_', ' ')}, more than the limit "
                f"{limit:g} (raise it with {ENVIRONMENT_VARIABLE}={name}=N)",
            )


def limits() -> Limits:
    """Return the limits, with those ``ACTION_TEMPLATES_LIMITS`` sets."""
    text = os.environ.get(ENVIRONMENT_VARIABLE, "").strip()
    if not text:
        return Limits()
    known = {f.name for f in fields(Limits)}
    chosen: dict[str, int] = {}
    for item in text.split(","):
        name, _, value = item.partition("=")
        name = name.strip()
        if name not in known:
            raise InputError(
                ENVIRONMENT_VARIABLE, None, name or item, f"unknown limit ({', '.join(known)})"
            )
        try:
            number = float(value)
        except ValueError:
            number = -1.0
        if not 0 < number < 1e18:
            raise InputError(
                ENVIRONMENT_VARIABLE, None, name, f"{value.strip()[:40]!r} is not a positive number"
            )
        chosen[name] = int(number)
    return replace(Limits(), **chosen)
