"""The symbolic problem of deploying a network, as the vocabulary states it.

A vocabulary's ``deployment`` section gives, as literals over the variables ``r`` (the
rover), ``l`` (the lander), ``s`` (a receiver's site) and ``g`` (a geophone):

* ``initial`` — what holds of the rover and the lander at the start;
* ``site`` — what holds of every site at the start;
* ``in_rack`` — what holds of a geophone loaded into the rack at the start;
* ``stored`` — what holds of a geophone waiting at the lander;
* ``station_goal`` — what deploying geophone ``g`` at site ``s`` means;
* ``refill_goal`` — what a visit to the lander leaves for each geophone ``g`` it loads.

The planner builds the network's initial state and every leg's sub-goal from these, so no
predicate of the domain is named in Python.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ..model.logic import Fact, Literal, LogicError, Vocabulary, parse_literal
from ..yamlio import Document

VARIABLES = {"r": "rover", "l": "lander", "s": "site", "g": "geophone"}
PARTS = ("initial", "site", "in_rack", "stored", "station_goal", "refill_goal")


@dataclass(frozen=True)
class DeploymentProblem:
    """The literals of each part (see the module's text)."""

    initial: tuple[Literal, ...] = ()
    site: tuple[Literal, ...] = ()
    in_rack: tuple[Literal, ...] = ()
    stored: tuple[Literal, ...] = ()
    station_goal: tuple[Literal, ...] = ()
    refill_goal: tuple[Literal, ...] = ()

    def facts(self, part: str, **objects: str) -> set[Fact]:
        """Return the facts of one part with its variables bound to object names."""
        return {literal.ground(objects) for literal in getattr(self, part)}


def deployment_problem(docs: Sequence[Document], vocabulary: Vocabulary) -> DeploymentProblem:
    """Return the problem the vocabularies' ``deployment`` sections state (later ones win)."""
    parts: dict[str, tuple[Literal, ...]] = {}
    for doc in docs:
        section = doc.data.get("deployment", {})
        for part, texts in section.items():
            literals = []
            for i, text in enumerate(texts):
                try:
                    literal = parse_literal(text)
                    if not literal.positive:
                        raise LogicError(f"{text!r}: a fact of the problem cannot be negated")
                    vocabulary.check_literal(literal, VARIABLES)
                except LogicError as exc:
                    raise doc.error(("deployment", part, i), str(exc)) from None
                literals.append(literal)
            parts[part] = tuple(literals)
    return DeploymentProblem(**parts)
