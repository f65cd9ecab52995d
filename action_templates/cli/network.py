"""``action-templates plan``: the deployment plan of a layout, and its PDDL."""

from __future__ import annotations

import argparse
import math
import sys
from contextlib import ExitStack, suppress
from pathlib import Path

from ..errors import InputError
from ..execution.events import StepFinished
from ..execution.interrupts import Interrupted, interruptible
from ..execution.network import NetworkRun, deploy_network
from ..execution.outputs import (
    OutputFolder,
    check_output_file,
    plain_name,
    replacing,
    write_text,
)
from ..execution.report import write_report
from ..execution.self_survey import survey_network, write_miniseed
from ..execution.stationxml import (
    check_stationxml,
    obspy_available,
    require_obspy,
    write_stationxml,
)
from ..network.layout import load_layout
from ..planning.pddl import pddl_files
from ..planning.planner import NetworkPlan, plan_network
from ..plots import plot_network_map, save_figure
from ..survey.run import SurveyResult
from ..survey.sensor import GeophoneSensor
from ..templates.registry import Registry, load_registry
from .templates import add_templates_option


def register(commands: argparse._SubParsersAction) -> None:
    """Add the ``plan`` command."""
    plan = commands.add_parser(
        "plan",
        help="plan a network's deployment from a layout (sites, route, templates)",
        description=(
            "Check the layout, place every receiver (moving an infeasible site within its "
            "distance tolerance), order the sites on the terrain's traversability graph and "
            "chain the Action Templates. Exit 2 for a bad file, 3 for a layout that cannot be "
            "deployed."
        ),
    )
    plan.add_argument("layout", type=Path, metavar="LAYOUT.yaml")
    plan.add_argument("--pddl", type=Path, metavar="DIR", help="write domain.pddl, problem.pddl")
    add_templates_option(plan)
    plan.set_defaults(run=run_plan)

    deploy = commands.add_parser(
        "deploy-network",
        help="plan and deploy a whole seismic network on the simulated rover (the main job)",
        description=(
            "Plan the layout's deployment, run it on the PyBullet rover (the arm's dynamics "
            "simulated, the base moved along the planned route kinematically), verify every "
            "step by sensing, and write DIR/report.json, DIR/report.md, DIR/map.png and "
            "DIR/recording.rrd (open it with 'rerun DIR/recording.rrd'). With a survey in the "
            "layout (and ObsPy), the sources then fire and the report adds the seismic "
            "self-survey. Exit 0 when every station meets its checks, 1 when some failed or "
            "was judged good wrongly, 2 for a bad file or output folder, 3 for a layout that "
            "cannot be deployed, 4 for a bug, 130 (143) when stopped by Ctrl-C (SIGTERM): the "
            "outputs then hold the run so far, and report.json is rewritten after every station."
        ),
    )
    deploy.add_argument("layout", type=Path, metavar="LAYOUT.yaml")
    deploy.add_argument("--out", type=Path, metavar="DIR", help="output folder (out/NAME)")
    deploy.add_argument("--seed", type=int, help="seed of the run (default: the layout's)")
    deploy.add_argument("--no-record", action="store_true", help="write no rerun recording")
    deploy.add_argument(
        "--force", action="store_true", help="write into an output folder that is not empty"
    )
    deploy.add_argument(
        "--stationxml",
        type=Path,
        metavar="FILE",
        help="also write the as-built network as StationXML (needs the 'seismo' extra)",
    )
    deploy.add_argument(
        "--waveforms",
        type=Path,
        metavar="DIR",
        help="write the self-survey's shots as miniSEED, DIR/shot_KK.mseed (needs the layout's "
        "survey and the 'seismo' extra)",
    )
    add_templates_option(deploy)
    deploy.set_defaults(run=run_deploy_network)


