"""Run a campaign's trials, keep every finished one on disk, sum them up.

Rows go to ``trials.csv`` as they finish (flushed each time), so an interrupted campaign
keeps what it had; run again with the same arguments, it skips the trials already there.
"""

from __future__ import annotations

import csv
import math
import statistics
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from ..experiment.insertion import warm_up
from ..experiment.suite import SuiteSettings, feed_forward_law, soil_truth
from ..soil.parameters import resolve_soil
from .executors import TrialExecutor
from .trials import InsertionTrial, NetworkTrial, run_trial

#: The soil the kernels are warmed up in (any soil exercises the same kernels).
WARM_UP_SOIL = "clay_particles"


def done_trials(path: Path) -> list[dict[str, str]]:
    """Return the rows already in ``trials.csv`` (none if it does not exist)."""
    if not path.is_file():
        return []
    with path.open(newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def run_campaign(
    trials: Sequence[InsertionTrial | NetworkTrial],
    executor: TrialExecutor,
    out: Path,
    progress: Callable[[str, float], None] | None = None,
) -> list[dict[str, Any]]:
    """Run the trials not yet in ``out/trials.csv``; return every row, old and new.

    The control loop's compiled kernels are made ready here first, so the workers load them
    from the cache instead of all compiling them at once on a fresh install."""
    out.mkdir(parents=True, exist_ok=True)
    path = out / "trials.csv"
    old = done_trials(path)
    finished = {_row_key(row) for row in old}
    todo = [t for t in trials if _trial_key(t) not in finished]
    if todo:
        soil = resolve_soil(WARM_UP_SOIL)
        truth = soil_truth(soil, SuiteSettings())
        warm_up(truth, feed_forward_law(soil, truth, SuiteSettings())[0])
    rows: list[dict[str, Any]] = [dict(r) for r in old]
    writer = None
    with path.open("a", newline="", encoding="utf-8") as f:
        for count, row in enumerate(executor.run(run_trial, todo), start=1):
            if writer is None:
                writer = csv.DictWriter(f, list(row))
                if not old:
                    writer.writeheader()
            writer.writerow(row)
            f.flush()
            rows.append(row)
            if progress is not None:
                progress("trials", count / max(len(todo), 1))
    return rows


def _trial_key(trial: InsertionTrial | NetworkTrial) -> tuple[str, str, int]:
    target = getattr(trial, "target_mm", None)
    return trial.controller, "" if target is None else f"{float(target):g}", trial.trial


def _row_key(row: dict[str, Any]) -> tuple[str, str, int]:
    target = row.get("target_mm") or ""
    return row["controller"], f"{float(target):g}" if target else "", int(row["trial"])


def wilson_interval(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Return the Wilson score interval of a success rate (95 % by default)."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def _truthy(value: Any) -> bool:
    return value is True or str(value) == "True"


def _group(row: dict[str, Any]) -> str:
    """Return a row's group: its controller, and its end effector or its target depth."""
    effector = row.get("end_effector")
    if effector:
        return f"{row['controller']}, {effector}"
    target = row.get("target_mm")
    return f"{row['controller']}, {float(target):g} mm" if target else str(row["controller"])


def _spread(values: list[float]) -> str:
    finite = [v for v in values if not math.isnan(v)]
    if not finite:
        return "—"
    return f"{statistics.median(finite):.3g} ({max(finite):.3g})"


def summary_markdown(rows: Sequence[dict[str, Any]], title: str) -> str:
    """Return the campaign's summary: success rates with intervals, distributions.

    Rows are grouped by controller and, for network trials, end effector, for insertion
    trials the target depth; the distributions are medians with the worst case in brackets,
    and the signed insertion errors' range.
    """
    network = any("distance_error_m" in r for r in rows)
    signed = any("signed_error_mm" in r for r in rows)
    header = (
        "| group | trials | succeeded | rate | 95 % interval (Wilson) "
        "| tilt ° median (max) | depth error mm median (max) |"
    )
    rule = "|---|---|---|---|---|---|---|"
    if signed:
        header += " signed error mm min, median, max (+ too deep) |"
        rule += "---|"
    if network:
        header += (
            " distance error m median (max) | true distance error m median (max) "
            "| truly within tolerance | undetected stations | surveyed distances within 2σ |"
        )
        rule += "---|---|---|---|---|"
    lines = [f"# Campaign: {title}", "", f"{len(rows)} trials.", "", header, rule]
    for group in sorted({_group(r) for r in rows}):
        mine = [r for r in rows if _group(r) == group]
        ok = sum(_truthy(r["ok"]) for r in mine)
        low, high = wilson_interval(ok, len(mine))
        line = (
            f"| {group} | {len(mine)} | {ok} | {ok / len(mine):.2f} | {low:.2f}–{high:.2f} "
            f"| {_spread([float(r['tilt_deg']) for r in mine])} "
            f"| {_spread([float(r['depth_error_mm']) for r in mine])} |"
        )
        if signed:
            errors = sorted(float(r["signed_error_mm"]) for r in mine)
            line += f" {errors[0]:+.3f}, {statistics.median(errors):+.3f}, {errors[-1]:+.3f} |"
        if network:
            within = sum(_truthy(r.get("truly_within", False)) for r in mine)
            undetected = sum(int(float(r.get("undetected", 0) or 0)) for r in mine)
            offsets = sum(int(float(r.get("survey_offsets", 0) or 0)) for r in mine)
            within_2 = sum(int(float(r.get("survey_within_2sigma", 0) or 0)) for r in mine)
            two_sigma = f"{within_2} of {offsets}" if offsets else "—"
            line += (
                f" {_spread([float(r['distance_error_m']) for r in mine])} "
                f"| {_spread([float(r['true_distance_error_m']) for r in mine])} "
                f"| {within} of {len(mine)} | {undetected} | {two_sigma} |"
            )
        lines.append(line)
    return "\n".join(lines) + "\n"
