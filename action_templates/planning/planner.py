"""Plan a whole network: sites, a tour over the terrain, and the templates chained per leg.

1. Check the layout's own sense, generate its terrain, and place every receiver, moving an
   infeasible one within its distance tolerance (:mod:`..network.sites`).
2. Order the sites on the traversability graph, with lander visits to refill the rack
   (:mod:`.route`).
3. Chain the templates leg by leg (:class:`.steps.StepPlanner`): each leg's sub-goal is the
   set of goal facts that name its objects — the vocabulary's ``station_goal`` for the leg's
   geophone and site, the layout's ``station_goals`` for its site, the layout's network
   ``goals`` on the last leg that names all their objects, or the vocabulary's
   ``refill_goal`` at the lander — reached by the cheapest sequence of the templates the
   world's objects own whose every step its process model finds feasible from where the
   previous steps leave the rover. Grounding ``drive_to`` over all pairs of places would be
   quadratic in the sites; one leg at a time, among its own places, the plan grows linearly.
"""

from __future__ import annotations

import gc
import itertools
import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import PlanningError
from ..limits import limits
from ..model.actions import GroundedAction, ground
from ..model.logic import Fact, LogicError, State, parse_fact, parse_literal
from ..model.search import cheapest_plan
from ..network.layout import XY, Layout
from ..network.sites import (
    PlacedReceiver,
    check_layout,
    distance_bound_95,
    distance_error,
    place_receiver,
    retry_sites,
)
from ..network.terrain import Terrain
from ..paths import PROJECT_ROOT
from ..process.base import BasePose, SiteMap
from ..robot.kinematics import Kinematics, RobotGeometry
from ..robot.localisation import Beacon
from ..soil.parameters import Soil
from ..soil.tabulated import TabulatedForce
from ..soil.truth import controller_law
from ..templates.registry import Registry, folders_declaring
from .route import Leg, TraversabilityGraph, can_stand
from .steps import PlannedStep, StepPlanner, base_after

if TYPE_CHECKING:  # the runtime needs PyBullet; planning must not
    from ..robot.runtime import Robot

ROVER = "rover"
LANDER = "lander"
#: The rover starts parked this far west of the lander, facing east, m.
PARK_OFFSET_M = 0.55


def site_object(receiver: str) -> str:
    """Return the site object's name for a receiver."""
    return f"site_{receiver}"


def geophone_object(index: int) -> str:
    """Return the name of the ``index``-th geophone (from 1)."""
    return f"g{index}"


def place_object(leg_end: str) -> str:
    """Return the object name of a tour stop (a receiver's site or the lander)."""
    return LANDER if leg_end == LANDER else site_object(leg_end)


def layout_beacon(layout: Layout) -> Beacon | None:
    """Return the lander's beacon a layout gives (m, its bearing noise in rad), or None:
    the same for the planner's robot and the run's."""
    spec = layout.beacon
    if spec is None:
        return None
    bearing = math.radians(spec.bearing_sigma_deg)
    return Beacon(layout.lander, spec.range_sigma_m, bearing, spec.max_range_m)


def layout_soil(layout: Layout, name: str) -> Soil:
    """Return the layout's soil called ``name`` (its ground's or a region's) under the
    layout's gravity: the same for the controller's law and the simulated truth."""
    soils = (layout.soil, *(region.soil for region in layout.soil_regions))
    return next(s for s in soils if s.name == name).with_gravity(layout.gravity_m_s2)


def ground_templates(registry: Registry, objects: Mapping[str, str]) -> list[GroundedAction]:
    """Ground every template owned by a class of ``objects`` (name -> type) for them."""
    types = registry.vocabulary.types
    owners = {c for c in registry.classes if any(types.is_a(k, c) for k in objects.values())}
    return [
        action
        for template in registry.templates_for(owners)
        for action in ground(template.header, objects, types)
    ]


