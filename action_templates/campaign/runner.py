"""Run a campaign's trials, keep every finished one on disk, sum them up.

A campaign folder holds ``campaign.json`` (what the campaign is, see :mod:`.identity`) and
``trials.csv``, a row per finished trial, appended as each finishes; a run locks the folder.
An interrupted campaign keeps what it had; run again with the same arguments, it skips the
trials already there. A row cut short (the process killed while writing it) or otherwise
malformed is dropped from the file on resume, and its trial runs again."""

from __future__ import annotations

import csv
import io
import math
import statistics
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from ..execution.outputs import OutputFolder, write_text
from ..experiment.insertion import warm_up
from ..experiment.suite import SuiteSettings, feed_forward_law, soil_truth
from ..soil.parameters import resolve_soil
from .executors import TrialExecutor
from .identity import campaign_identity, record_campaign
from .trials import InsertionTrial, NetworkTrial, run_trial

#: The soil the kernels are warmed up in (any soil exercises the same kernels).
WARM_UP_SOIL = "clay_particles"
TRIALS_FILE = "trials.csv"
#: The columns every row has (the header must name them).
KEY_COLUMNS = ("trial", "controller", "ok")


def _csv_line(header: Sequence[str], row: dict[str, Any]) -> str:
    buffer = io.StringIO()
    csv.DictWriter(buffer, header, restval="").writerow(row)
    return buffer.getvalue()


def _write_rows(path: Path, header: Sequence[str], rows: Sequence[dict[str, Any]]) -> None:
    """Write the whole file at once, atomically (rows lacking a column get it empty)."""
    lines = [
        _csv_line(header, dict(zip(header, header, strict=True))),
        *(_csv_line(header, row) for row in rows),
    ]
    write_text(path, "".join(lines))


def _complete(row: dict[str, str]) -> bool:
    """Return whether a row read back is whole: its key parses, its verdict is a verdict."""
    try:
        int(row["trial"])
        float(row.get("target_mm") or 0.0)
    except ValueError:
        return False
    return bool(row["controller"]) and row["ok"] in ("True", "False")


def kept_rows(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    """Return the header and whole rows of ``trials.csv`` (none if it does not exist).

    A last row without its line end (torn by a kill), a row of the wrong width, one whose
    key or verdict does not parse or that repeats a trial is dropped, and the file is
    rewritten without it, so that its trial runs again and the next row starts on a line of
    its own."""
    if not path.is_file():
        return [], []
    lines = path.read_text(encoding="utf-8", errors="replace").splitlines(keepends=True)
    header = next(csv.reader(lines[:1]), [])
    if not lines or not lines[0].endswith("\n") or not set(KEY_COLUMNS) <= set(header):
        path.unlink()  # no whole header: no row can be read
        return [], []
    rows: list[dict[str, str]] = []
    seen: set[tuple[str, str, int]] = set()
    for line in lines[1:]:
        cells = next(csv.reader([line]), [])
        row = dict(zip(header, cells, strict=False))
        whole = line.endswith("\n") and len(cells) == len(header) and _complete(row)
        if whole and _row_key(row) not in seen:
            seen.add(_row_key(row))
            rows.append(row)
    if len(rows) != len(lines) - 1:
        _write_rows(path, header, rows)
    return header, rows


def run_campaign(
    trials: Sequence[InsertionTrial | NetworkTrial],
    executor: TrialExecutor,
    out: Path,
    progress: Callable[[str, float], None] | None = None,
    identity: dict[str, Any] | None = None,
) -> list[dict[str, Any]]:
    """Run the trials not yet in ``out/trials.csv``; return every row, old and new.

    ``out`` must be new, empty or this campaign's own folder, and no other run may be
    writing into it (``InputError`` otherwise). ``identity`` is the trials'
    :func:`~.identity.campaign_identity`, if the caller has it already (it hashes the soil
    or layout file)."""
    identity = campaign_identity(trials) if identity is None else identity
    with OutputFolder(out, force=True):  # locked while the record is written, the trials run
        record_campaign(out, identity)
        return _run_trials(trials, executor, out / TRIALS_FILE, progress)


def _run_trials(
    trials: Sequence[InsertionTrial | NetworkTrial],
    executor: TrialExecutor,
    path: Path,
    progress: Callable[[str, float], None] | None,
) -> list[dict[str, Any]]:
    """Run the trials not in ``path`` yet, appending their rows; return every row.

    The control loop's compiled kernels are made ready here first, so the workers load them
    from the cache instead of all compiling them at once on a fresh install."""
    header, old = kept_rows(path)
    finished = {_row_key(row) for row in old}
    todo = [t for t in trials if _trial_key(t) not in finished]
    if todo:
        soil = resolve_soil(WARM_UP_SOIL)
        truth = soil_truth(soil, SuiteSettings())
        warm_up(truth, feed_forward_law(soil, truth, SuiteSettings())[0])
    rows: list[dict[str, Any]] = [dict(r) for r in old]
    for count, row in enumerate(executor.run(run_trial, todo), start=1):
        rows.append(row)
        missing = [key for key in row if key not in header]
        if missing:  # a new file, or columns the old rows lack: write it whole
            header = [*header, *missing]
            _write_rows(path, header, rows)
        else:
            with path.open("a", newline="", encoding="utf-8") as f:
                f.write(_csv_line(header, row))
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


def _number(value: Any) -> float:
    """Return a cell as a number; NaN for an empty, missing or unreadable one."""
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _count(value: Any) -> int:
    """Return a cell as a count; 0 for an empty, missing or unreadable one."""
    number = _number(value)
    return int(number) if math.isfinite(number) else 0


def _group(row: dict[str, Any]) -> str:
    """Return a row's group: its controller, and its end effector or its target depth."""
    effector = row.get("end_effector")
    if effector:
        return f"{row['controller']}, {effector}"
    target = _number(row.get("target_mm"))
    return (
        f"{row['controller']}, {target:g} mm" if math.isfinite(target) else str(row["controller"])
    )


def _spread(values: list[float]) -> str:
    finite = [v for v in values if math.isfinite(v)]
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
            f"| {_spread([_number(r.get('tilt_deg')) for r in mine])} "
            f"| {_spread([_number(r.get('depth_error_mm')) for r in mine])} |"
        )
        if signed:
            errors = sorted(
                e for r in mine if math.isfinite(e := _number(r.get("signed_error_mm")))
            )
            line += (
                f" {errors[0]:+.3f}, {statistics.median(errors):+.3f}, {errors[-1]:+.3f} |"
                if errors
                else " — |"
            )
        if network:
            within = sum(_truthy(r.get("truly_within", False)) for r in mine)
            undetected = sum(_count(r.get("undetected")) for r in mine)
            offsets = sum(_count(r.get("survey_offsets")) for r in mine)
            within_2 = sum(_count(r.get("survey_within_2sigma")) for r in mine)
            two_sigma = f"{within_2} of {offsets}" if offsets else "—"
            line += (
                f" {_spread([_number(r.get('distance_error_m')) for r in mine])} "
                f"| {_spread([_number(r.get('true_distance_error_m')) for r in mine])} "
                f"| {within} of {len(mine)} | {undetected} | {two_sigma} |"
            )
        lines.append(line)
    return "\n".join(lines) + "\n"
