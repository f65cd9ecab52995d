"""``action-templates plan`` and ``deploy-network``: a layout's plan (text, JSON, PDDL)
and its deployment."""

from __future__ import annotations

import argparse
import json
import sys
from contextlib import ExitStack
from pathlib import Path
from typing import Any

from ..execution.events import Event, ObserverLike, PlanReady, StepFinished
from ..execution.interrupts import interruptible
from ..execution.network import NetworkRun
from ..execution.service import (
    MAP_FILE,
    RECORD_SECTION_FILE,
    RECORDING_FILE,
    SHOTS_CSV,
    STATIONXML_FILE,
    WAVEFORMS_FOLDER,
    Deployment,
    Outputs,
    Recording,
)
from ..files.outputs import check_output_file, plain_name, subfolder, write_text
from ..network.layout import Layout, bearing_of, load_layout, shipped_layout_names, use_robot
from ..planning.pddl import pddl_files
from ..planning.planner import NetworkPlan, plan_network
from ..progress import DeploymentProgress, ProgressBar
from ..templates.registry import Registry, load_registry
from .common import (
    add_out,
    add_robot_option,
    chosen_robot,
    detail,
    output_folder,
    plural,
    progress_bar,
    say,
    verdict,
    warn,
)
from .templates import add_templates_option

#: The files ``plan --out DIR`` writes.
PLAN_FILES = ("plan.json", "domain.pddl", "problem.pddl")
LAYOUT_HELP = (
    "a layout file, or the name of a shipped layout ("
    + ", ".join(shipped_layout_names())
    + "), found from any folder"
)


def register(commands: argparse._SubParsersAction) -> None:
    """Add the ``plan`` command."""
    plan = commands.add_parser(
        "plan",
        description=(
            "Check the layout, place every receiver (moving an infeasible site within its "
            "distance tolerance), order the sites on the terrain's traversability graph and "
            "chain the Action Templates. With --json the plan goes to stdout as JSON (sites, "
            "route legs, steps with their base poses, warnings); with --out DIR it is also "
            "written as DIR/plan.json beside the PDDL domain and problem (DIR/domain.pddl, "
            "DIR/problem.pddl). Exit 2 for a bad file, 3 for a layout that cannot be deployed "
            "(every limit the run checks that the plan can know: reach, slopes, the beacon's "
            "range, the rack), 5 for an error in your own process model (--models)."
        ),
    )
    plan.add_argument("layout", type=Path, metavar="LAYOUT", help=LAYOUT_HELP)
    plan.add_argument(
        "--json", action="store_true", help="print the plan as JSON on stdout (nothing else)"
    )
    add_out(plan, ", ".join(PLAN_FILES), outputs=lambda args: dict.fromkeys(PLAN_FILES, True))
    add_robot_option(plan)
    add_templates_option(plan)
    plan.set_defaults(run=run_plan)

    deploy = commands.add_parser(
        "deploy-network",
        description=(
            "Plan the layout's deployment, run it on the PyBullet rover (the arm's dynamics "
            "simulated, the base moved along the planned route kinematically), verify every "
            "step by sensing, and write DIR/report.json, DIR/report.md, DIR/map.png and "
            "DIR/recording.rrd (open it with 'rerun DIR/recording.rrd'). With a survey in the "
            "layout, the sources then fire: the report adds the seismic "
            f"self-survey and its shot table (also DIR/{SHOTS_CSV}: position, origin time UTC, "
            f"kind), and DIR/{RECORD_SECTION_FILE} shows the traces by offset with the picks "
            "and the fitted travel-time branches. Progress and the time left go to stderr. "
            "Exit 0 when every station meets its checks, 1 when some failed or was judged "
            "good wrongly, 2 for a bad file or output folder (one that is not empty needs "
            "--force), 3 for a layout that cannot be deployed, 4 for a bug in the project, 5 for "
            "an error in your own process model (--models or a plugin: its file and line), "
            "130 (143) when stopped by Ctrl-C (SIGTERM): the outputs then hold the run so far, "
            "and report.json is rewritten after every station."
        ),
    )
    deploy.add_argument("layout", type=Path, metavar="LAYOUT", help=LAYOUT_HELP)
    add_out(
        deploy,
        "report.json, report.md, map.png, recording.rrd (and camera images a template takes; "
        f"with a survey {SHOTS_CSV}, {RECORD_SECTION_FILE})",
        default="out/NAME, NAME the layout's",
        outputs=deploy_outputs,
    )
    deploy.add_argument("--seed", type=int, help="seed of the run (default: the layout's)")
    deploy.add_argument(
        "--json",
        action="store_true",
        help="print the report (DIR/report.json) as JSON on stdout, the run's lines on stderr",
    )
    deploy.add_argument("--no-record", action="store_true", help="write no rerun recording")
    deploy.add_argument(
        "--stationxml",
        action="store_true",
        help=f"also write the as-built network as StationXML, DIR/{STATIONXML_FILE} (needs "
        "the layout's origin and the 'seismo' extra)",
    )
    deploy.add_argument(
        "--waveforms",
        action="store_true",
        help=f"write each shot of the self-survey as miniSEED, DIR/{WAVEFORMS_FOLDER}/"
        f"shot_KK.mseed, and as a SEG-Y rev 1 shot gather with its geometry in the trace "
        f"headers, DIR/{WAVEFORMS_FOLDER}/shot_KK.segy (needs the layout's survey and the "
        "'seismo' extra)",
    )
    add_robot_option(deploy)
    add_templates_option(deploy)
    deploy.set_defaults(run=run_deploy_network)


