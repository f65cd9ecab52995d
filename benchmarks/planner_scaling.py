"""Plan time against the number of receivers: our per-leg search, with and without the
geometric checks, and the same problem in PDDL solved by Fast Downward and pyperplan.

    python benchmarks/planner_scaling.py [--sizes 3 10 30 100 300 1000] [--external-limit 100]

The external planners come through unified-planning (``pip install unified-planning
up-fast-downward up-pyperplan``): GPL-licensed, installed only for this benchmark, never a
dependency. Where they are missing their columns say so. Each external plan is checked with
unified-planning's validator, and so is ours. Prints one table of times measured in this run
and the ratios to ours; nothing is asserted.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

from action_templates.network.layout import Layout, Station, TerrainSpec, Tolerances
from action_templates.paths import SOILS_DIR
from action_templates.planning.pddl import domain_pddl, problem_pddl
from action_templates.planning.planner import (
    LANDER,
    NetworkPlan,
    chain_templates,
    plan_network,
    station_goals,
    symbolic_problem,
)
from action_templates.planning.steps import PlannedStep, StepPlanner
from action_templates.process.base import SiteMap
from action_templates.soil.parameters import load_soil
from action_templates.templates.registry import load_registry

CAPACITY = 4


class SymbolicOnly(StepPlanner):
    """The per-leg search without the process models' geometric checks."""

    def __init__(self, registry) -> None:
        super().__init__(registry, None, SiteMap({}, lambda x, y: None), {})

    def _options(self, symbolic, base_pose, given, avoid):
        return [PlannedStep(action) for action in symbolic], -1, ""


def legs_in_order(names: list[str]) -> list[SimpleNamespace]:
    """Return a straight tour: the sites in order, back to the lander every CAPACITY."""
    legs, here = [], LANDER
    for i, name in enumerate(names):
        if i and i % CAPACITY == 0:
            legs.append(SimpleNamespace(start=here, end=LANDER))
            here = LANDER
        legs.append(SimpleNamespace(start=here, end=name))
        here = name
    return legs


def line_layout(n: int) -> Layout:
    """Return a flat layout of ``n`` receivers 2 m apart on a line east of the lander."""
    soil = load_soil(SOILS_DIR / "lunar_regolith.yaml")
    length = 2.0 * n + 4
    return Layout(
        name=f"line-{n}",
        body="moon",
        seed=1,
        terrain=TerrainSpec((length, 6.0), (length / 2 - 2, 0.0), 0.5, 0.0, 0, 0),
        soil=soil,
        soil_regions=(),
        lander=(0.0, 0.0),
        rack_capacity=CAPACITY,
        odometry_drift=0.0,
        sources=(Station("shot", (0.0, 1.0)),),
        receivers=tuple(Station(f"R{i}", (2.0 + 2.0 * i, 0.0)) for i in range(n)),
        tolerances=Tolerances(0.1, 7.0, 15.0),
        controller="impedance_ff",
        end_effector="docking",
        path=Path("line.yaml"),
    )


def solve_external(engine: str, domain: Path, problem: Path, timeout_s: float):
    """Return (seconds, plan length, valid) for a unified-planning engine, or None."""
    try:
        from unified_planning.io import PDDLReader
        from unified_planning.shortcuts import OneshotPlanner, PlanValidator, get_environment
    except ImportError:
        return None
    get_environment().credits_stream = None
    get_environment().error_used_name = False  # PDDL allows an object named like a type
    reader = PDDLReader()
    up_problem = reader.parse_problem(str(domain), str(problem))
    began = time.perf_counter()
    solved, back = up_problem, None
    if engine == "pyperplan":  # it has no negative preconditions: compile them away first
        from unified_planning.engines import CompilationKind
        from unified_planning.shortcuts import Compiler

        with Compiler(
            problem_kind=up_problem.kind,
            compilation_kind=CompilationKind.NEGATIVE_CONDITIONS_REMOVING,
        ) as compiler:
            compiled = compiler.compile(up_problem, CompilationKind.NEGATIVE_CONDITIONS_REMOVING)
        solved, back = compiled.problem, compiled.map_back_action_instance
    with OneshotPlanner(name=engine) as planner:
        result = planner.solve(solved, timeout=timeout_s)
    seconds = time.perf_counter() - began
    if result.plan is None:
        return seconds, None, False
    if back is not None:
        result = SimpleNamespace(plan=result.plan.replace_action_instances(back))
    with PlanValidator(problem_kind=up_problem.kind) as validator:
        valid = validator.validate(up_problem, result.plan).status.name == "VALID"
    return seconds, len(result.plan.actions), valid


