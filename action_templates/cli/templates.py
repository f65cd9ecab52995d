"""``action-templates templates list|show|validate`` and ``deploy-one``."""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path
from typing import TYPE_CHECKING

from ..description.robot import RobotDescription, default_robot_name, resolve_robot
from ..errors import InputError
from ..execution.events import Event, ObserverLike, Observers, PlanReady, StepFinished
from ..execution.interrupts import Interrupted, interruptible
from ..soil.parameters import Soil, resolve_soil
from ..templates.registry import Registry, load_registry, validate_files
from .common import (
    add_out,
    add_robot_option,
    chosen_robot,
    detail,
    output_folder,
    plural,
    quiet,
    say,
    verdict,
    warn,
)

if TYPE_CHECKING:
    from ..execution.single import SingleResult

#: The recording deploy-one writes into its --out folder.
RECORDING = "recording.rrd"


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
        description="Action Templates: YAML files owned by object classes (docs/templates.md).",
    )
    sub = templates.add_subparsers(dest="templates_command", metavar="SUBCOMMAND", required=True)
    listing = sub.add_parser("list", help="every template, with its object class and model")
    add_templates_option(listing)
    listing.set_defaults(run=run_list)
    show = sub.add_parser("show", help="one template in full")
    show.add_argument("name", help="the template's name (templates list names them all)")
    add_templates_option(show)
    show.set_defaults(run=run_show)
    check = sub.add_parser(
        "validate",
        help="check template files or folders: YAML, schema, predicates, process models",
        description=(
            "Check each file, and each folder's Action Templates, against the shipped and "
            "your registry; the first mistake is printed as file:line: field: message (exit "
            "2), as is a folder that holds no Action Template."
        ),
    )
    check.add_argument("paths", nargs="+", type=Path, metavar="PATH")
    add_templates_option(check)
    check.set_defaults(run=run_validate)

    one = commands.add_parser(
        "deploy-one",
        description=(
            "Plan with the templates the objects own and run the plan on the simulated rover: "
            "drive to the site, grasp the geophone, realign it by its IMU, place, insert, "
            "release and check the tilt. Every postcondition is verified by sensing."
        ),
    )
    one.add_argument("--soil", required=True, metavar="SOIL", help="a soil file or a shipped name")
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
    add_robot_option(one, f"the default robot ({default_robot_name()})")
    add_out(
        one,
        f"{RECORDING} (a rerun recording of the run(s); open it with 'rerun DIR/{RECORDING}')",
        outputs=lambda args: {RECORDING: True},
    )
    add_templates_option(one)
    one.set_defaults(run=run_deploy_one)


def table(header: tuple[str, ...], rows: list[tuple[str, ...]]) -> list[str]:
    """Return the lines of a table whose columns are as wide as their widest cell (two
    spaces between columns, the last one not padded)."""
    widths = [max(len(cell) for cell in column) for column in zip(header, *rows, strict=True)]
    return [
        "  ".join(cell.ljust(width) for cell, width in zip(row, widths, strict=True)).rstrip()
        for row in (header, *rows)
    ]


def run_list(args: argparse.Namespace) -> int:
    """Print every template, a row each, in columns sized to their content."""
    registry = load_registry(args.templates, args.models)
    templates = sorted(registry.templates.values(), key=lambda t: (t.header.object_class, t.name))
    rows = [
        (
            t.name,
            t.header.object_class,
            ", ".join(f"{p.name}: {p.type}" for p in t.header.parameters),
            t.model_path,
        )
        for t in templates
    ]
    for line in table(("template", "object", "parameters", "process model"), rows):
        say(line)
    classes = {t.header.object_class for t in templates}
    owners = plural(len(classes), "object class", "object classes")
    verdict(f"{plural(len(templates), 'template')} of {owners}")
    return 0


def run_show(args: argparse.Namespace) -> int:
    """Print one template in full; an unknown name is a bad argument (exit 2)."""
    registry = load_registry(args.templates, args.models)
    if args.name not in registry.templates:
        known = ", ".join(sorted(registry.templates))
        raise InputError(
            "(arguments)", None, "name", f"no template named {args.name!r} (known: {known})"
        )
    template = registry.template(args.name)
    header = template.header
    verdict(f"{template.name} (object class {header.object_class}) — {template.path}")
    if template.description:
        say(f"  {template.description}")
    say("  parameters:    " + ", ".join(f"{p.name}: {p.type}" for p in header.parameters))
    say("  preconditions: " + ", ".join(str(lit) for lit in header.preconditions))
    say("  adds:          " + ", ".join(str(lit) for lit in header.add))
    say("  deletes:       " + ", ".join(str(lit) for lit in header.delete))
    say(f"  process model: {template.model_path} {template.model_parameters}")
    say("  postconditions: " + ", ".join(c.text for c in template.postconditions))
    if header.failure_add or header.failure_delete:
        say(
            "  on failure:    adds "
            + (", ".join(str(x) for x in header.failure_add) or "nothing")
            + "; deletes "
            + (", ".join(str(x) for x in header.failure_delete) or "nothing")
        )
    detail(f"  cost:          {header.cost}")
    return 0


