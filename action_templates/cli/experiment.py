"""``action-templates experiment`` and ``identify``: the paper's Sec. 4 and Sec. 3.4."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..control.registry import SHIPPED, controller_kind
from ..description.robot import default_robot_name
from ..errors import InputError
from ..execution.interrupts import Interrupted, interruptible
from ..experiment import DEFAULT_VELOCITIES_M_S
from ..experiment.identify import identify
from ..experiment.insertion import InsertionSettings
from ..experiment.suite import (
    DEFAULT_TARGETS_M,
    SuiteRun,
    SuiteSettings,
    format_summary,
    format_table,
    metric_rows,
    run_suite,
    soil_truth,
    write_outputs,
    write_summary,
)
from ..files.outputs import save_figure, staged, write_text
from ..plots import (
    TracePanel,
    plot_depth_tracking,
    plot_packings,
    plot_soil_forces,
    plot_stiffness_sweep,
)
from ..progress import ProgressBar
from ..soil.feme import SPIKE_LENGTH_M
from ..soil.models import MODEL_BUILDERS
from ..soil.parameters import PAPER_SOILS, Soil, resolve_soil
from ..soil.truth import TRUTH_BUILDERS
from .common import (
    EMPIRICAL_FILE,
    add_controllers_option,
    add_out,
    add_robot_option,
    check_controllers,
    chosen_robot,
    output_folder,
    plural,
    progress_bar,
    resolve_soils,
    say,
    verdict,
)

TRUTH_CHOICES = ("default", *TRUTH_BUILDERS)
#: The recording ``experiment --record`` writes into its --out folder.
RECORDING = "recording.rrd"
#: The soil-file block ``identify --out DIR`` writes.


def _add_plant_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_option(parser, f"the default robot ({default_robot_name()})")
    parser.add_argument("--seed", type=int, default=0, help="seed of the plant's mismatch (0)")
    parser.add_argument(
        "--mismatch",
        type=float,
        default=0.2,
        metavar="FRACTION",
        help="the plant's constants differ from the soil file's by up to ± this (0.2)",
    )
    parser.add_argument(
        "--truth",
        choices=TRUTH_CHOICES,
        default="default",
        help="the law the simulated soil obeys (default: the DEM trace for basalt, C1/C2 else)",
    )


def register(commands: argparse._SubParsersAction) -> None:
    """Add the ``experiment`` and ``identify`` commands."""
    experiment = commands.add_parser(
        "experiment",
        description=(
            "Insert the geophone dummy with the simulated arm (--robot) into each soil with each "
            "controller: a straight line down at an average 38 mm/s to full spike depth, then "
            "hold. Writes DIR/metrics.csv, DIR/traces/, DIR/fig6.png and DIR/fig7.png. Ctrl-C "
            "(SIGTERM) writes the soils finished so far and exits 130 (143). Progress and the "
            "time left go to stderr."
        ),
    )
    experiment.add_argument(
        "--soil",
        action="append",
        metavar="SOIL",
        help="a soil file or a shipped name, repeatable (default: the paper's three)",
    )
    add_controllers_option(experiment, list(SHIPPED))
    add_out(
        experiment,
        "metrics.csv, traces/, fig6.png, fig7.png (stiffness.png, summary.csv, packings.png, "
        f"{RECORDING} when asked)",
        default="out/experiment",
        outputs=lambda args: {
            "metrics.csv": True,
            "traces/": True,
            "fig6.png": True,
            "fig7.png": True,
            "stiffness.png": len(args.stiffness_n_m) > 1,
            "summary.csv": args.packings > 1,
            "packings.png": args.packings > 1,
            RECORDING: bool(args.record),
        },
    )
    experiment.set_defaults(out=Path("out/experiment"))
    experiment.add_argument(
        "--ff-model",
        choices=("default", *MODEL_BUILDERS, "identified"),
        default="default",
        help="the feed-forward's soil model (default: Table 1's C1, C2, else the preferred)",
    )
    experiment.add_argument(
        "--depth-mm",
        nargs="+",
        type=float,
        default=[1000 * d for d in DEFAULT_TARGETS_M],
        metavar="MM",
        help="insertion targets below the surface, mm, each ≤ the 90 mm spike (70 90)",
    )
    experiment.add_argument(
        "--stiffness-n-m",
        nargs="+",
        type=float,
        default=[1000.0],
        metavar="K",
        help="the impedance controllers' vertical stiffness K_z, N/m; several make a sweep and "
        "DIR/stiffness.png (1000)",
    )
    experiment.add_argument(
        "--packings",
        type=int,
        default=1,
        metavar="N",
        help="plants per soil: N packings of a DEM ensemble in turn (8: basalt's each once), "
        "N grain textures of a fine soil; writes DIR/summary.csv (median, 90th percentile) "
        "and DIR/packings.png (1)",
    )
    experiment.add_argument(
        "--record",
        action="store_true",
        help=f"also write every trial's trace as a rerun recording, DIR/{RECORDING} (open "
        f"with 'rerun DIR/{RECORDING}')",
    )
    _add_plant_arguments(experiment)
    experiment.set_defaults(run=run_experiment)

    ident = commands.add_parser(
        "identify",
        description=(
            "Insert with the stiff state-space controller at several speeds, record the "
            "vertical force against the measured depth and fit f = C1 d² + C2 d. The result "
            "is printed beside the simulated plant's own constants and written as a "
            "soil-file block."
        ),
    )
    ident.add_argument(
        "--soil", required=True, metavar="SOIL", help="a soil file or a shipped name"
    )
    ident.add_argument(
        "--velocities",
        nargs="+",
        type=float,
        default=[v * 1000 for v in DEFAULT_VELOCITIES_M_S],
        metavar="MM_S",
        help="insertion speeds in mm/s (19 38 57)",
    )
    ident.add_argument(
        "--noise",
        type=float,
        default=None,
        metavar="N",
        help="force-sensor noise σ in N (default: a deployment's sensor, sim/force_sensor.py)",
    )
    add_out(
        ident,
        f"{EMPIRICAL_FILE} (the identified soil-file block)",
        outputs=lambda args: {EMPIRICAL_FILE: True},
    )
    _add_plant_arguments(ident)
    ident.set_defaults(run=run_identify)


def _check_mismatch(value: float) -> None:
    if not 0.0 <= value < 1.0:
        raise InputError("--mismatch", None, "mismatch", f"must lie in [0, 1), got {value}")


def run_experiment(args: argparse.Namespace) -> int:
    """Run the suite, write its outputs and print the table; a signal writes the soils
    finished so far."""
    _check_mismatch(args.mismatch)
    if min(args.stiffness_n_m) <= 0:
        raise InputError("--stiffness-n-m", None, "stiffness", "stiffnesses must be positive")
    if not all(0 < d <= 1000 * SPIKE_LENGTH_M for d in args.depth_mm):
        raise InputError(
            "--depth-mm", None, "depth_mm", f"targets must lie in (0, 90] mm, got {args.depth_mm}"
        )
    if args.packings < 1:
        raise InputError("--packings", None, "packings", f"must be at least 1, got {args.packings}")
    soils = resolve_soils(args.soil, PAPER_SOILS)
    settings = SuiteSettings(
        controllers=check_controllers(args.controllers),
        truth=args.truth,
        mismatch=args.mismatch,
        ff_model=args.ff_model,
        seed=args.seed,
        targets_m=tuple(d / 1000.0 for d in args.depth_mm),
        stiffnesses_n_m=tuple(args.stiffness_n_m),
        plants=args.packings,
        insertion=InsertionSettings(robot=chosen_robot(args)),
    )
    args.record = args.out / RECORDING if args.record else None
    with output_folder(args):
        runs: list[SuiteRun] = []
        bar = progress_bar("experiment")
        with interruptible():
            try:
                with bar.running():
                    for k, soil in enumerate(soils):  # soil by soil: a signal keeps those done
                        runs += run_suite([soil], settings, _overall(bar, k, len(soils)))
            except Interrupted as exc:
                finished = [soil for soil in soils if any(r.soil == soil.name for r in runs)]
                if runs:
                    _write_experiment(runs, finished, settings, args)
                names = ", ".join(soil.name for soil in finished)
                exc.detail = f"after {len(finished)} of {len(soils)} soils" + (
                    f" ({names}); their trials are in {args.out}" if runs else ""
                )
                raise
            _write_experiment(runs, soils, settings, args)
    verdict(
        f"experiment: {plural(len(runs), 'insertion')} in {plural(len(soils), 'soil')} ({args.out})"
    )
    return 0


def _overall(bar: ProgressBar, k: int, soils: int):
    """Return the progress callback of the ``k``-th of ``soils`` soils: its fraction of the
    whole suite on one bar (its own ``done`` left to the caller)."""

    def report(phase: str, fraction: float) -> None:
        if phase != "done":
            bar(phase, (k + fraction) / soils)

    return report


def _write_experiment(
    runs: list[SuiteRun], soils: list[Soil], settings: SuiteSettings, args: argparse.Namespace
) -> None:
    """Write metrics, traces, figures (and the recording) of ``runs``; print the tables."""
    with staged(args.out) as folder:
        paths = write_outputs(runs, folder)
        panels = []
        full = max(settings.targets_m)  # the figures show the paper's full-depth insertion
        shown = 1000.0 if 1000.0 in settings.stiffnesses_n_m else settings.stiffnesses_n_m[0]
        for soil in soils:
            mine = [
                run
                for run in runs
                if run.soil == soil.name
                and run.plant == 0
                and run.target_m == full
                and run.stiffness_n_m in (None, shown)
            ]
            first = mine[0].result.trace
            names = {r.result.controller for r in mine}
            fed = {name for name in names if controller_kind(name).takes_soil_law}
            forced = [r for r in mine if r.result.controller in {"state_space", *fed}]
            panels.append(
                TracePanel(
                    soil.name,
                    {r.result.controller: r.result.trace.time_s for r in mine},
                    first.desired_depth_m,
                    first.time_s,
                    {r.result.controller: r.result.trace.measured_depth_m for r in mine},
                    {r.result.controller: r.result.trace.soil_force_n for r in forced},
                    {
                        r.result.controller: r.result.trace.soil_force_n
                        + r.result.trace.housing_force_n
                        + r.result.trace.feed_forward_n
                        for r in mine
                        if r.result.controller in fed
                    },
                    {r.result.controller: r.result.trace.housing_force_n for r in forced},
                )
            )
        save_figure(plot_depth_tracking(panels), folder / "fig6.png")
        save_figure(plot_soil_forces(panels), folder / "fig7.png")
        if len(settings.stiffnesses_n_m) > 1:
            save_figure(plot_stiffness_sweep(metric_rows(runs)), folder / "stiffness.png")
        if settings.plants > 1:
            write_summary(runs, folder / "summary.csv")
            save_figure(plot_packings(metric_rows(runs)), folder / "packings.png")
    if len(settings.stiffnesses_n_m) > 1:
        say(f"wrote {args.out / 'stiffness.png'}")
    for run in runs:
        if (run.result.controller, run.target_m) == (runs[0].result.controller, runs[0].target_m):
            say(f"{run.soil} plant {run.plant}: {run.truth.description}")
    feed_forwards = {run.soil: run.feed_forward for run in runs}
    say("; ".join(f"{soil}: feed-forward {text}" for soil, text in feed_forwards.items()))
    say(format_table(runs))
    traces = len(paths) - 1
    say(f"wrote {args.out / paths[0].name}, {traces} traces, fig6.png, fig7.png in {args.out}")
    if settings.plants > 1:
        say(format_summary(runs))
        say(f"wrote {args.out / 'summary.csv'} and {args.out / 'packings.png'}")
    if args.record:
        # rerun takes 0.4 s to import: only a run that records pays it.
        from ..recording.rerun_recorder import RerunRecorder

        with RerunRecorder(args.record, "experiment") as recorder:
            for run in runs:
                label = f"{run.soil}/{run.result.controller}/{1000 * run.target_m:.0f}mm"
                recorder.log_trace(label, run.result.trace.columns())
        say(f"wrote {args.record}")


def run_identify(args: argparse.Namespace) -> int:
    """Identify C1, C2 against the simulated plant and compare with its truth."""
    _check_mismatch(args.mismatch)
    if min(args.velocities) <= 0 or (args.noise is not None and args.noise < 0):
        raise InputError("(arguments)", None, "velocities", "speeds must be > 0, noise ≥ 0")
    soil = resolve_soil(args.soil)
    with output_folder(args):
        settings = SuiteSettings(truth=args.truth, mismatch=args.mismatch, seed=args.seed)
        truth = soil_truth(soil, settings)
        with progress_bar(f"identify {soil.name}").running() as bar:
            found = identify(
                truth,
                [v / 1000.0 for v in args.velocities],
                force_noise_n=args.noise,
                seed=args.seed,
                progress=bar,
                base=InsertionSettings(robot=chosen_robot(args)),
            )
        fit = found.fit
        say(f"plant: {truth.description}")
        speeds = ", ".join(f"{v:g}" for v in args.velocities)
        say(f"identified from {fit.samples} samples at {speeds} mm/s")
        if truth.constants is not None:
            c1, c2 = truth.constants.c1_n_m2, truth.constants.c2_n_m
            say(
                f"error against the plant: C1 {100 * (fit.c1_n_m2 / c1 - 1):+.1f} %, "
                f"C2 {100 * (fit.c2_n_m / c2 - 1):+.1f} %"
            )
        block = fit.yaml_block()
        say(block, end="")
        if args.out:
            say(f"wrote {write_text(args.out / EMPIRICAL_FILE, block)}")
    verdict(f"C1 = {fit.c1_n_m2:.4g} N/m², C2 = {fit.c2_n_m:.4g} N/m, R² = {fit.r_squared:.4f}")
    return 0
