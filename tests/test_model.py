"""The symbolic core: literals, grounding, applying actions, breadth-first search."""

from __future__ import annotations

import pytest

from action_templates.model.actions import Parameter, TemplateHeader, ground
from action_templates.model.logic import (
    Fact,
    LogicError,
    Predicate,
    TypeHierarchy,
    Vocabulary,
    parse_fact,
    parse_literal,
)
from action_templates.model.search import NoPlan, cheapest_plan

TYPES = TypeHierarchy({"object": None, "location": "object", "site": "location", "robot": "object"})
VOCAB = Vocabulary(TYPES, {"at": Predicate("at", ("robot", "location"))})


def test_literals_parse_and_check():
    literal = parse_literal("not at(r, s)")
    assert (literal.predicate, literal.args, literal.positive) == ("at", ("r", "s"), False)
    VOCAB.check_literal(literal, {"r": "robot", "s": "site"})  # a site is a location
    with pytest.raises(LogicError, match="takes 2 arguments"):
        VOCAB.check_literal(parse_literal("at(r)"), {"r": "robot"})
    with pytest.raises(LogicError, match="unknown predicate"):
        VOCAB.check_literal(parse_literal("near(r, s)"), {"r": "robot", "s": "site"})
    with pytest.raises(LogicError, match="wants a location"):
        VOCAB.check_literal(parse_literal("at(r, q)"), {"r": "robot", "q": "robot"})
    with pytest.raises(LogicError, match="not a parameter"):
        VOCAB.check_literal(parse_literal("at(r, x)"), {"r": "robot"})
    with pytest.raises(LogicError):
        parse_literal("at r s")
    with pytest.raises(LogicError):
        parse_fact("not at(a, b)")


MOVE = TemplateHeader(
    "move",
    "robot",
    (Parameter("r", "robot"), Parameter("a", "location"), Parameter("b", "location")),
    (parse_literal("at(r, a)"),),
    (parse_literal("at(r, b)"),),
    (parse_literal("at(r, a)"),),
)


def test_grounding_binds_distinct_objects_of_fitting_types():
    objects = {"rob": "robot", "home": "location", "s1": "site", "s2": "site"}
    actions = list(ground(MOVE, objects, TYPES))
    assert len(actions) == 3 * 2  # ordered pairs of distinct locations
    move = next(a for a in actions if a.name == "move(rob, home, s1)")
    state = frozenset({Fact("at", ("rob", "home"))})
    assert move.applicable(state)
    assert move.apply(state) == {Fact("at", ("rob", "s1"))}


def test_the_search_finds_the_shortest_plan_or_says_why_not():
    objects = {"rob": "robot", "home": "location", "s1": "site", "s2": "site"}
    actions = list(ground(MOVE, objects, TYPES))
    start = frozenset({parse_fact("at(rob, home)")})
    plan = cheapest_plan(start, {parse_fact("at(rob, s2)")}, actions)
    assert [a.name for a in plan] == ["move(rob, home, s2)"]
    assert cheapest_plan(start, start, actions) == []
    with pytest.raises(NoPlan, match="at\\(home, rob\\)"):
        cheapest_plan(start, {Fact("at", ("home", "rob"))}, actions)


def test_the_symbolic_core_imports_neither_numpy_nor_pybullet():
    import subprocess
    import sys

    code = (
        "import sys; import action_templates.model.logic, action_templates.model.actions, "
        "action_templates.model.search; "
        "print(sorted(m for m in ('numpy', 'pybullet', 'scipy') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
