"""Postconditions: comparisons of a sensed measurement with a value, checked after a step.

Written as ``measurement OP value`` (``tilt_deg <= tilt_limit_deg``) with OP one of
``<= >= < > ==``; the value is a number or the name of a process-model parameter or an
object-class property, resolved when the template is loaded. A run's settings may give a
named value anew (a layout's tilt tolerance sets ``tilt_limit_deg``): the check then uses
the run's value.
"""

from __future__ import annotations

import operator
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass

_FORM = re.compile(r"^\s*([a-z_][a-z0-9_]*)\s*(<=|>=|==|<|>)\s*([^\s]+)\s*$")
_OPERATORS: dict[str, Callable[[float, float], bool]] = {
    "<=": operator.le,
    ">=": operator.ge,
    "==": operator.eq,
    "<": operator.lt,
    ">": operator.gt,
}


@dataclass(frozen=True)
class Postcondition:
    """One check: ``measurement`` compared by ``op`` with ``limit`` (named ``limit_name``
    when it was written as a name)."""

    measurement: str
    op: str
    limit: float
    text: str
    limit_name: str | None = None

    def limit_in(self, settings: Mapping[str, object]) -> float:
        """Return the limit under a run's settings."""
        if self.limit_name is not None and self.limit_name in settings:
            return float(settings[self.limit_name])  # type: ignore[arg-type]
        return self.limit

    def holds(
        self, measurements: Mapping[str, float], settings: Mapping[str, object] | None = None
    ) -> bool:
        """Return whether the check passes for the measured values (under ``settings``)."""
        limit = self.limit_in(settings or {})
        return _OPERATORS[self.op](float(measurements[self.measurement]), limit)


def parse_postcondition(text: str, names: Mapping[str, object]) -> Postcondition:
    """Parse ``text``; names on the right-hand side are looked up in ``names``.

    Raise ``ValueError`` with a reason for a malformed check or an unknown name.
    """
    match = _FORM.match(text) if isinstance(text, str) else None
    if match is None:
        raise ValueError(f"expected 'measurement <= value' (or >=, <, >, ==), got {text!r}")
    measurement, op, right = match.groups()
    name = None
    try:
        limit = float(right)
    except ValueError:
        name = right
        if right not in names:
            known = ", ".join(sorted(names)) or "none"
            raise ValueError(
                f"unknown name {right!r} (parameters and properties: {known})"
            ) from None
        value = names[right]
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ValueError(f"{right!r} is {value!r}, not a number") from None
        limit = float(value)
    return Postcondition(measurement, op, limit, text.strip(), name)
