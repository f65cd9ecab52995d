"""Template headers (symbolic), their grounding over a world's objects, and applying them."""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from .logic import Fact, Literal, State, TypeHierarchy


@dataclass(frozen=True)
class Parameter:
    """A typed template parameter."""

    name: str
    type: str


@dataclass(frozen=True)
class TemplateHeader:
    """The symbolic part of an Action Template: what it needs and what it changes.

    ``failure_add`` and ``failure_delete`` are the effects when a postcondition fails;
    ``cost`` (dimensionless, > 0) is what one use of the template weighs in a cheapest plan.
    """

    name: str
    object_class: str
    parameters: tuple[Parameter, ...]
    preconditions: tuple[Literal, ...]
    add: tuple[Literal, ...]
    delete: tuple[Literal, ...]
    failure_add: tuple[Literal, ...] = ()
    failure_delete: tuple[Literal, ...] = ()
    cost: float = 1.0

    @property
    def variable_types(self) -> dict[str, str]:
        """Return the type of each parameter by name."""
        return {p.name: p.type for p in self.parameters}


@dataclass(frozen=True)
class GroundedAction:
    """A template with every parameter bound to an object: a STRIPS operator."""

    header: TemplateHeader
    binding: tuple[tuple[str, str], ...]
    positive: frozenset[Fact]
    negative: frozenset[Fact]
    add: frozenset[Fact]
    delete: frozenset[Fact]
    meta: Mapping[str, Any] = field(default_factory=dict, compare=False)

    @property
    def name(self) -> str:
        """Return e.g. ``insert(g1, s1, rover)``."""
        return f"{self.header.name}({', '.join(obj for _, obj in self.binding)})"

    @property
    def cost(self) -> float:
        """Return the template's cost (dimensionless)."""
        return self.header.cost

    @property
    def arguments(self) -> dict[str, str]:
        """Return the binding as a dict from parameter to object."""
        return dict(self.binding)

    def applicable(self, state: State) -> bool:
        """Return whether the preconditions hold in ``state``."""
        return self.positive <= state and not (self.negative & state)

    def apply(self, state: State) -> State:
        """Return the state after the action's effects."""
        return (state - self.delete) | self.add

    def apply_failure(self, state: State) -> State:
        """Return the state after a failed postcondition."""
        binding = self.arguments
        delete = {lit.ground(binding) for lit in self.header.failure_delete}
        add = {lit.ground(binding) for lit in self.header.failure_add}
        return (state - delete) | add

    def __str__(self) -> str:
        return self.name


def ground(
    header: TemplateHeader, objects: Mapping[str, str], types: TypeHierarchy
) -> Iterator[GroundedAction]:
    """Yield every binding of ``header``'s parameters to distinct objects of fitting type.

    ``objects`` maps object names to their types.
    """
    candidates: list[Sequence[str]] = [
        sorted(name for name, kind in objects.items() if types.is_a(kind, p.type))
        for p in header.parameters
    ]
    for choice in itertools.product(*candidates):
        if len(set(choice)) < len(choice):
            continue
        binding = dict(zip((p.name for p in header.parameters), choice, strict=True))
        yield GroundedAction(
            header,
            tuple(binding.items()),
            frozenset(lit.ground(binding) for lit in header.preconditions if lit.positive),
            frozenset(lit.ground(binding) for lit in header.preconditions if not lit.positive),
            frozenset(lit.ground(binding) for lit in header.add),
            frozenset(lit.ground(binding) for lit in header.delete),
        )