def validate_ours(steps, domain: Path, problem: Path):
    """Return whether unified-planning's validator accepts our plan (None if not installed)."""
    try:
        from unified_planning.io import PDDLReader
        from unified_planning.plans import ActionInstance, SequentialPlan
        from unified_planning.shortcuts import PlanValidator, get_environment
    except ImportError:
        return None
    get_environment().error_used_name = False  # PDDL allows an object named like a type
    up_problem = PDDLReader().parse_problem(str(domain), str(problem))
    actions = []
    for step in steps:
        action = up_problem.action(step.template.lower())
        objects = [up_problem.object(name.lower()) for _, name in step.action.binding]
        actions.append(ActionInstance(action, objects))
    with PlanValidator(problem_kind=up_problem.kind) as validator:
        return validator.validate(up_problem, SequentialPlan(actions)).status.name == "VALID"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[3, 10, 30, 100, 300, 1000])
    parser.add_argument(
        "--geometric-limit",
        type=int,
        default=100,
        help="largest network planned with the geometric checks (100)",
    )
    parser.add_argument(
        "--external-limit",
        type=int,
        default=100,
        help="largest network given to Fast Downward (100)",
    )
    parser.add_argument(
        "--pyperplan-limit",
        type=int,
        default=10,
        help="largest network given to pyperplan (10; it needs ~17 s there)",
    )
    parser.add_argument("--timeout", type=float, default=120.0)
    args = parser.parse_args()
    registry = load_registry()
    headers = [t.header for t in registry.templates.values()]
    print(
        f"{'receivers':>9} {'ours symbolic s':>16} {'ours + geometry s':>18} "
        f"{'Fast Downward s':>16} {'pyperplan s':>12}  ratios FD/ours, pyperplan/ours; validity"
    )
    times = {}
    for n in args.sizes:
        names = [f"R{i}" for i in range(n)]
        objects, initial = symbolic_problem(registry, names, CAPACITY)
        began = time.perf_counter()
        steps, assignment, subgoals = chain_templates(
            SymbolicOnly(registry),
            objects,
            initial,
            legs_in_order(names),
            CAPACITY,
            (0.0, 0.0, 0.0),
            lambda g, s: station_goals(registry, None, g, s),
        )
        symbolic = time.perf_counter() - began
        times[n] = symbolic
        geometric = "—"
        if n <= args.geometric_limit:
            began = time.perf_counter()
            plan_network(line_layout(n), registry)
            geometric = f"{time.perf_counter() - began:.3f}"
        goal = frozenset().union(*subgoals.values())
        plan = NetworkPlan(
            line_layout(n),
            None,
            (),
            (),
            objects,
            initial,
            goal,
            tuple(steps),
            assignment,
            SiteMap({}, lambda x, y: None),
            (0.0, 0.0, 0.0),
        )
        external = {"fast-downward": None, "pyperplan": None}
        ours_valid = None
        with tempfile.TemporaryDirectory() as folder:
            domain, problem = Path(folder) / "domain.pddl", Path(folder) / "problem.pddl"
            domain.write_text(domain_pddl("geophone-deployment", registry.vocabulary, headers))
            problem.write_text(problem_pddl("geophone-deployment", plan))
            if n <= args.external_limit:
                ours_valid = validate_ours(steps, domain, problem)
                for engine in external:
                    if engine == "pyperplan" and n > args.pyperplan_limit:
                        continue
                    try:
                        external[engine] = solve_external(engine, domain, problem, args.timeout)
                    except Exception as exc:  # an engine that is not installed or fails
                        external[engine] = ("error", str(exc)[:60], False)
                        print(f"  {engine}: {type(exc).__name__}: {str(exc)[:100]}")

        def cell(value):
            if value is None:
                return "—"
            if value[0] == "error":
                return "error"
            return f"{value[0]:.3f}" if value[1] is not None else f">{value[0]:.0f}"

        ratios = []
        for value in external.values():
            if value is None or value[0] == "error" or value[1] is None:
                ratios.append("—")
            else:
                ratios.append(f"{value[0] / symbolic:.0f}×")
        validity = f"ours {ours_valid}" + "".join(
            f", {name} {value[2]}"
            for name, value in external.items()
            if value is not None and value[0] != "error"
        )
        print(
            f"{n:>9} {symbolic:>16.4f} {geometric:>18} {cell(external['fast-downward']):>16} "
            f"{cell(external['pyperplan']):>12}  {', '.join(ratios)}; {validity}",
            flush=True,
        )
    if 100 in times and 1000 in times:
        exponent = math.log(times[1000] / times[100]) / math.log(10)
        print(
            f"symbolic search from 100 to 1000 receivers: {times[1000] / times[100]:.1f}× the "
            f"time for 10× the receivers (exponent {exponent:.2f}; 1.0 is linear)"
        )


if __name__ == "__main__":
    main()
