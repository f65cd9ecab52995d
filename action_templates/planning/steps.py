"""Chain Action Templates to a goal: the cheapest symbolic plan that every step's process
model finds geometrically feasible.

The symbolic search (:func:`~..model.search.cheapest_plan`, uniform cost over the templates'
``cost``) proposes a plan; each step's process model is asked, in order, for the ways it can
be done from where the previous steps leave the rover (``feasible()``: base poses, surface
points, reach). A depth-first search over those options backtracks: a base heading from
which a later step cannot reach is given up for the next one. When no combination of options
works, the step that failed deepest is taken out and the symbolic search runs again, so an
alternative template (or an alternative order) is found if one exists.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import PlanningError
from ..limits import limits
from ..model.actions import GroundedAction
from ..model.logic import Fact, State
from ..model.search import NoPlan, cheapest_plan
from ..process.base import BasePose, Given, Option, ProcessModel, SiteMap, Situation
from ..templates.registry import Registry

if TYPE_CHECKING:  # the runtime needs PyBullet; planning with the kinematics must not
    from ..robot.kinematics import RobotGeometry
    from ..robot.runtime import Robot


@dataclass(frozen=True)
class PlannedStep:
    """A grounded template and the option its process model will execute."""

    action: GroundedAction
    option: Option = field(default_factory=Option)

    @property
    def name(self) -> str:
        """Return e.g. ``insert(rover, g1, site_G1)``."""
        return self.action.name

    @property
    def template(self) -> str:
        """Return the template's name."""
        return self.action.header.name

    @property
    def arguments(self) -> dict[str, str]:
        """Return the binding, parameter -> object."""
        return self.action.arguments

    def __str__(self) -> str:
        return self.name


def base_after(steps: Iterable[PlannedStep], base_pose: BasePose) -> BasePose:
    """Return the base pose the rover stands at after ``steps``, m and rad."""
    for step in steps:
        base_pose = step.option.poses.get("base", base_pose)
    return base_pose


class StepPlanner:
    """Finds feasible step sequences with one registry, robot (kinematics) and site map."""

    def __init__(
        self,
        registry: Registry,
        robot: Robot | RobotGeometry,
        sites: SiteMap,
        settings: Mapping[str, Any],
        output_dir: Path | None = None,
    ) -> None:
        self.registry = registry
        self.robot = robot
        self.sites = sites
        self.settings = dict(settings)
        self.output_dir = output_dir
        self._models: dict[str, ProcessModel] = {}

    def model(self, template: str) -> ProcessModel:
        """Return the process model of a template, with the run's settings applied."""
        if template not in self._models:
            model = self.registry.template(template).process_model(self.settings)
            self._models[template] = model
        return self._models[template]

    def situation(self, action: GroundedAction, base_pose: BasePose, given: Given) -> Situation:
        """Return what a step's process model sees."""
        return Situation(
            self.robot, self.sites, action.arguments, base_pose, given, self.output_dir
        )

    def plan(
        self,
        state: State,
        goal: Iterable[Fact],
        actions: Sequence[GroundedAction],
        base_pose: BasePose,
        given: Given | None = None,
        avoid: frozenset[tuple[str, Hashable]] = frozenset(),
    ) -> list[PlannedStep]:
        """Return the cheapest feasible steps from ``state`` to ``goal``.

        ``avoid`` holds (action name, option key) pairs not to use again. Raise
        :class:`PlanningError` naming why the last candidate plans failed.
        """
        goal = frozenset(goal)

        def propose(banned: frozenset[str]) -> list[GroundedAction]:
            return cheapest_plan(
                state,
                goal,
                [a for a in actions if a.name not in banned],
                max_work=limits().search_work,
            )

        return self.plan_proposed(propose, base_pose, given, avoid)

    def plan_proposed(
        self,
        propose: Callable[[frozenset[str]], list[GroundedAction]],
        base_pose: BasePose,
        given: Given | None = None,
        avoid: frozenset[tuple[str, Hashable]] = frozenset(),
    ) -> list[PlannedStep]:
        """Return the first of ``propose``'s symbolic plans whose steps are all feasible.

        ``propose(banned)`` returns the cheapest plan that uses no action named in
        ``banned``, or raises :class:`NoPlan`; after a plan fails, the action that failed
        deepest is banned and it is asked again. As :meth:`plan` otherwise.
        """
        given = given or Given()
        banned: frozenset[str] = frozenset()
        reasons: list[str] = []
        while True:
            try:
                symbolic = propose(banned)
            except NoPlan as exc:
                detail = "; ".join(reasons) if reasons else str(exc)
                raise PlanningError(detail) from None
            steps, failed_at, reason = self._options(symbolic, base_pose, given, avoid)
            if steps is not None:
                return steps
            banned |= {symbolic[failed_at].name}
            reasons.append(f"{symbolic[failed_at].name}: {reason}")

    def _options(
        self,
        symbolic: Sequence[GroundedAction],
        base_pose: BasePose,
        given: Given,
        avoid: frozenset[tuple[str, Hashable]],
    ) -> tuple[list[PlannedStep] | None, int, str]:
        """Depth-first over the steps' options; return (steps, -, -) or (None, index, why)."""
        deepest: list[Any] = [-1, "every option was tried"]  # the step failed deepest, why
        steps = self._search(symbolic, 0, base_pose, given, avoid, deepest)
        return steps, deepest[0], deepest[1]

    def _search(
        self,
        symbolic: Sequence[GroundedAction],
        i: int,
        base: BasePose,
        known: Given,
        avoid: frozenset[tuple[str, Hashable]],
        deepest: list[Any],
    ) -> list[PlannedStep] | None:
        """Return feasible steps for ``symbolic[i:]`` from ``base`` with ``known``, or None,
        keeping in ``deepest`` the index of the step that failed deepest and why. (A
        method, not a recursive closure: a closure that calls itself is a reference cycle
        per leg, left to the cycle collector.)"""
        if i == len(symbolic):
            return []
        action = symbolic[i]
        feasibility = self.model(action.header.name).feasible(self.situation(action, base, known))
        tried = False  # the options are taken as they come: a lazy model checks no more
        for option in feasibility.options:
            if avoid and (action.name, option.key) in avoid:
                continue
            tried = True
            after = option.poses.get("base", base)
            rest = self._search(
                symbolic, i + 1, after, known.plus(option.predicted), avoid, deepest
            )
            if rest is not None:
                return [PlannedStep(action, option), *rest]
        if not tried and i > deepest[0]:
            deepest[:] = [i, feasibility.reason or "every option was tried"]
        return None