def run_plan(args: argparse.Namespace) -> int:
    """Print the plan; optionally write its PDDL."""
    layout = load_layout(args.layout)
    registry = load_registry(args.templates, args.models)
    plan = plan_network(layout, registry)
    print(f"network {layout.name} on the {layout.body}: {len(plan.receivers)} receivers")
    for placed in plan.receivers:
        distances = layout.planned_distances(
            next(r for r in layout.receivers if r.name == placed.name)
        )
        text = ", ".join(f"{s} {d:.2f} m" for s, d in distances.items())
        moved = f", moved {placed.moved_m:.2f} m ({placed.reason})" if placed.moved_m else ""
        slope = float(plan.terrain.slope_deg(*placed.site))
        print(
            f"  {placed.name} -> {plan.assignment[placed.name]} at ({placed.site[0]:.2f}, "
            f"{placed.site[1]:.2f}) m, slope {slope:.1f}°; planned {text}{moved}"
        )
    total = sum(leg.length_m for leg in plan.legs)
    print(f"route: {' → '.join(['lander', *(leg.end for leg in plan.legs)])} ({total:.1f} m)")
    print(f"plan: {len(plan.steps)} steps")
    for i, step in enumerate(plan.steps, 1):
        print(f"  {i:3d}. {step.name}{_pose_text(step)}")
    _report_user_templates(registry, plan)
    if args.pddl:
        headers = [t.header for t in registry.templates.values()]
        for name, text in pddl_files(plan, registry.vocabulary, headers).items():
            path = args.pddl / name
            check_output_file(path, "--pddl")
            print(f"wrote {write_text(path, text)}")
    return 0


def _pose_text(step) -> str:
    """Return a planned step's base pose, if it has one, for the listing."""
    base = step.option.poses.get("base")
    if base is None:
        return ""
    return f"  base ({base[0]:.2f}, {base[1]:.2f}) m, {math.degrees(base[2]):.0f}°"


def _report_user_templates(registry, plan) -> None:
    """Name the user's templates the plan uses; warn, a line each, of those it does not."""
    used = set(plan.templates_used())
    mine = registry.user_templates()
    for template in mine:
        replaced = registry.replaced.get(template.name)
        role = f" (in place of {replaced})" if replaced else ""
        if template.name in used:
            steps = sum(step.template == template.name for step in plan.steps)
            print(f"user template {template.name}{role}: used in {steps} steps")
        else:
            print(
                f"warning: user template {template.name}{role} ({template.path}) is used by "
                "no step of the plan",
                file=sys.stderr,
            )


def run_deploy_network(args: argparse.Namespace) -> int:
    """Plan, deploy, report; a bug or a signal stops the run after the report of what it
    reached."""
    layout = load_layout(args.layout)
    registry = load_registry(args.templates, args.models)
    # Everything StationXML, the survey and the outputs need is checked before any simulation.
    if args.stationxml and layout.origin is None:
        raise InputError(layout.path, None, "origin", "--stationxml needs an origin in the layout")
    if args.waveforms and layout.survey is None:
        raise InputError(layout.path, None, "survey", "--waveforms needs a survey in the layout")
    sensor = None
    surveying = layout.survey is not None and obspy_available()
    if args.stationxml or args.waveforms or surveying:
        geophone = registry.classes["geophone"]
        sensor = GeophoneSensor.from_properties(geophone.properties, str(geophone.path))
    if args.stationxml or args.waveforms:
        require_obspy()
    if layout.survey is not None and not surveying:
        print(
            "warning: no self-survey: it needs ObsPy (pip install -e '.[seismo]')", file=sys.stderr
        )
    out = args.out or Path("out") / plain_name(layout.name, layout.path, "name")
    with ExitStack() as folders:
        folders.enter_context(OutputFolder(out, args.force))
        if args.waveforms:
            folders.enter_context(OutputFolder(args.waveforms, args.force, "--waveforms"))
        if args.stationxml:
            check_output_file(args.stationxml, "--stationxml")
        folders.enter_context(interruptible())  # the lock goes even if planning is stopped
        plan = plan_network(layout, registry)
        if args.stationxml:
            check_stationxml(plan, sensor)
        return _deploy(args, plan, registry, out, sensor, surveying)