def deploy_outputs(args: argparse.Namespace) -> dict[str, bool]:
    """Return every name deploy-network writes in DIR and whether this run writes it."""
    return {
        "report.json": True,
        "report.md": True,
        MAP_FILE: True,
        RECORDING_FILE: not args.no_record,
        SHOTS_CSV: True,  # with the layout's survey: kept when this run has none
        RECORD_SECTION_FILE: True,
        STATIONXML_FILE: args.stationxml,
        f"{WAVEFORMS_FOLDER}/": args.waveforms,
    }


def run_plan(args: argparse.Namespace) -> int:
    """Print the plan (as text or JSON); with ``--out`` write it and its PDDL."""
    layout = layout_of(args)
    registry = load_registry(args.templates, args.models)
    with output_folder(args):
        plan = plan_network(layout, registry)
        used, warnings = _user_templates(registry, plan)
        document = plan_document(plan, warnings)
        text = json.dumps(document, indent=2, ensure_ascii=False)
        if args.out:  # built before anything is printed: an export it refuses prints nothing
            headers = [t.header for t in registry.templates.values()]
            texts = {"plan.json": text + "\n", **pddl_files(plan, registry.vocabulary, headers)}
        for warning in warnings:
            warn(warning)
        if args.json:
            print(text)
        else:
            _print_plan(plan, document, used)
        if args.out:
            written = [write_text(args.out / name, texts[name]) for name in PLAN_FILES]
            if not args.json:
                say("wrote " + ", ".join(str(p) for p in written))
    if not args.json:
        verdict(
            f"plan {layout.name}: {plural(len(plan.receivers), 'receiver')}, "
            f"{plural(len(plan.steps), 'step')}, route {document['route']['length_m']:.1f} m"
        )
    return 0


def layout_of(args: argparse.Namespace) -> Layout:
    """Return the command's layout, run by ``--robot`` where it is given."""
    layout = load_layout(args.layout)
    robot = chosen_robot(args)
    return layout if robot is None else use_robot(layout, robot)


