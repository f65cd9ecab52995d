"""The 3 × 3 suite of Sec. 4: every soil with every controller, metrics, traces and figures.

Each soil gets one plant truth, drawn from the seed and the soil's name, shared by its three
controllers so that they meet the same soil. The feed-forward model is the controller's own:
by default the paper's Table 1 constants (``empirical``) where the soil has them, else its
preferred model; ``identified`` first runs the identification of Sec. 3.4 against the same
plant.
"""

from __future__ import annotations

import csv
import zlib
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from ..control import FEED_FORWARD_CONTROLLERS
from ..control.impedance import ImpedanceGains
from ..soil.empirical import EmpiricalModel
from ..soil.models import build_model
from ..soil.parameters import Soil
from ..soil.plant_truth import PlantTruth
from ..soil.tabulated import TabulatedForce
from ..soil.truth import Mismatch, controller_model_name, plant_truth
from .identify import identify
from .insertion import CONTROLLERS, InsertionResult, InsertionSettings, run_insertion

METRIC_COLUMNS = (
    "soil",
    "controller",
    "target_mm",
    "stiffness_n_m",
    "steady_state_error_mm",
    "signed_error_mm",
    "max_tracking_error_mm",
    "depth_reached_mm",
    "peak_force_n",
    "mean_force_n",
    "mean_spring_force_n",
    "peak_housing_force_n",
    "max_lateral_mm",
)
#: The suite's insertion targets, m: short of full depth, where an over-pushing feed-forward
#: shows, and the paper's full 90 mm, where the housing stops it.
DEFAULT_TARGETS_M = (0.07, 0.09)


@dataclass(frozen=True)
class SuiteSettings:
    """What to run: controllers, the plant's truth and mismatch, the feed-forward model."""

    controllers: tuple[str, ...] = CONTROLLERS
    truth: str = "default"
    mismatch: float = 0.2
    ff_model: str = "default"
    seed: int = 0
    insertion: InsertionSettings = field(default_factory=InsertionSettings)
    targets_m: tuple[float, ...] = DEFAULT_TARGETS_M
    #: Vertical stiffnesses K_z of the impedance controllers, N/m (a sweep when several;
    #: the stiff controller has none and runs once).
    stiffnesses_n_m: tuple[float, ...] = (1000.0,)


@dataclass(frozen=True)
class SuiteRun:
    """One soil-controller pair."""

    soil: str
    truth: PlantTruth
    feed_forward: str
    result: InsertionResult
    target_m: float
    stiffness_n_m: float | None = None  # K_z of an impedance controller, N/m


def soil_truth(soil: Soil, settings: SuiteSettings) -> PlantTruth:
    """Return the plant for ``soil``: the same for every controller of one seed."""
    rng = np.random.default_rng([settings.seed, zlib.crc32(soil.name.encode())])
    return plant_truth(soil, settings.truth, Mismatch.draw(settings.mismatch, rng))


def feed_forward_law(
    soil: Soil, truth: PlantTruth, settings: SuiteSettings
) -> tuple[TabulatedForce, str]:
    """Return the controller's feed-forward law and a description of it."""
    if settings.ff_model == "identified":
        found = identify(truth, seed=settings.seed)
        model = EmpiricalModel(found.fit.parameters)
        text = f"identified C1 = {found.fit.c1_n_m2:.1f} N/m², C2 = {found.fit.c2_n_m:.2f} N/m"
        return TabulatedForce.from_model(model), text
    name = settings.ff_model
    if name == "default":
        name = controller_model_name(soil)
    model = build_model(name, soil)
    return TabulatedForce.from_model(model), f"{name} model of {soil.name}"