def layout_settings(layout: Layout) -> dict[str, Any]:
    """Return the names a layout sets for every template: postconditions' limits and the
    parameters of the same name (the controller, where the layout names one)."""
    settings: dict[str, Any] = {
        "tilt_limit_deg": layout.tolerances.tilt_deg,
        "distance_tolerance_m": layout.tolerances.distance_m,
    }
    if layout.controller is not None:
        settings["controller"] = layout.controller
    return settings


@dataclass(frozen=True)
class NetworkPlan:
    """Where each geophone goes, the drive legs and the planned steps, in order."""

    layout: Layout
    terrain: Terrain
    #: The terrain's traversability graph the legs were searched on (reused for drive lengths).
    graph: TraversabilityGraph
    receivers: tuple[PlacedReceiver, ...]
    legs: tuple[Leg, ...]
    objects: dict[str, str]
    initial: State
    goal: frozenset[Fact]
    steps: tuple[PlannedStep, ...]
    assignment: dict[str, str]  # receiver -> geophone
    sites: SiteMap
    start_pose: BasePose
    settings: Mapping[str, Any] = field(default_factory=dict)
    #: What each receiver's station must reach (its leg's sub-goal), for replanning it.
    station_goals: Mapping[str, frozenset[Fact]] = field(default_factory=dict)

    def site_xy(self, place: str) -> XY:
        """Return the (x, y) of a place object (a site or the lander)."""
        return self.sites.places[place]

    def templates_used(self) -> list[str]:
        """Return the names of the templates the steps use, in first use order."""
        return list(dict.fromkeys(step.template for step in self.steps))


def layout_terrain(layout: Layout) -> Terrain:
    """Return the terrain ``layout`` describes, kept clear around its lander, sources and
    receivers (seeded by the layout): what a network is planned and run on."""
    keep = [layout.lander, *(s.position for s in layout.sources)]
    keep += [r.position for r in layout.receivers]
    return Terrain(layout.terrain, layout.seed, keep)


def leg_actions(
    registry: Registry, objects: dict[str, str], places: Sequence[str], geophones: Sequence[str]
) -> list[GroundedAction]:
    """Ground the templates for the objects one leg involves: the rover, the leg's places
    (its start, its end and the lander) and geophones."""
    involved = {ROVER, LANDER, *places, *geophones}
    return ground_templates(
        registry, {name: objects[name] for name in sorted(involved) if name in objects}
    )


#: The empty fact set the renamed actions share.
_NO_FACTS: frozenset[Fact] = frozenset()


@dataclass(frozen=True)
class _PatternPlan:
    """A pattern's plan kept for renaming: its actions, the distinct facts they name, and
    per action the places among those of the facts of its positive, negative, add and
    delete sets (in each set's order)."""

    actions: tuple[GroundedAction, ...]
    facts: tuple[Fact, ...]
    parts: tuple[tuple[tuple[int, ...], ...], ...]

    @classmethod
    def of(cls, actions: Sequence[GroundedAction]) -> _PatternPlan:
        """Return the plan of ``actions``."""
        index: dict[Fact, int] = {}
        parts = tuple(
            tuple(
                tuple(index.setdefault(f, len(index)) for f in facts)
                for facts in (a.positive, a.negative, a.add, a.delete)
            )
            for a in actions
        )
        return cls(tuple(actions), tuple(index), parts)

    def renamed(self, names: Mapping[str, str]) -> list[GroundedAction]:
        """Return the actions with their objects renamed by ``names`` (others kept); each
        renamed fact is one object, shared by the actions that name it."""
        name = names.get
        facts = [Fact(f.predicate, tuple([name(a, a) for a in f.args])) for f in self.facts]
        renamed = []
        for action, parts in zip(self.actions, self.parts, strict=True):
            positive, negative, add, delete = (
                frozenset([facts[i] for i in part]) if part else _NO_FACTS for part in parts
            )
            binding = tuple([(parameter, name(o, o)) for parameter, o in action.binding])
            renamed.append(
                GroundedAction(action.header, binding, positive, negative, add, delete, action.meta)
            )
        return renamed