def plan_document(plan: NetworkPlan, warnings: list[str]) -> dict[str, Any]:
    """Return the plan as plain data: the network, each receiver's site (m, slope degrees),
    the route's legs (m), each step with its base pose (m, and the way it faces as a bearing
    clockwise from north, degrees, as the layout gives bearings; None for a step that does
    not set it) and the warnings."""
    layout = plan.layout
    receivers = {receiver.name: receiver for receiver in layout.receivers}
    sites = []
    for placed in plan.receivers:
        receiver = receivers[placed.name]
        sites.append(
            {
                "receiver": placed.name,
                "geophone": plan.assignment[placed.name],
                "planned_m": [float(v) for v in placed.planned],
                "site_m": [float(v) for v in placed.site],
                "moved_m": float(placed.moved_m),
                "moved_because": placed.reason,
                "slope_deg": float(plan.terrain.slope_deg(*placed.site)),
                "source_distances_m": {
                    s: float(d) for s, d in layout.planned_distances(receiver).items()
                },
            }
        )
    steps = []
    for number, step in enumerate(plan.steps, 1):
        base = step.option.poses.get("base")
        pose = None
        if base is not None:
            pose = {"x_m": float(base[0]), "y_m": float(base[1])}
            pose["bearing_deg"] = bearing_of(base[2])
        steps.append(
            {
                "number": number,
                "action": step.name,
                "template": step.template,
                "arguments": dict(step.arguments),
                "base_pose": pose,
            }
        )
    legs = [
        {"from": leg.start, "to": leg.end, "length_m": float(leg.length_m)} for leg in plan.legs
    ]
    return {
        "network": layout.name,
        "body": layout.body,
        "robot": layout.robot.name,
        "sites": sites,
        "route": {
            "stops": ["lander", *(leg.end for leg in plan.legs)],
            "length_m": sum(leg["length_m"] for leg in legs),
            "legs": legs,
        },
        "steps": steps,
        "templates_used": plan.templates_used(),
        "warnings": warnings,
    }


def _print_plan(plan: NetworkPlan, document: dict[str, Any], used: list[str]) -> None:
    """Print the plan's sites, route and steps (verbose: every pose of each step)."""
    layout = plan.layout
    say(f"network {layout.name} on {layout.body_name}: {plural(len(plan.receivers), 'receiver')}")
    for site in document["sites"]:
        text = ", ".join(f"{s} {d:.2f} m" for s, d in site["source_distances_m"].items())
        moved = site["moved_m"] and f", moved {site['moved_m']:.2f} m ({site['moved_because']})"
        x, y = site["site_m"]
        say(
            f"  {site['receiver']} -> {site['geophone']} at ({x:.2f}, {y:.2f}) m, "
            f"slope {site['slope_deg']:.1f}°; planned {text}{moved or ''}"
        )
    route = document["route"]
    say(f"route: {' → '.join(route['stops'])} ({route['length_m']:.1f} m)")
    say(f"plan: {plural(len(plan.steps), 'step')} (bearings clockwise from north, as the layout's)")
    for step, listed in zip(plan.steps, document["steps"], strict=True):
        base, where = listed["base_pose"], ""
        if base is not None:  # the pose as plan_document converted it
            x, y, bearing = base["x_m"], base["y_m"], base["bearing_deg"]
            where = f"  base ({x:.2f}, {y:.2f}) m, facing {bearing:.0f}°"
        say(f"  {listed['number']:3d}. {step.name}{where}")
        for name, pose in step.option.poses.items():
            detail(f"         {name}: " + ", ".join(f"{float(v):.3f}" for v in pose))
    for line in used:
        say(line)


def _user_templates(registry: Registry, plan: NetworkPlan) -> tuple[list[str], list[str]]:
    """Return a line for each of the user's templates the plan uses, and a warning for each
    it does not."""
    used = set(plan.templates_used())
    lines, warnings = [], []
    for template in registry.user_templates():
        replaced = registry.replaced.get(template.name)
        role = f" (in place of {replaced})" if replaced else ""
        if template.name in used:
            steps = sum(step.template == template.name for step in plan.steps)
            lines.append(f"user template {template.name}{role}: used in {plural(steps, 'step')}")
        else:
            warnings.append(
                f"user template {template.name}{role} ({template.path}) is used by no step "
                "of the plan"
            )
    return lines, warnings


def run_deploy_network(args: argparse.Namespace) -> int:
    """Plan, deploy, report (the deployment service does it, writing what the run reached
    if a bug or a signal stops it); exit 0 when every station is good, else 1."""
    layout = layout_of(args)
    from ..control.ahead import compile_ahead  # here: the other commands compile nothing ahead

    # A first run: its control kernels, then the soil plant's, beside the planning.
    compile_ahead(layout.controller, also=("action_templates.sim.soil_plant:SOIL_KERNEL",))
    registry = load_registry(args.templates, args.models)
    out = args.out or Path("out") / plain_name(layout.name, layout.path, "name")
    deployment = Deployment(
        layout,
        registry,
        Outputs(out, args.stationxml, args.waveforms),
        seed=args.seed,
        recording=None if args.no_record else _recording,
        on_fault=lambda fault: warn(str(fault)),
    )
    with ExitStack() as folders:
        folders.enter_context(output_folder(args, out))
        if args.stationxml:
            check_output_file(out / STATIONXML_FILE, "--stationxml")
        if args.waveforms:
            subfolder(out / WAVEFORMS_FOLDER)
        folders.enter_context(interruptible())  # the lock goes even if planning is stopped
        plan = deployment.plan()
        run = deployment.deploy(plan, _watching(plan, registry))
    _print_run(deployment, out, args.json)
    deployment.observers.raise_bug()  # the outputs are written: now an observer's bug is exit 4
    return 0 if run.ok else 1