def run_suite(
    soils: Sequence[Soil],
    settings: SuiteSettings,
    progress: Callable[[str, float], None] | None = None,
) -> list[SuiteRun]:
    """Run every controller on every soil to every target depth."""
    runs = []
    cases = [
        (t, c, None if c == "state_space" else k)
        for t in settings.targets_m
        for c in settings.controllers
        for k in (settings.stiffnesses_n_m[:1] if c == "state_space" else settings.stiffnesses_n_m)
    ]
    total = len(soils) * len(cases)
    for i, soil in enumerate(soils):
        truth = soil_truth(soil, settings)
        law, law_text = feed_forward_law(soil, truth, settings)
        for j, (target, controller, stiffness) in enumerate(cases):
            done = i * len(cases) + j
            label = f"{soil.name}/{controller}/{1000 * target:.0f} mm"
            gains = None
            if stiffness is not None:
                gains = ImpedanceGains(translational_n_m=(1000.0, 1000.0, stiffness))

            def report(fraction: float, label: str = label, done: int = done) -> None:
                if progress is not None:
                    progress(label, (done + fraction) / total)

            result = run_insertion(
                controller,
                truth,
                law if controller in FEED_FORWARD_CONTROLLERS else None,
                replace(settings.insertion, depth_m=target),
                on_step=report,
                gains=gains,
            )
            runs.append(SuiteRun(soil.name, truth, law_text, result, target, stiffness))
    if progress is not None:
        progress("done", 1.0)
    return runs


def metric_rows(runs: Sequence[SuiteRun]) -> list[dict[str, object]]:
    """Return one ``metrics.csv`` row per run."""
    return [
        {
            "soil": run.soil,
            "controller": run.result.controller,
            "target_mm": round(1000 * run.target_m, 1),
            "stiffness_n_m": "" if run.stiffness_n_m is None else run.stiffness_n_m,
            **asdict(run.result.metrics),
        }
        for run in runs
    ]


def write_outputs(runs: Sequence[SuiteRun], out: Path) -> list[Path]:
    """Write ``metrics.csv`` and ``traces/SOIL_CONTROLLER.csv``; return the paths."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "traces").mkdir(exist_ok=True)
    metrics = out / "metrics.csv"
    with metrics.open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, METRIC_COLUMNS)
        writer.writeheader()
        for row in metric_rows(runs):
            writer.writerow({k: f"{v:.4f}" if isinstance(v, float) else v for k, v in row.items()})
    paths = [metrics]
    for run in runs:
        target = f"{1000 * run.target_m:.0f}mm"
        stiffness = "" if run.stiffness_n_m is None else f"_K{run.stiffness_n_m:g}"
        name = f"{run.soil}_{run.result.controller}_{target}{stiffness}.csv"
        path = out / "traces" / name
        columns = run.result.trace.columns()
        with path.open("w", newline="", encoding="utf-8") as f:
            f.write(f"# soil: {run.soil}\n# controller: {run.result.controller}\n")
            f.write(f"# target_m: {run.target_m}\n")
            f.write(f"# plant: {run.truth.description}\n# feed_forward: {run.feed_forward}\n")
            writer = csv.writer(f)
            writer.writerow(columns)
            writer.writerows(
                [f"{v:.6g}" for v in row] for row in zip(*columns.values(), strict=True)
            )
        paths.append(path)
    return paths


def format_table(runs: Sequence[SuiteRun]) -> str:
    """Return the metrics as an aligned text table."""
    headers = (
        "soil",
        "controller",
        "target mm",
        "K_z N/m",
        "|err| mm",
        "err mm",
        "max err mm",
        "depth mm",
        "peak N",
        "mean N",
        "spring N",
        "housing N",
        "lateral mm",
    )
    lines = ["".join(f"{h:<18}" if k < 2 else f"{h:>11}" for k, h in enumerate(headers))]
    for row in metric_rows(runs):
        values = list(row.values())
        text = f"{values[0]:<18}{values[1]:<18}"
        text += "".join(f"{v:11.3f}" if isinstance(v, float) else f"{v!s:>11}" for v in values[2:])
        lines.append(text)
    return "\n".join(lines)