class LegPatterns:
    """The symbolic search of legs that differ only in their objects' names, done once.

    A leg's objects besides the rover and the lander (its start, its end, its geophones, in
    that order) are renamed by their place in that order. Two legs share a pattern when
    their objects' types, their facts and sub-goals so renamed are equal and their grounded
    actions' names sort in the same order: :func:`~..model.search.cheapest_plan` looks at
    facts only by equality and at names only to order them (its ties), so it makes the
    same choices for both, and the plan of one, renamed, is the other's.
    """

    def __init__(self, registry: Registry, objects: Mapping[str, str]) -> None:
        self.registry = registry
        self.objects = objects
        #: Per types of a leg's objects: its actions in placeholders and their names' formats.
        self._actions: dict[tuple[str, ...], tuple[list[GroundedAction], list[str]]] = {}
        self._plans: dict[tuple[Any, ...], _PatternPlan] = {}

    def proposer(
        self, state: State, goal: frozenset[Fact], places: Sequence[str], geophones: Sequence[str]
    ) -> Callable[[frozenset[str]], list[GroundedAction]]:
        """Return ``propose(banned)`` for :meth:`.steps.StepPlanner.plan_proposed`: the
        cheapest plan from ``state`` to ``goal`` by the actions of a leg among ``places``
        with ``geophones`` that are not named in ``banned``."""
        roles = [o for o in dict.fromkeys((*places, *geophones)) if o not in (ROVER, LANDER)]
        to_role = {o: f"?{i}" for i, o in enumerate(roles)}
        to_object = {r: o for o, r in to_role.items()}
        types = tuple(self.objects[o] for o in roles)
        if types not in self._actions:
            fixed = {o: self.objects[o] for o in (ROVER, LANDER) if o in self.objects}
            kinds = fixed | {to_role[o]: kind for o, kind in zip(roles, types, strict=True)}
            placeholders = leg_actions(self.registry, kinds, list(to_object), [])
            fields = {r: f"{{{i}}}" for i, r in enumerate(to_object)}
            self._actions[types] = (placeholders, [_name_format(a, fields) for a in placeholders])
        actions, formats = self._actions[types]
        names = [f.format(*roles) for f in formats]
        by_name = dict(zip(names, actions, strict=True))
        order = tuple(sorted(range(len(names)), key=names.__getitem__))
        pattern = (types, _facts(state, to_role), _facts(goal, to_role), order)

        def propose(banned: frozenset[str]) -> list[GroundedAction]:
            key = (pattern, frozenset(by_name[n].name for n in banned))
            if key in self._plans:
                return self._plans[key].renamed(to_object)
            # The first leg of a pattern is searched in its own names: the search breaks
            # ties by the names' order, which the placeholders' names need not keep.
            real = leg_actions(self.registry, dict(self.objects), places, geophones)
            plan = cheapest_plan(
                state,
                goal,
                [a for a in real if a.name not in banned],
                max_work=limits().search_work,
            )
            self._plans[key] = _PatternPlan.of([by_name[a.name] for a in plan])
            return plan

        return propose


def _facts(facts: frozenset[Fact], names: Mapping[str, str]) -> frozenset[Fact]:
    """Return ``facts`` with their objects renamed by ``names`` (others kept)."""
    name = names.get
    return frozenset([Fact(f.predicate, tuple([name(a, a) for a in f.args])) for f in facts])


def _name_format(action: GroundedAction, fields: Mapping[str, str]) -> str:
    """Return the format string of the name ``action`` has with its objects named in
    ``fields`` put in (``{0}``, …; others kept), as :attr:`GroundedAction.name` spells it."""

    def literal(text: str) -> str:
        return text.replace("{", "{{").replace("}", "}}")

    objects = ", ".join(fields.get(o, literal(o)) for _, o in action.binding)
    return f"{literal(action.header.name)}({objects})"


