"""``action-templates templates list|show|validate`` and ``deploy-one``."""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

from ..errors import PlanningError
from ..execution.events import Event, PlanReady, StepFinished
from ..execution.interrupts import Interrupted, interruptible
from ..execution.outputs import check_output_file
from ..execution.single import SingleResult, deploy_one
from ..soil.parameters import resolve_soil
from ..templates.registry import load_registry, validate_files


def add_templates_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--templates DIR`` and ``--models DIR``, the user's folders, to a command."""
    parser.add_argument(
        "--templates",
        type=Path,
        action="append",
        default=[],
        metavar="DIR",
        help="a folder of your own templates, object classes or vocabularies (repeatable)",
    )
    parser.add_argument(
        "--models",
        type=Path,
        action="append",
        default=[],
        metavar="DIR",
        help=(
            "a folder of your own process models: a template's 'model: NAME:Class' loads "
            "DIR/NAME.py (repeatable; nothing is imported from the working directory)"
        ),
    )


def register(commands: argparse._SubParsersAction) -> None:
    """Add the ``templates`` and ``deploy-one`` commands."""
    templates = commands.add_parser(
        "templates",
        help="list, show and validate Action Templates",
        description="Action Templates: YAML files owned by object classes (docs/templates.md).",
    )
    sub = templates.add_subparsers(dest="templates_command", metavar="SUBCOMMAND", required=True)
    listing = sub.add_parser("list", help="every template, with its object class and model")
    add_templates_option(listing)
    listing.set_defaults(run=run_list)
    show = sub.add_parser("show", help="one template in full")
    show.add_argument("name")
    add_templates_option(show)
    show.set_defaults(run=run_show)
    check = sub.add_parser(
        "validate",
        help="check template files or folders: YAML, schema, predicates, process models",
    )
    check.add_argument("paths", nargs="+", type=Path, metavar="PATH")
    add_templates_option(check)
    check.set_defaults(run=run_validate)

    one = commands.add_parser(
        "deploy-one",
        help="deploy one geophone from the rack into a soil, template by template",
        description=(
            "Plan with the templates the objects own and run the plan on the simulated rover: "
            "drive to the site, grasp the geophone, realign it by its IMU, place, insert, "
            "release and check the tilt. Every postcondition is verified by sensing."
        ),
    )
    one.add_argument("--soil", required=True, metavar="SOIL", help="soil file or shipped name")
    one.add_argument("--end-effector", choices=("docking", "hand"), default="docking")
    one.add_argument("--seed", type=int, default=0, help="seed of the soil, IMU and hand (0)")
    one.add_argument(
        "--seeds",
        type=int,
        default=1,
        metavar="K",
        help="run seeds seed..seed+K-1 and sum up tilts",
    )
    one.add_argument(
        "--goal", action="append", default=[], metavar="FACT", help="an extra goal fact"
    )
    one.add_argument(
        "--record",
        type=Path,
        metavar="FILE.rrd",
        help="write a rerun recording of the run(s); open it with 'rerun FILE.rrd'",
    )
    add_templates_option(one)
    one.set_defaults(run=run_deploy_one)


def run_list(args: argparse.Namespace) -> int:
    """Print every template."""
    registry = load_registry(args.templates, args.models)
    print(f"{'template':<24}{'object':<10}{'parameters':<40}process model")
    for template in sorted(
        registry.templates.values(), key=lambda t: (t.header.object_class, t.name)
    ):
        params = ", ".join(f"{p.name}: {p.type}" for p in template.header.parameters)
        print(
            f"{template.name:<24}{template.header.object_class:<11}{params:<34}{template.model_path}"
        )
    return 0


def run_show(args: argparse.Namespace) -> int:
    """Print one template in full."""
    registry = load_registry(args.templates, args.models)
    try:
        template = registry.template(args.name)
    except KeyError as exc:
        raise PlanningError(str(exc.args[0])) from None
    header = template.header
    print(f"{template.name} (object class {header.object_class}) — {template.path}")
    if template.description:
        print(f"  {template.description}")
    print("  parameters:    " + ", ".join(f"{p.name}: {p.type}" for p in header.parameters))
    print("  preconditions: " + ", ".join(str(lit) for lit in header.preconditions))
    print("  adds:          " + ", ".join(str(lit) for lit in header.add))
    print("  deletes:       " + ", ".join(str(lit) for lit in header.delete))
    print(f"  process model: {template.model_path} {template.model_parameters}")
    print("  postconditions: " + ", ".join(c.text for c in template.postconditions))
    if header.failure_add or header.failure_delete:
        print(
            "  on failure:    adds "
            + (", ".join(str(x) for x in header.failure_add) or "nothing")
            + "; deletes "
            + (", ".join(str(x) for x in header.failure_delete) or "nothing")
        )
    return 0


def run_validate(args: argparse.Namespace) -> int:
    """Validate files; the first mistake is reported as ``file:line: field: message``."""
    for name in validate_files(args.paths, args.templates, args.models):
        print(f"ok: {name}")
    return 0


def _print_step(event: Event) -> None:
    if isinstance(event, PlanReady):
        print("plan: " + " → ".join(event.steps))
    elif isinstance(event, StepFinished):
        result = event.result
        verdict = "ok" if result.ok else "FAILED"
        values = ", ".join(f"{k} {v:.3g}" for k, v in result.measurements.items())
        print(f"  {result.index + 1}. {result.action:<38} {verdict:<6} {result.message}")
        if values:
            print(f"       measured: {values}")
        for check in result.failed:
            print(f"       postcondition failed: {check}")


def run_deploy_one(args: argparse.Namespace) -> int:
    """Deploy one geophone (per seed) and summarise every step."""
    soil = resolve_soil(args.soil)
    if args.seeds < 1:
        raise PlanningError("--seeds must be at least 1")
    results: list[SingleResult] = []
    registry = load_registry(args.templates, args.models)
    if args.record:
        check_output_file(args.record, "--record")
    observers = [_print_step]
    # rerun takes 0.4 s to import: only a run that records pays it.
    from ..recording.rerun_recorder import RerunRecorder

    name = f"deploy-one-{soil.name}"
    recorder = RerunRecorder(args.record, name, args.seed) if args.record else None
    if recorder is not None:
        observers.append(recorder)
    seed = args.seed
    with interruptible():
        try:
            for seed in range(args.seed, args.seed + args.seeds):
                print(f"== {soil.name}, {args.end_effector}, seed {seed}")
                result = deploy_one(
                    soil,
                    args.end_effector,
                    seed,
                    extra_goal=args.goal,
                    observers=observers,
                    registry=registry,
                )
                results.append(result)
                print("deployed" if result.execution.ok else "NOT deployed")
        except Interrupted as exc:  # the recording keeps the seeds run so far
            kept = f"; the recording so far is {args.record}" if recorder else ""
            exc.detail = f"in seed {seed} ({len(results)} of {args.seeds} done){kept}"
            raise
        finally:
            if recorder is not None:
                recorder.close()
                print(f"wrote {args.record}")
    tilts = [
        step.measurements["tilt_deg"]
        for r in results
        for step in r.execution.steps
        if "tilt_deg" in step.measurements
    ]
    if len(results) > 1 and tilts:
        failures = sum(not r.execution.ok for r in results)
        print(
            f"{args.end_effector}: {len(results)} seeds, {failures} failed; IMU tilt after release "
            f"min {min(tilts):.2f}°, median {statistics.median(tilts):.2f}°, max {max(tilts):.2f}°"
        )
    return 0 if all(r.execution.ok for r in results) else 1
