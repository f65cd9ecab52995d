"""Write the PDDL domain and problem that the templates and a layout amount to.

The domain holds the vocabulary's types and predicates and one action per template; the
problem holds the plan's objects, initial state and goal. Two things the planner settles
outside the templates are written in, so that an external planner solves the same problem:

- the route: a template that moves the rover's base (one that deletes ``at_base(r, a)`` and
  adds ``at_base(r, b)``, i.e. ``drive_to``) may drive only along a ``road`` and costs its
  ``drive_cost``, the traversability graph's path length between the two places in cm
  (integers: Fast Downward takes integer action costs); the other templates cost nothing,
  so the plan's total cost is its route length (or, with ``costs=False``, every action costs
  one). The roads join every pair of places that a drivable path joins, and the planner
  chooses the order of the stops;
- the rack's capacity: a count object ``load0`` … ``load<capacity>`` says how many geophones
  the rack holds; a template that adds ``in_rack`` raises it by one, one that deletes it
  lowers it.

A receiver's goal names no geophone, because which geophone goes where follows from the
order of the stops: a bookkeeping action ``note_station(g, s)`` (no cost) turns
``deployed(g, s)`` into ``station_met(s)``, and the goal asks that of every site. (An
``exists`` goal says the same, but Fast Downward's translator joins a conjunction of them
into one rule over all their variables and does not finish at 30 receivers.) Geometry stays
out otherwise: PDDL sees only the symbolic headers.

Names follow what unified-planning's ``PDDLReader`` accepts by default (one name, one
element): a vocabulary type ``T`` is written ``T-type`` (the objects ``rover`` and
``lander`` have the types ``rover`` and ``lander``; a hyphen occurs in no name the
vocabulary, the templates or the planner give), a root type is declared under PDDL's
``object``, and the problem is named after the layout with every character PDDL does not
allow in a name replaced by ``-``.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping

from ..errors import InputError, PlanningError
from ..model.actions import TemplateHeader
from ..model.logic import Fact, Literal, Vocabulary
from .planner import ROVER, NetworkPlan, place_object, site_object
from .route import tree_path

#: The predicate that says where the rover's base stands: at_base(rover, location).
AT_BASE = "at_base"
#: The predicate of a geophone in the rack: in_rack(geophone, rover).
IN_RACK = "in_rack"
#: The vocabulary's station goal: deployed(geophone, site).
DEPLOYED = "deployed"
#: The bookkeeping action that notes a site's station met, whichever geophone it holds.
NOTE_STATION = "note_station"
#: The type of the rack's count objects.
LOAD_TYPE = "rack-load-type"
#: PDDL's root type.
PDDL_OBJECT = "object"
#: The predicates, function and action the export adds to the vocabulary's.
EXPORT_NAMES = frozenset({"road", "rack_holds", "one_more", "station_met", "drive_cost"})

Roads = Mapping[tuple[str, str], float]  # (from place, to place) -> path length, m


def pddl_type(name: str) -> str:
    """Return the PDDL name of the vocabulary type ``name`` (PDDL's ``object`` kept)."""
    return name if name == PDDL_OBJECT else f"{name}-type"


def _atom(literal: Literal) -> str:
    text = "(" + " ".join([literal.predicate, *(f"?{a}" for a in literal.args)]) + ")"
    return text if literal.positive else f"(not {text})"


def _conjunction(parts: Iterable[str]) -> str:
    parts = list(parts)
    return "(and " + " ".join(parts) + ")" if parts else "(and)"


def _drive(header: TemplateHeader) -> tuple[str, str] | None:
    """Return the (from, to) variables of a template that moves the base, else None."""
    to = [lit.args[1] for lit in header.add if lit.predicate == AT_BASE]
    start = [lit.args[1] for lit in header.delete if lit.predicate == AT_BASE]
    return (start[0], to[0]) if to and start and start[0] != to[0] else None


def _rack_change(header: TemplateHeader) -> tuple[str, int] | None:
    """Return (rover variable, +1 or -1) for a template that fills or empties a rack slot
    (the rover's rack: the planner plans one rover)."""
    for literals, change in ((header.add, 1), (header.delete, -1)):
        for literal in literals:
            if literal.predicate == IN_RACK:
                return literal.args[1], change
    return None


def cost_cm(length_m: float) -> int:
    """Return a drive's PDDL cost, cm, from its length, m."""
    return round(100.0 * length_m)


def domain_pddl(
    name: str, vocabulary: Vocabulary, headers: Iterable[TemplateHeader], costs: bool = True
) -> str:
    """Return the PDDL domain of the vocabulary and the templates, with roads, the rack's
    count and ``note_station``; without ``costs`` no ``:action-costs`` (every action costs
    one)."""
    headers = list(headers)
    names = [*EXPORT_NAMES, NOTE_STATION, *vocabulary.predicates, *(h.name for h in headers)]
    clash = sorted({n for n in names if names.count(n) > 1})
    if clash:
        raise PlanningError(
            f"cannot export PDDL: {', '.join(clash)} names two things (a predicate, a "
            "template or one the export adds: road, rack_holds, one_more, station_met, "
            "drive_cost, note_station)"
        )
    type_lines = " ".join(
        f"{pddl_type(t)} - {pddl_type(p or PDDL_OBJECT)}"
        for t, p in vocabulary.types.parents.items()
        if t != PDDL_OBJECT
    )
    location = pddl_type(vocabulary.predicates[AT_BASE].types[1])
    rover = pddl_type(vocabulary.predicates[IN_RACK].types[1])
    geophone, site = (pddl_type(t) for t in vocabulary.predicates[DEPLOYED].types)
    predicates = " ".join(
        "(" + " ".join([p.name, *(f"?a{i} - {pddl_type(t)}" for i, t in enumerate(p.types))]) + ")"
        for p in vocabulary.predicates.values()
    )
    predicates += (
        f" (road ?a - {location} ?b - {location}) (rack_holds ?r - {rover} ?n - {LOAD_TYPE})"
        f" (one_more ?n - {LOAD_TYPE} ?m - {LOAD_TYPE}) (station_met ?s - {site})"
    )
    requirements = ":strips :typing :negative-preconditions"
    functions = ""
    if costs:
        requirements += " :action-costs"
        functions = (
            f"  (:functions (total-cost) - number (drive_cost ?a - {location} "
            f"?b - {location}) - number)\n"
        )
    actions = []
    for header in headers:
        parameters = [f"?{p.name} - {pddl_type(p.type)}" for p in header.parameters]
        preconditions = [_atom(lit) for lit in header.preconditions]
        effects = [_atom(lit) for lit in header.add]
        effects += [f"(not {_atom(lit)})" for lit in header.delete]
        drive, rack = _drive(header), _rack_change(header)
        if drive is not None:
            preconditions.append(f"(road ?{drive[0]} ?{drive[1]})")
            if costs:
                effects.append(f"(increase (total-cost) (drive_cost ?{drive[0]} ?{drive[1]}))")
        if rack is not None:
            holder, change = rack
            parameters.append(f"?n_before - {LOAD_TYPE} ?n_after - {LOAD_TYPE}")
            preconditions.append(f"(rack_holds ?{holder} ?n_before)")
            low, high = ("?n_before", "?n_after") if change > 0 else ("?n_after", "?n_before")
            preconditions.append(f"(one_more {low} {high})")
            effects += [
                f"(not (rack_holds ?{holder} ?n_before))",
                f"(rack_holds ?{holder} ?n_after)",
            ]
        actions.append(
            f"  (:action {header.name}\n"
            f"    :parameters ({' '.join(parameters)})\n"
            f"    :precondition {_conjunction(preconditions)}\n"
            f"    :effect {_conjunction(effects)})"
        )
    actions.append(
        f"  (:action {NOTE_STATION}\n    :parameters (?g - {geophone} ?s - {site})\n"
        f"    :precondition ({DEPLOYED} ?g ?s)\n    :effect (station_met ?s))"
    )
    return (
        f"(define (domain {name})\n"
        f"  (:requirements {requirements})\n"
        f"  (:types {type_lines} {LOAD_TYPE} - {PDDL_OBJECT})\n"
        f"  (:predicates {predicates})\n" + functions + "\n".join(actions) + ")\n"
    )


def _fact(fact: Fact) -> str:
    return "(" + " ".join([fact.predicate, *fact.args]) + ")"


def _rack_load(plan: NetworkPlan) -> int:
    """Return how many geophones the rover's rack holds in the initial state."""
    return sum(f.predicate == IN_RACK and f.args[1] == ROVER for f in plan.initial)


def drive_lengths(plan: NetworkPlan) -> dict[tuple[str, str], float]:
    """Return the length, m, of the drivable path between every ordered pair of places, as
    the tour measures its legs (one search per place on the plan's traversability graph)."""
    graph = plan.graph
    places = list(plan.sites.places.items())
    nodes = [graph.node(xy) for _, xy in places]
    lengths = {}
    for start, source in zip(places, nodes, strict=True):
        costs, predecessors = graph.search(source)
        for end, target in zip(places, nodes, strict=True):
            if end[0] == start[0] or not math.isfinite(costs[target]):
                continue
            cells = tree_path(predecessors, target)
            lengths[start[0], end[0]] = graph.leg(start, end, cells).length_m
    return lengths


def tour_roads(plan: NetworkPlan) -> dict[tuple[str, str], float]:
    """Return only the legs of the plan's tour as roads (their lengths, m)."""
    return {(place_object(leg.start), place_object(leg.end)): leg.length_m for leg in plan.legs}


def _station_deployed(plan: NetworkPlan) -> set[Fact]:
    """Return the goal facts that ``station_met`` stands for: each receiver's geophone
    deployed at its site (raise ValueError for a station goal naming its geophone
    otherwise)."""
    facts = set()
    for receiver, goal in plan.station_goals.items():
        geophone = plan.assignment[receiver]
        named = {f for f in goal if geophone in f.args}
        if named != {Fact(DEPLOYED, (geophone, site_object(receiver)))}:
            raise ValueError(f"station {receiver}: a goal on its geophone other than {DEPLOYED}")
        facts |= named
    return facts


def _check_receiver_names(plan: NetworkPlan) -> None:
    """Raise :class:`InputError` at the layout's first receiver whose name differs from an
    earlier one's only in case: its site object could not be named in PDDL."""
    layout = plan.layout
    seen: dict[str, str] = {}
    for i, receiver in enumerate(layout.receivers):
        key = receiver.name.lower()
        if key in seen:
            raise InputError(
                layout.path,
                layout.lines.get(receiver.name),
                f"receivers[{i}].name",
                f"{receiver.name!r} differs from {seen[key]!r} only in case, which PDDL "
                "names ignore (rename a receiver)",
            )
        seen[key] = receiver.name


def problem_pddl(domain: str, plan: NetworkPlan, roads: Roads, costs: bool = True) -> str:
    """Return the PDDL problem of a planned network whose rover may drive along ``roads``;
    with ``costs`` each drive costs its length (cm) and the metric is the total."""
    names = [name.lower() for name in plan.objects]  # PDDL names ignore case
    twins = sorted({n for n in names if names.count(n) > 1})
    if twins:
        _check_receiver_names(plan)
        raise PlanningError(
            f"cannot export PDDL: the objects {', '.join(twins)} differ only in case "
            "(rename a receiver)"
        )
    capacity = plan.layout.rack_capacity
    loads = " ".join(f"load{i}" for i in range(capacity + 1))
    objects = " ".join(f"{name} - {pddl_type(kind)}" for name, kind in plan.objects.items())
    init = [_fact(f) for f in sorted(plan.initial)]
    init.append(f"(rack_holds {ROVER} load{_rack_load(plan)})")
    init += [f"(one_more load{i} load{i + 1})" for i in range(capacity)]
    init += [f"(road {a} {b})" for a, b in roads]
    if costs:
        init.append("(= (total-cost) 0)")
        # Every pair has a cost (unified-planning wants all defined); off the roads it is unused.
        places = sorted(plan.sites.places)
        init += [
            f"(= (drive_cost {a} {b}) {cost_cm(roads.get((a, b), 0.0))})"
            for a in places
            for b in places
        ]
    goal = [f"(station_met {site_object(r)})" for r in sorted(plan.station_goals)]
    goal += [_fact(f) for f in sorted(plan.goal - _station_deployed(plan))]
    metric = "\n  (:metric minimize (total-cost))" if costs else ""
    problem = re.sub(r"[^A-Za-z0-9_-]", "-", plan.layout.name)
    problem = problem if problem[:1].isalpha() else f"network-{problem}"
    return (
        f"(define (problem {problem})\n  (:domain {domain})\n"
        f"  (:objects {objects} {loads} - {LOAD_TYPE})\n"
        f"  (:init {' '.join(init)})\n  (:goal {_conjunction(goal)}){metric})\n"
    )


def pddl_steps(plan: NetworkPlan) -> list[tuple[str, tuple[str, ...]]]:
    """Return the plan's steps as actions of the exported domain: (name, arguments), the
    rack's count objects added to the steps that fill or empty it, and each station
    noted at the end."""
    load = _rack_load(plan)
    steps = []
    for step in plan.steps:
        arguments = tuple(name for _, name in step.action.binding)
        rack = _rack_change(step.action.header)
        if rack is not None:
            arguments += (f"load{load}", f"load{load + rack[1]}")
            load += rack[1]
        steps.append((step.template, arguments))
    for receiver in sorted(plan.station_goals):
        steps.append((NOTE_STATION, (plan.assignment[receiver], site_object(receiver))))
    return steps


def pddl_files(
    plan: NetworkPlan, vocabulary: Vocabulary, headers: Iterable[TemplateHeader]
) -> dict[str, str]:
    """Return ``domain.pddl`` and ``problem.pddl`` by file name, every drivable pair of places
    a road (the caller writes them)."""
    return {
        "domain.pddl": domain_pddl("geophone-deployment", vocabulary, headers),
        "problem.pddl": problem_pddl("geophone-deployment", plan, drive_lengths(plan)),
    }