def symbolic_problem(
    registry: Registry, receivers: Sequence[str], capacity: int
) -> tuple[dict[str, str], State]:
    """Return the objects and the initial state of a network of named receivers."""
    problem = registry.deployment
    objects = {ROVER: "rover", LANDER: "lander"}
    objects |= {site_object(name): "site" for name in receivers}
    objects |= {geophone_object(i): "geophone" for i in range(1, len(receivers) + 1)}
    initial = problem.facts("initial", r=ROVER, l=LANDER)
    for name in receivers:
        initial |= problem.facts("site", r=ROVER, l=LANDER, s=site_object(name))
    rack = set(rack_geophones(len(receivers), capacity))
    for i in range(1, len(receivers) + 1):
        part = "in_rack" if geophone_object(i) in rack else "stored"
        initial |= problem.facts(part, r=ROVER, l=LANDER, g=geophone_object(i))
    return objects, frozenset(initial)


def rack_geophones(count: int, capacity: int) -> list[str]:
    """Return the geophones in the rack at the start of a network of ``count`` receivers:
    the first ``capacity`` (``g1``, ``g2`` …); the rest are stored in the lander."""
    return [geophone_object(i) for i in range(1, min(count, capacity) + 1)]


def start_pose(layout: Layout) -> BasePose:
    """Return where the rover of ``layout``'s network starts (x, y m, yaw rad): parked
    ``PARK_OFFSET_M`` short of the lander along x, facing +x."""
    return (layout.lander[0] - PARK_OFFSET_M, layout.lander[1], 0.0)


def station_goals(registry: Registry, layout: Layout | None, geophone: str, site: str) -> set[Fact]:
    """Return what deploying ``geophone`` at ``site`` must achieve."""
    goal = registry.deployment.facts("station_goal", r=ROVER, l=LANDER, g=geophone, s=site)
    return goal | (layout.station_goal_facts(site) if layout is not None else set())


def _missing_templates_hint(predicate: str, layout: Layout) -> str:
    """Return where the templates declaring ``predicate`` probably are (beside the layout,
    under the working folder, or the checkout's examples), as a ``--templates`` to add."""
    roots = [layout.path.parent, Path.cwd(), PROJECT_ROOT / "docs" / "examples"]
    folders = folders_declaring(predicate, roots)
    if not folders:
        return (
            f"; no loaded template declares {predicate!r}: load the folder of the template "
            "that does with --templates FOLDER"
        )
    named = " or ".join(f"--templates {_shown(f)}" for f in folders[:3])
    return f"; no loaded template declares {predicate!r}: probably missing {named}"


def _shown(folder: Path) -> str:
    """Return a folder as a user would type it: relative to the working folder if below it."""
    try:
        return str(folder.relative_to(Path.cwd().resolve())) or "."
    except ValueError:
        return str(folder)


def _check_goals(registry: Registry, layout: Layout, objects: dict[str, str]) -> list[Fact]:
    """Check the layout's goals against the vocabulary; return the network goals."""
    vocabulary = registry.vocabulary
    for i, text in enumerate(layout.station_goals):
        try:
            literal = parse_literal(text)
        except LogicError as exc:
            raise layout.goal_error("station_goals", i, str(exc)) from None
        try:
            vocabulary.check_literal(literal, {"s": "site"})
        except LogicError as exc:
            unknown = literal.predicate not in vocabulary.predicates
            hint = _missing_templates_hint(literal.predicate, layout) if unknown else ""
            raise layout.goal_error("station_goals", i, f"{exc}{hint}") from None
    facts = []
    for i, text in enumerate(layout.goals):
        try:
            fact = parse_fact(text)
            strangers = [a for a in fact.args if a not in objects]
            if strangers:
                known = ", ".join(sorted(objects))
                raise LogicError(f"no object {strangers[0]!r} (objects: {known})")
            vocabulary.check_literal(parse_literal(text), {a: objects[a] for a in fact.args})
        except LogicError as exc:
            raise layout.goal_error("goals", i, str(exc)) from None
        facts.append(fact)
    return facts


