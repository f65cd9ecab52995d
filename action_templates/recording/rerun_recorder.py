"""Record a run to a rerun ``.rrd`` file, as an observer of its typed events.

Nothing else in the package calls rerun. The recorder is made from a path alone and learns
everything from the events: a network's plan brings the terrain as a mesh, the lander,
sources, planned stations and the route (static); every step's status goes to a text log on
the ``sim_time`` timeline; the 1 kHz signals a step sampled (decimated) are sent as columns
(desired and measured spike depth, soil force, feed-forward force); after each step the
arm's links and every geophone; the rover's base after each drive; the tilt read after each
release; camera images a step took; each finished station as built, with its source-receiver
lines and tilt. A blueprint lays it out: the 3-D scene beside the time series and the log.
Open it with ``rerun FILE.rrd``. Any run can be recorded: a network, one geophone, or the
insertion experiment (:meth:`RerunRecorder.log_trace`).

The stream goes to a segment file beside the recording (``.NAME-part-*.rrd``). After each
finished station, and at the end, the segment is closed (with its footer) and merged into
the recording, which is replaced atomically: the recording always verifies and holds
everything up to the last station finished, even after a run killed outright (which leaves
its last, unfinished segment beside it).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import RrdReader

from ..errors import InputError
from ..execution.events import (
    Event,
    PlanReady,
    RunDone,
    Samples,
    StationDone,
    StepFinished,
    StepStarted,
)
from ..execution.outputs import replacing

TIMELINE = "sim_time"
APPLICATION = "action-templates"


def blueprint() -> rrb.Blueprint:
    """Return the layout of the viewer for a deployment."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(name="site", origin="/world"),
            rrb.Vertical(
                rrb.TimeSeriesView(name="spike depth", origin="/insertion/depth"),
                rrb.TimeSeriesView(name="forces", origin="/insertion/force"),
                rrb.TimeSeriesView(name="tilt after release", origin="/insertion/tilt"),
                rrb.TextLogView(name="plan and steps", origin="/log"),
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


class RerunRecorder:
    """Writes what a run does to an .rrd file; call it with each event, then ``close()``."""

    def __init__(self, path: Path, recording_id: str | None = None) -> None:
        self.path = Path(path)
        self.stream = rr.RecordingStream(APPLICATION, recording_id=recording_id)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._part = self._new_part()
        self._parts: list[Path] = []  # closed segments not yet merged into the recording
        self._merged = False  # whether the file at ``path`` is this recorder's
        self.failed = False  # whether writing the file failed (a full disk)
        self.stream.save(str(self._part))
        self.stream_id = self.stream.get_recording_id()
        self.plan = None
        self._built: dict[str, tuple[list[float], str, bool]] = {}

    def __enter__(self) -> RerunRecorder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __call__(self, event: Event) -> None:
        """Observe one event (none once the file could not be written)."""
        if self.failed:
            return
        self.stream.set_time(TIMELINE, duration=event.time_s)
        if isinstance(event, PlanReady):
            self._plan_ready(event)
        elif isinstance(event, StepStarted):
            self.stream.log("log", rr.TextLog(f"start {event.action}", level="DEBUG"))
        elif isinstance(event, StepFinished):
            self._step_finished(event)
        elif isinstance(event, Samples):
            self._log_series(event.series)
        elif isinstance(event, StationDone):
            self._station_done(event.station)
            self.checkpoint()
        elif isinstance(event, RunDone):
            text = f"done: ok = {event.ok}" + (f" ({event.error})" if event.error else "")
            self.stream.log("log", rr.TextLog(text, level="INFO" if event.ok else "WARN"))
            self._flush()

    def _plan_ready(self, event: PlanReady) -> None:
        self.stream.log(
            "log", rr.TextLog(f"plan: {len(event.steps)} steps", level="INFO"), static=True
        )
        if getattr(event.plan, "terrain", None) is not None:
            self.plan = event.plan
            self._log_world(event.plan)

    def _log_world(self, plan) -> None:
        log = self.stream
        terrain = plan.terrain
        step = max(1, round(0.5 / terrain.dx))  # a mesh of at most every 0.5 m
        xs, ys = terrain.x[::step], terrain.y[::step]
        heights = terrain.heights[::step, ::step]
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        vertices = np.column_stack([gx.ravel(), gy.ravel(), heights.ravel()])
        nx, ny = len(xs), len(ys)
        index = np.arange(nx * ny).reshape(nx, ny)
        a, b = index[:-1, :-1].ravel(), index[1:, :-1].ravel()
        c, d = index[1:, 1:].ravel(), index[:-1, 1:].ravel()
        triangles = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
        shade = np.clip(0.55 + 2.0 * (heights.ravel() - heights.mean()), 0.2, 0.9)
        colors = (np.column_stack([shade, shade, shade * 0.95]) * 255).astype(np.uint8)
        log.log(
            "world/terrain",
            rr.Mesh3D(vertex_positions=vertices, triangle_indices=triangles, vertex_colors=colors),
            static=True,
        )
        layout = plan.layout
        lander = (*layout.lander, float(terrain.height(*layout.lander)))
        log.log(
            "world/lander",
            rr.Boxes3D(centers=[lander], half_sizes=[[0.8, 0.8, 0.6]], colors=[[200, 200, 200]]),
            static=True,
        )
        sources = [(*s.position, float(terrain.height(*s.position)) + 0.1) for s in layout.sources]
        log.log(
            "world/sources",
            rr.Points3D(
                sources, radii=0.25, colors=[[230, 60, 40]], labels=[s.name for s in layout.sources]
            ),
            static=True,
        )
        planned = [(*r.site, float(terrain.height(*r.site)) + 0.05) for r in plan.receivers]
        log.log(
            "world/planned",
            rr.Points3D(
                planned, radii=0.15, colors=[[255, 165, 0]], labels=[r.name for r in plan.receivers]
            ),
            static=True,
        )
        for i, leg in enumerate(plan.legs):
            path = [(x, y, float(terrain.height(x, y)) + 0.1) for x, y in leg.path]
            log.log(
                f"world/route/{i}", rr.LineStrips3D([path], colors=[[40, 120, 230]]), static=True
            )

    def _step_finished(self, event: StepFinished) -> None:
        result = event.result
        level = "INFO" if result.ok else "ERROR"
        failed = f" — failed: {'; '.join(result.failed)}" if result.failed else ""
        self.stream.log(
            "log", rr.TextLog(f"{result.action}: {result.message}{failed}", level=level)
        )
        self._log_robot(event.snapshot)
        m = result.measurements
        if "base_x_m" in m:
            ground = self.plan.terrain.height(m["base_x_m"], m["base_y_m"]) if self.plan else 0.0
            half_turn = m["base_yaw_rad"] / 2
            self.stream.log(
                "world/rover",
                rr.Boxes3D(
                    centers=[[m["base_x_m"], m["base_y_m"], float(ground) + 0.3]],
                    half_sizes=[[0.6, 0.4, 0.25]],
                    quaternions=[[0.0, 0.0, np.sin(half_turn), np.cos(half_turn)]],
                    colors=[[90, 160, 90]],
                ),
            )
        if "tilt_deg" in m:
            self.stream.log("insertion/tilt/imu_deg", rr.Scalars(m["tilt_deg"]))
            if "true_tilt_deg" in m:
                self.stream.log("insertion/tilt/true_deg", rr.Scalars(m["true_tilt_deg"]))
        for file in result.files:
            if str(file).endswith((".png", ".jpg", ".jpeg")):
                self.stream.log(f"images/{Path(file).stem}", rr.EncodedImage(path=file))

    def _log_robot(self, snapshot) -> None:
        """Log the arm as a chain of its links and every geophone as its spike and housing."""
        if not snapshot:
            return
        arm = [list(map(float, p)) for p in snapshot["arm"]]
        self.stream.log("world/arm", rr.LineStrips3D([arm], colors=[[250, 140, 30]], radii=0.03))
        spikes, housings, names = [], [], []
        for name, (tip, top) in snapshot["geophones"].items():
            spikes.append([list(map(float, tip)), list(map(float, top))])
            housings.append(list(map(float, top)))
            names.append(name)
        if spikes:
            self.stream.log(
                "world/geophones/spikes",
                rr.LineStrips3D(spikes, colors=[[160, 160, 170]], radii=0.004),
            )
            self.stream.log(
                "world/geophones/housings",
                rr.Points3D(housings, radii=0.03, colors=[[240, 130, 20]], labels=names),
            )

    def _log_series(self, series) -> None:
        times = rr.TimeColumn(TIMELINE, duration=np.asarray(series["time_s"], dtype=float))
        for path, key in SERIES_PATHS:
            if key not in series:
                continue
            values = np.asarray(series[key], dtype=float)
            self.stream.send_columns(
                path, indexes=[times], columns=rr.Scalars.columns(scalars=values)
            )

    def log_trace(self, label: str, columns: dict[str, np.ndarray]) -> None:
        """Log one insertion trial's trace (``time_s`` and the insertion's signals) under
        ``label``, for the experiment."""
        times = rr.TimeColumn(TIMELINE, duration=np.asarray(columns["time_s"], dtype=float))
        for key, values in columns.items():
            if key == "time_s":
                continue
            kind = "depth" if key.endswith("depth_m") else "force"
            self.stream.send_columns(
                f"insertion/{kind}/{label}/{key}",
                indexes=[times],
                columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float)),
            )

    def _station_done(self, station) -> None:
        """Log every finished station as built, with its source-receiver lines."""
        if station.as_built_xyz is None:
            return
        tilt = "—" if station.tilt_deg is None else f"{station.tilt_deg:.1f}°"
        self._built[station.name] = (
            list(station.as_built_xyz),
            f"{station.name} {tilt}",
            station.ok,
        )
        built = [p for p, _, _ in self._built.values()]
        self.stream.log(
            "world/as_built",
            rr.Points3D(
                built,
                radii=0.12,
                colors=[
                    [40, 200, 80] if ok else [230, 40, 40] for _, _, ok in self._built.values()
                ],
                labels=[label for _, label, _ in self._built.values()],
            ),
            static=True,
        )
        if self.plan is not None:
            lines = []
            for source in self.plan.layout.sources:
                z = float(self.plan.terrain.height(*source.position)) + 0.1
                lines += [[(*source.position, z), p] for p in built]
            self.stream.log(
                "world/source_receiver",
                rr.LineStrips3D(lines, colors=[[230, 60, 40, 120]]),
                static=True,
            )

    def _new_part(self) -> Path:
        """Return a fresh segment file's path beside the recording."""
        fd, name = tempfile.mkstemp(
            dir=self.path.parent, prefix=f".{self.path.stem}-part-", suffix=".rrd"
        )
        os.close(fd)
        return Path(name)

    def _flush(self) -> None:
        """Flush the stream; a file that cannot be written (a full disk) is an
        :class:`InputError` naming the recording, and the recorder then stops recording."""
        try:
            self.stream.flush()
        except RuntimeError as exc:  # rerun's file writer stopped: it logged why
            self.failed = True
            raise InputError(self.path, None, "output", f"cannot be written: {exc}") from None

    def checkpoint(self) -> None:
        """Close the segment so far and merge it into the recording; go on in a new one."""
        self._flush()
        self._parts.append(self._part)
        self._part = self._new_part()
        self.stream.save(str(self._part))
        self._merge()

    def _merge(self) -> None:
        """Replace the recording by itself followed by the closed segments, which go."""
        sources = [self.path] if self._merged else []
        sources += [part for part in self._parts if part.stat().st_size > 0]
        with replacing(self.path) as temporary:
            merged = rr.RecordingStream(APPLICATION, recording_id=self.stream_id)
            merged.save(str(temporary), default_blueprint=blueprint())
            for source in sources:
                merged.send_chunks(RrdReader(str(source)).stream())
            try:
                merged.flush()
            except RuntimeError as exc:  # not renamed onto the recording, which stays whole
                self.failed = True
                raise InputError(self.path, None, "output", f"cannot be written: {exc}") from None
            merged.disconnect()
        self._merged = True
        for part in self._parts:
            part.unlink(missing_ok=True)
        self._parts.clear()

    def close(self) -> None:
        """Close the last segment and merge it into the recording (idempotent; after a
        failure to write, the recording stays as at its last checkpoint)."""
        if self.stream is not None and not self.failed:
            self._flush()
            self.stream.disconnect()
            self.stream = None
            self._parts.append(self._part)
            self._merge()


SERIES_PATHS = (
    ("insertion/depth/desired", "desired_depth_m"),
    ("insertion/depth/measured", "measured_depth_m"),
    ("insertion/depth/true", "true_depth_m"),
    ("insertion/force/soil", "soil_force_n"),
    ("insertion/force/feed_forward", "feed_forward_n"),
)


def read_series(path: Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Read the scalar time series of a recording back: entity path -> (time s, values)."""
    store = RrdReader(str(path)).stream().collect()
    series: dict[str, list[tuple[float, float]]] = {}
    for chunk in store.stream().to_chunks():
        batch = chunk.to_record_batch()
        if "Scalars:scalars" not in batch.schema.names or TIMELINE not in batch.schema.names:
            continue
        nanoseconds = batch.column(TIMELINE).cast("int64").to_numpy(zero_copy_only=False)
        times = (nanoseconds / 1e9).tolist()
        values = [v[0] for v in batch.column("Scalars:scalars").to_pylist()]
        series.setdefault(chunk.entity_path, []).extend(zip(times, values, strict=True))
    return {
        name: (np.array([t for t, _ in rows]), np.array([v for _, v in rows]))
        for name, rows in ((n, sorted(r)) for n, r in series.items())
    }
