"""The exceptions a user sees: bad input files, undeployable layouts, faults during a run."""

from __future__ import annotations

from pathlib import Path


class InputError(Exception):
    """A bad input file: printed as ``file:line: field: message`` (CLI exit status 2)."""

    def __init__(self, file: str | Path, line: int | None, field: str, message: str) -> None:
        self.file = str(file)
        self.line = line
        self.field = field
        self.message = message
        super().__init__(str(self))

    def __str__(self) -> str:
        where = f"{self.file}:{self.line}" if self.line is not None else self.file
        return f"{where}: {self.field}: {self.message}"

    def __reduce__(self):
        """Pickle by the four fields (a campaign's worker process raises it to its parent)."""
        return (InputError, (self.file, self.line, self.field, self.message))


class PlanningError(Exception):
    """A well-formed input that cannot be carried out (CLI exit status 3)."""


class ExecutionError(Exception):
    """A fault while running a simulation or an external tool."""