def chain_templates(
    planner: StepPlanner,
    objects: dict[str, str],
    initial: State,
    legs: Sequence[Any],
    capacity: int,
    start_pose: BasePose,
    goal_of_station: Callable[[str, str], set[Fact]],
    network_goals: Sequence[Fact] = (),
) -> tuple[list[PlannedStep], dict[str, str], dict[str, frozenset[Fact]]]:
    """Plan each leg's sub-goal in turn; return the steps, receiver -> geophone and each
    receiver's sub-goal. ``legs`` need only ``start`` and ``end`` (receiver names or
    ``lander``)."""
    registry = planner.registry
    count = sum(kind == "geophone" for kind in objects.values())
    # The state is kept as facts indexed by the set of objects they name, so that each leg
    # gathers only the facts among its own few objects and applies its steps in place:
    # linear in the receivers.
    by_args: dict[frozenset[str], set[Fact]] = {}
    for fact in initial:
        by_args.setdefault(frozenset(fact.args), set()).add(fact)
    arity = max((len(p.types) for p in registry.vocabulary.predicates.values()), default=1)
    involved_in = [{ROVER, LANDER, place_object(leg.start), place_object(leg.end)} for leg in legs]
    late_goals: dict[int, set[Fact]] = {}
    for fact in network_goals:
        last = max(
            (i for i, names in enumerate(involved_in) if set(fact.args) <= names), default=-1
        )
        late_goals.setdefault(last if last >= 0 else len(legs) - 1, set()).add(fact)
    patterns = LegPatterns(registry, objects)
    steps: list[PlannedStep] = []
    subgoals: dict[str, frozenset[Fact]] = {}
    assignment: dict[str, str] = {}
    next_geophone = 1
    base = start_pose
    for index, leg in enumerate(legs):
        start, end = place_object(leg.start), place_object(leg.end)
        if leg.end == LANDER:
            geophones = [
                geophone_object(i)
                for i in range(next_geophone, min(next_geophone + capacity, count + 1))
            ]
            subgoal = set()
            for g in geophones:
                subgoal |= registry.deployment.facts("refill_goal", r=ROVER, l=LANDER, g=g)
        else:
            geophone = geophone_object(next_geophone)
            assignment[leg.end] = geophone
            next_geophone += 1
            geophones = [geophone]
            subgoal = goal_of_station(geophone, end)
        subgoal |= late_goals.get(index, set())
        involved = involved_in[index] | set(geophones)
        local = frozenset(
            fact
            for size in range(arity + 1)
            for key in itertools.combinations(sorted(involved), size)
            for fact in by_args.get(frozenset(key), ())
        )
        propose = patterns.proposer(local, frozenset(subgoal), [start, end], geophones)
        try:
            part = planner.plan_proposed(propose, base)
        except PlanningError as exc:
            raise PlanningError(
                f"{planner.robot.name}, leg {leg.start} → {leg.end}: {exc}"
            ) from None
        for step in part:
            for fact in step.action.delete:
                by_args.get(frozenset(fact.args), set()).discard(fact)
            for fact in step.action.add:
                by_args.setdefault(frozenset(fact.args), set()).add(fact)
        base = base_after(part, base)
        steps.extend(part)
        if leg.end != LANDER:
            subgoals[leg.end] = frozenset(subgoal)
    return steps, assignment, subgoals


class _OnDemand(Mapping[str, Any]):
    """A mapping whose values are made by ``make`` from those of ``sources``, each when first
    asked for."""

    def __init__(self, sources: Mapping[str, Any], make: Callable[[Any], Any]) -> None:
        self._sources, self._make = sources, make
        self._made: dict[str, Any] = {}

    def __getitem__(self, key: str) -> Any:
        if key not in self._made:
            self._made[key] = self._make(self._sources[key])
        return self._made[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._sources)

    def __len__(self) -> int:
        return len(self._sources)