def _recording(path: Path, name: str, seed: int) -> Recording:
    """Return the run's rerun recording (rerun takes 0.4 s to import: only a run that
    records pays it)."""
    from ..recording.rerun_recorder import RerunRecorder

    return RerunRecorder(path, name, seed)


def _watching(plan: NetworkPlan, registry: Registry) -> list[ObserverLike]:
    """Return the observers that show the run: what the plan is and which user templates it
    uses when it is about to run, then its steps and its progress."""

    def announce(event: Event) -> None:
        if isinstance(event, PlanReady):
            receivers = plural(len(plan.receivers), "receiver")
            say(f"network {plan.layout.name}: {receivers}, {plural(len(plan.steps), 'step')}")
            used, warnings = _user_templates(registry, plan)
            for line in used:
                say(line)
            for warning in warnings:
                warn(warning)

    bar = progress_bar(f"deploy {plan.layout.name}")
    return [
        announce,
        _step_lines(len(plan.steps), bar),
        DeploymentProgress(bar, len(plan.steps), len(plan.receivers)),
    ]


def _print_run(deployment: Deployment, out: Path, json_report: bool) -> None:
    """Print what a finished deployment gave: the survey's poorly coupled stations, each
    station's line, a fault, the files written, the verdict (and the report as JSON)."""
    run, survey = deployment.run, deployment.survey
    if survey is not None and survey.poorly_coupled:
        say("poorly coupled by the survey's amplitudes: " + ", ".join(survey.poorly_coupled))
    for station in run.stations.values():
        outcome = "ok" if station.ok else f"FAILED ({station.failure})"
        tilt = "—" if station.tilt_deg is None else f"{station.tilt_deg:.2f}°"
        say(f"  {station.name:<14} tilt {tilt:>7}  {outcome}")
    if run.error:
        print(f"fault during the run: {run.error}", file=sys.stderr)
    say("wrote " + ", ".join(str(p) for p in deployment.written))
    verdict(_verdict(run, out))
    if json_report:  # the report as written: the same text as DIR/report.json
        print((out / "report.json").read_text(encoding="utf-8"), flush=True)


def _verdict(run: NetworkRun, out: Path) -> str:
    """Return the run's one line: the stations that met their checks, those that did not."""
    stations = list(run.stations.values())
    good = [s for s in stations if s.ok and not s.undetected]
    text = f"{run.plan.layout.name}: {len(good)} of {plural(len(stations), 'station')} ok"
    bad = [s.name for s in stations if s not in good]
    text += f", failed: {', '.join(bad)}" if bad else ""
    text += ", the run stopped by a fault" if run.error else ""
    return f"{text} ({out})"


def _step_lines(total: int, bar: ProgressBar):
    """Return an observer that prints each finished step with a count (verbose: what it
    measured, its failed checks and times), clearing the progress line first."""

    def show(event: Event) -> None:
        if isinstance(event, StepFinished):
            if sys.stdout.isatty():  # the lines below would run into the progress line
                bar.clear()
            result = event.result
            outcome = "ok" if result.ok else "FAILED"
            count = (
                f"[{result.index + 1:3d}]"
                if result.index >= total
                else f"[{result.index + 1:3d}/{total}]"
            )
            say(f"  {count} {result.action:<44} {outcome}  {result.message}", flush=True)
            values = ", ".join(f"{k} {v:.3g}" for k, v in result.measurements.items())
            if values:
                detail(f"        measured: {values}")
            for check in result.failed:
                detail(f"        postcondition failed: {check}")
            detail(f"        sim {result.sim_time_s:.2f} s, wall {result.wall_time_s:.2f} s")

    return show