def run_validate(args: argparse.Namespace) -> int:
    """Validate files and folders; the first mistake is reported as ``file:line: field:
    message``, a folder without an Action Template as well (exit 2)."""
    names = validate_files(args.paths, args.templates, args.models)
    for name in names:
        say(f"ok: {name}")
    if quiet():
        verdict(f"ok: {', '.join(names)}")
    return 0


def _print_step(event: Event) -> None:
    """Print the plan, then each step with what it measured (and, verbose, its times)."""
    if isinstance(event, PlanReady):
        say("plan: " + " → ".join(event.steps))
    elif isinstance(event, StepFinished):
        result = event.result
        outcome = "ok" if result.ok else "FAILED"
        values = ", ".join(f"{k} {v:.3g}" for k, v in result.measurements.items())
        say(f"  {result.index + 1}. {result.action:<38} {outcome:<6} {result.message}")
        if values:
            say(f"       measured: {values}")
        for check in result.failed:
            say(f"       postcondition failed: {check}")
        detail(f"       sim {result.sim_time_s:.2f} s, wall {result.wall_time_s:.2f} s")


def run_deploy_one(args: argparse.Namespace) -> int:
    """Deploy one geophone (per seed) and summarise every step."""
    if args.seeds < 1:
        raise InputError("--seeds", None, "seeds", f"must be at least 1, got {args.seeds}")
    soil = resolve_soil(args.soil)
    robot = chosen_robot(args) or resolve_robot(None)
    if args.end_effector not in robot.end_effectors:
        carried = ", ".join(robot.end_effectors)
        raise InputError(
            "--end-effector", None, "end_effector", f"{robot.name} carries only: {carried}"
        )
    registry = load_registry(args.templates, args.models)
    with output_folder(args):
        args.record = args.out / RECORDING if args.out else None
        results = _deploy_seeds(args, soil, registry, robot)
    tilts = [
        step.measurements["tilt_deg"]
        for r in results
        for step in r.execution.steps
        if "tilt_deg" in step.measurements
    ]
    failures = sum(not r.execution.ok for r in results)
    if len(results) > 1 and tilts:
        verdict(
            f"{args.end_effector}: {len(results)} seeds, {failures} failed; IMU tilt after release "
            f"min {min(tilts):.2f}°, median {statistics.median(tilts):.2f}°, max {max(tilts):.2f}°"
        )
    elif len(results) > 1:
        verdict(f"{args.end_effector}: {len(results)} seeds, {failures} failed")
    else:
        deployed = "deployed" if not failures else "NOT deployed"
        verdict(f"{soil.name}, {args.end_effector}, seed {args.seed}: {deployed}")
    return 0 if not failures else 1


def _deploy_seeds(
    args: argparse.Namespace, soil: Soil, registry: Registry, robot: RobotDescription
) -> list[SingleResult]:
    """Deploy a geophone per seed, recording into ``args.record`` if set; return the
    results."""
    from ..execution.single import deploy_one  # PyBullet: only deploy-one imports it

    results: list[SingleResult] = []
    observers: list[ObserverLike] = [_print_step]
    recorder = None
    if args.record:  # rerun takes 0.4 s to import: only a run that records pays it
        from ..recording.rerun_recorder import RerunRecorder

        recorder = RerunRecorder(args.record, f"deploy-one-{soil.name}", args.seed)
        observers.append(recorder)
    watching = Observers(observers, on_fault=lambda fault: warn(str(fault)))
    seed = args.seed
    with interruptible():
        try:
            for seed in range(args.seed, args.seed + args.seeds):
                say(f"== {soil.name}, {args.end_effector}, seed {seed}")
                result = deploy_one(
                    soil,
                    args.end_effector,
                    seed,
                    extra_goal=args.goal,
                    observers=watching,
                    registry=registry,
                    robot_description=robot,
                )
                results.append(result)
                if args.seeds > 1:
                    say("deployed" if result.execution.ok else "NOT deployed")
        except Interrupted as exc:  # the recording keeps the seeds run so far
            kept = f"; the recording so far is {args.record}" if recorder else ""
            exc.detail = f"in seed {seed} ({len(results)} of {args.seeds} done){kept}"
            raise
        finally:
            if recorder is not None:
                recorder.close()
                if not watching.stopped(recorder):
                    say(f"wrote {args.record}")
    watching.raise_bug()  # the results are in: now an observer's bug is exit 4
    return results