def site_map(
    layout: Layout,
    terrain: Terrain,
    receivers: Sequence[PlacedReceiver],
    graph: TraversabilityGraph,
) -> SiteMap:
    """Return the rover's map of the network's places: positions, retry points (each site's
    found when first asked for), the source distance check, where the base may stand, the
    drivable way between two points (on ``graph``) and the controller's soil model at a
    point."""
    planned = {site_object(r.name): r.planned for r in receivers}

    @cache
    def law_of(soil_name: str) -> TabulatedForce:
        return controller_law(layout_soil(layout, soil_name))

    return SiteMap(
        places={LANDER: layout.lander} | {site_object(r.name): r.site for r in receivers},
        soil_law_at=lambda x, y: law_of(layout.soil_at((x, y)).name),
        alternatives=_OnDemand(
            {site_object(r.name): r for r in receivers}, lambda r: retry_sites(terrain, layout, r)
        ),
        distance_error=lambda site, xy: distance_error(layout, planned[site], xy),
        distance_bound=lambda site, xy, cov: distance_bound_95(layout, planned[site], xy, cov),
        can_stand=lambda x, y: can_stand(terrain, x, y),
        way=graph.way,
    )


@contextmanager
def collector_paused() -> Iterator[None]:
    """Pause Python's cycle collector for the block, and restore it after.

    Planning makes no reference cycles, but it allocates enough containers to set off the
    collector's full passes, each over every object the imports made: 0.2–0.3 s of a
    1 000-receiver plan (three passes), for nothing to collect. The collector then looks
    at the plan's objects once they are made (its young generations, ~0.1–0.2 s later in
    the process): a ``plan`` command's process spends ~0.07 s less in it in all.
    """
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def plan_network(
    layout: Layout,
    registry: Registry,
    robot: Robot | RobotGeometry | None = None,
    terrain: Terrain | None = None,
) -> NetworkPlan:
    """Return the plan for ``layout``; raise :class:`PlanningError` if it cannot be deployed.

    ``robot`` gives the kinematics (a :class:`~..robot.kinematics.RobotGeometry`, or a
    robot runtime); by default the layout's robot over its terrain and rack, with no
    simulator. ``terrain`` is the layout's (:func:`layout_terrain`), made here if not given.
    """
    with collector_paused():
        return _plan_network(layout, registry, robot, terrain)


def _plan_network(
    layout: Layout,
    registry: Registry,
    robot: Robot | RobotGeometry | None,
    terrain: Terrain | None,
) -> NetworkPlan:
    """:func:`plan_network`'s work."""
    check_layout(layout)
    terrain = layout_terrain(layout) if terrain is None else terrain
    receivers = tuple(place_receiver(terrain, layout, r) for r in layout.receivers)
    graph = TraversabilityGraph(terrain)
    legs = graph.tour(layout.lander, [(r.name, r.site) for r in receivers], layout.rack_capacity)
    objects, initial = symbolic_problem(registry, [r.name for r in receivers], layout.rack_capacity)
    network_goals = _check_goals(registry, layout, objects)
    sites = site_map(layout, terrain, receivers, graph)
    settings = layout_settings(layout)
    start = start_pose(layout)
    if robot is None:
        robot = RobotGeometry(
            Kinematics(layout.robot),
            terrain.height_at,
            layout.rack_capacity,
            layout_beacon(layout),
        )
    planner = StepPlanner(registry, robot, sites, settings)
    steps, assignment, subgoals = chain_templates(
        planner,
        objects,
        initial,
        legs,
        layout.rack_capacity,
        start,
        lambda g, s: station_goals(registry, layout, g, s),
        network_goals,
    )
    goal = set(network_goals).union(*subgoals.values())
    return NetworkPlan(
        layout,
        terrain,
        graph,
        receivers,
        tuple(legs),
        objects,
        initial,
        frozenset(goal),
        tuple(steps),
        assignment,
        sites,
        start,
        settings,
        subgoals,
    )