def _deploy(
    args: argparse.Namespace,
    plan: NetworkPlan,
    registry: Registry,
    out: Path,
    sensor: GeophoneSensor | None,
    surveying: bool,
) -> int:
    """Deploy a checked plan into a checked folder; write and print what it gave."""
    layout = plan.layout
    print(f"network {layout.name}: {len(plan.receivers)} receivers, {len(plan.steps)} steps")
    _report_user_templates(registry, plan)
    observers = [_progress(len(plan.steps))]
    # rerun takes 0.4 s to import: only a run that records pays it.
    from ..recording.rerun_recorder import RerunRecorder

    seed = layout.seed if args.seed is None else args.seed
    recorder = None if args.no_record else RerunRecorder(out / "recording.rrd", layout.name, seed)
    if recorder is not None:
        observers.append(recorder)
    run = None
    try:
        run = deploy_network(
            plan, registry, args.seed, observers, out, lambda r: write_report(r, out)
        )
        survey = survey_network(run, sensor, plan.layout.seed) if surveying else None
        if recorder is not None:
            recorder.close()
    except BaseException as exc:  # a bug, a signal, a full disk: write what the run reached
        run = run or getattr(exc, "partial_run", None)
        if run is not None:
            _interrupted_in_survey(run, exc)
            _write_outputs(run, out, args.stationxml, sensor, None)
            if isinstance(exc, Interrupted):
                where = run.error.removeprefix(f"interrupted by {exc.signal_name}")
                exc.detail = f"{where.strip()}; the run so far is in {out}"
        if recorder is not None:
            with suppress(InputError):  # it keeps its last station's checkpoint
                recorder.close()
        raise
    written = _write_outputs(run, out, args.stationxml, sensor, survey)
    if survey is not None and args.waveforms:
        written += write_miniseed(survey, run, sensor, args.waveforms)
    if survey is not None and survey.poorly_coupled:
        print("poorly coupled by the survey's amplitudes: " + ", ".join(survey.poorly_coupled))
    for station in run.stations.values():
        verdict = "ok" if station.ok else f"FAILED ({station.failure})"
        tilt = "—" if station.tilt_deg is None else f"{station.tilt_deg:.2f}°"
        print(f"  {station.name:<14} tilt {tilt:>7}  {verdict}")
    if run.error:
        print(f"fault during the run: {run.error}")
    written += [out / "recording.rrd"] if recorder else []
    print("wrote " + ", ".join(str(p) for p in written))
    return 0 if run.ok else 1


def _interrupted_in_survey(run: NetworkRun, exc: BaseException) -> None:
    """Note in a finished deployment a signal that stopped its self-survey."""
    if run.state == "complete" and isinstance(exc, KeyboardInterrupt):
        run.state = "interrupted"
        run.interrupted_by = getattr(exc, "signal_name", "SIGINT")
        run.error = f"interrupted by {run.interrupted_by} in the self-survey"


def _write_outputs(
    run: NetworkRun,
    out: Path,
    stationxml: Path | None,
    sensor: GeophoneSensor | None,
    survey: SurveyResult | None,
) -> list[Path]:
    """Write the report, the map and (if asked) StationXML, each atomically; return the
    paths."""
    json_path, md_path = write_report(run, out, survey)
    with replacing(out / "map.png") as temporary:
        save_figure(plot_network_map(run), temporary)
    written = [json_path, md_path, out / "map.png"]
    if stationxml and sensor is not None:
        written.append(write_stationxml(run, stationxml, sensor))
    return written


def _progress(total: int):
    """Return an observer that prints each finished step with a count."""

    def show(event) -> None:
        if isinstance(event, StepFinished):
            result = event.result
            verdict = "ok" if result.ok else "FAILED"
            count = (
                f"[{result.index + 1:3d}]"
                if result.index >= total
                else f"[{result.index + 1:3d}/{total}]"
            )
            print(f"  {count} {result.action:<44} {verdict}  {result.message}", flush=True)

    return show
