"""The deployment as a service: one object owns a network's run from its plan to its outputs.

A :class:`Deployment` is made for a layout, the templates and what it is to write
(:class:`Outputs`); everything the outputs need of the layout and the installation is
checked then, before anything is planned or simulated (an :class:`~..errors.InputError`).
It plans (:meth:`Deployment.plan`), then deploys a plan (:meth:`Deployment.deploy`): it builds
the simulated rover, runs the plan station by station (``execution.network``) with its
observers attached (a recording among them, which it opens and closes), surveys what was
deployed when the layout asks for a survey, and writes its outputs: report.json and report.md
after every finished station (a checkpoint), then the map, the survey's shot table and record
section, StationXML and the waveforms as asked. Its state is a :class:`RunState`.

When the run stops half-way — a bug (a process model raising), Ctrl-C or SIGTERM
(:class:`~.interrupts.Interrupted`), an output that cannot be written — the deployment keeps
the run so far (:attr:`Deployment.run`, its state and error saying why and where), writes
what it reached, and lets the exception go on: its caller maps it to an exit status. The
command line, the campaign's deployment trial and the Python API (:func:`deploy_network`)
all deploy through it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from contextlib import suppress
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

from ..errors import InputError
from ..network.layout import Layout
from ..network.terrain import Terrain
from ..planning.planner import NetworkPlan, layout_terrain, plan_network
from ..survey.run import SurveyResult
from ..survey.sensor import GeophoneSensor
from ..templates.registry import Registry
from .events import Event, ObserverFault, ObserverLike, Observers, RunDone
from .executor import Executor
from .figure_worker import FigureWorker
from .interrupts import Interrupted
from .map_input import MapInput
from .network import NetworkRun, RunState, run_stations, stations_of
from .report import write_report
from .rover import GeophoneImu, network_robot
from .self_survey import survey_network, write_miniseed
from .shot_gathers import Gather, check_segy, shot_gathers, shot_rows, write_segy, write_shot_csv
from .stationxml import check_stationxml, require_obspy, write_stationxml

#: The files a deployment writes in its folder besides report.json and report.md.
MAP_FILE, RECORDING_FILE = "map.png", "recording.rrd"
#: What a run with a self-survey adds: the shot table and the record section.
SHOTS_CSV, RECORD_SECTION_FILE = "shots.csv", "record_section.png"
#: Where StationXML and the waveforms go when asked for.
STATIONXML_FILE, WAVEFORMS_FOLDER = "stations.xml", "waveforms"


class Recording(Protocol):
    """An observer that writes a file and must be closed (``recording.RerunRecorder``)."""

    def __call__(self, event: Event) -> None:
        """Take one event."""

    def close(self) -> None:
        """Finish the file (idempotent; after a failure it stays at its last checkpoint)."""


#: Makes the run's recording: its path, the network's name and the run's seed.
RecordingFactory = Callable[[Path, str, int], Recording]


@dataclass(frozen=True)
class Outputs:
    """Where a deployment writes (report.json, report.md, map.png; with a survey the shot
    table and record section) and whether it also writes StationXML and the waveforms."""

    folder: Path
    stationxml: bool = False
    waveforms: bool = False

    @property
    def stationxml_path(self) -> Path | None:
        """Return where StationXML goes, None when it is not asked for."""
        return self.folder / STATIONXML_FILE if self.stationxml else None


def geophone_sensor(registry: Registry) -> GeophoneSensor:
    """Return the geophones' sensor, read from the registry's geophone class."""
    geophone = registry.classes["geophone"]
    return GeophoneSensor.from_properties(geophone.properties, str(geophone.path))


class Deployment:
    """One deployment of a layout: its plan, its run on the simulated rover, its outputs.

    ``seed`` seeds the run (default: the layout's), ``survey_seed`` its self-survey (default:
    the layout's); ``imu`` replaces the geophone class's IMU; ``images`` is where steps write
    camera images (default: the outputs' folder); ``recording`` makes the run's recording
    (written in the outputs' folder); ``checkpoint`` is called with the run after every
    finished station (after the report's own checkpoint). With ``survey`` false no
    self-survey runs. ``on_fault`` is told of each observer that raised and was stopped
    (default: a RuntimeWarning; :class:`~.events.Observers`). ``terrain`` is the layout's
    if already made (a plan's), else it is made here: the plan and the rover share it.
    """

    def __init__(
        self,
        layout: Layout,
        registry: Registry,
        outputs: Outputs | None = None,
        *,
        seed: int | None = None,
        survey: bool = True,
        survey_seed: int | None = None,
        imu: GeophoneImu | None = None,
        images: Path | None = None,
        recording: RecordingFactory | None = None,
        checkpoint: Callable[[NetworkRun], None] | None = None,
        on_fault: Callable[[ObserverFault], None] | None = None,
        terrain: Terrain | None = None,
    ) -> None:
        self.layout, self.registry, self.outputs = layout, registry, outputs
        self.seed = layout.seed if seed is None else seed
        self.survey_seed = layout.seed if survey_seed is None else survey_seed
        self.imu = imu or GeophoneImu.of(registry)
        self.images = images if images is not None or outputs is None else outputs.folder
        if recording is not None and outputs is None:
            raise ValueError("a recording is written in the outputs' folder: give outputs")
        self.recording = recording
        self.checkpoint = checkpoint
        self.on_fault = on_fault
        #: The run's observers (the recording among them), once it has started: which
        #: raised and were stopped, and the first bug among them (:meth:`Observers.raise_bug`).
        self.observers = Observers()
        self.surveying = survey and layout.survey is not None
        self.sensor = self._check_outputs()
        #: The layout's terrain, made once: the plan's and the rover's.
        self.terrain = layout_terrain(layout) if terrain is None else terrain
        self.run: NetworkRun | None = None
        self.survey: SurveyResult | None = None
        #: The files written, in order (the recording last).
        self.written: list[Path] = []
        #: Draws the figures: in other processes once a deployment runs, else here.
        self._figures = FigureWorker(start=False)

    @property
    def state(self) -> RunState:
        """Return where the deployment is: ready until its run starts, then the run's."""
        return RunState.READY if self.run is None else self.run.state

    def _check_outputs(self) -> GeophoneSensor | None:
        """Check what StationXML and the waveforms need of the layout and the installation;
        return the sensor the survey and the exports use (None when none needs it)."""
        outputs, layout = self.outputs, self.layout
        stationxml = outputs is not None and outputs.stationxml
        waveforms = outputs is not None and outputs.waveforms
        if stationxml and layout.origin is None:
            raise InputError(
                layout.path, None, "origin", "--stationxml needs an origin in the layout"
            )
        if waveforms and layout.survey is None:
            raise InputError(
                layout.path, None, "survey", "--waveforms needs a survey in the layout"
            )
        sensor = (
            geophone_sensor(self.registry) if stationxml or waveforms or self.surveying else None
        )
        if stationxml or waveforms:
            require_obspy("--stationxml" if stationxml else "--waveforms")
        if waveforms:
            assert sensor is not None and layout.survey is not None  # made, and refused if none
            check_segy(sensor, layout.survey.thumper)
        return sensor

    def _sensor(self) -> GeophoneSensor:
        """Return the sensor, asked for only where :meth:`_check_outputs` made it: by the
        self-survey, StationXML and the waveforms."""
        assert self.sensor is not None, "the sensor is made for the survey and the exports"
        return self.sensor

    def plan(self) -> NetworkPlan:
        """Return the layout's plan (PlanningError if the layout cannot be deployed)."""
        return plan_network(self.layout, self.registry, terrain=self.terrain)

    def deploy(self, plan: NetworkPlan, observers: Sequence[ObserverLike] = ()) -> NetworkRun:
        """Run ``plan`` (of the deployment's layout) with ``observers`` watching, survey it,
        write the outputs; return the run. Whatever stops it half-way propagates after the
        run so far is written. Before anything runs, the plan's stations are checked to make
        StationXML if it is asked for (an InputError)."""
        if self.outputs is not None and self.outputs.stationxml:
            check_stationxml(plan, self._sensor())
        watching: list[ObserverLike] = [*observers]
        recording: Recording | None = None
        if self.recording is not None:
            assert self.outputs is not None  # __init__ refuses a recording without outputs
            recording_path = self.outputs.folder / RECORDING_FILE
            recording = self.recording(recording_path, self.layout.name, self.seed)
            watching.append(recording)
        self.observers = Observers(watching, self.on_fault)
        if self.outputs is not None:  # the figures drawn on the other core
            self._figures = FigureWorker()
        try:
            run = self._run(plan, self.observers)
            self._ask_map(run)  # drawn while the survey runs and the recording closes
            self.survey = (
                survey_network(self.layout, run.stations.values(), self._sensor(), self.survey_seed)
                if self.surveying
                else None
            )
            if recording is not None:
                recording.close()
        except BaseException as exc:  # a bug, a signal, a full disk: write what the run reached
            if self.run is not None:
                self._stopped(self.run, exc, "after the deployment")
                self._write(self.run, None, [])
                if isinstance(exc, Interrupted) and self.outputs is not None:
                    where = self.run.error.removeprefix(f"interrupted by {exc.signal_name}")
                    exc.detail = f"{where.strip()}; the run so far is in {self.outputs.folder}"
            if recording is not None:
                with suppress(InputError):  # it keeps its last station's checkpoint
                    recording.close()
            self._figures.stop()
            raise
        try:
            gathers = self._gathers(run)
            self.written = self._write(run, self.survey, gathers) + self._waveforms(run, gathers)
        except BaseException as exc:  # a full disk: the report says the run did not end well
            self._stopped(run, exc, "writing the outputs")
            with suppress(InputError):  # the report's own write may be what failed
                self._write_report(run, self.survey)
            raise
        finally:
            self._figures.stop()
        if recording is not None and not self.observers.stopped(recording):
            self.written.append(recording_path)
        return run

    def _run(self, plan: NetworkPlan, observers: Observers) -> NetworkRun:
        """Build the rover and run the plan's stations on it; note in the run why and where
        anything stopped it (then let that go on)."""
        layout = self.layout
        robot = network_robot(layout, self.terrain, self.imu, self.seed)
        run = self.run = NetworkRun(plan, stations=stations_of(plan), seed=self.seed)
        if layout.start_time is not None:
            run.start_time = layout.start_time
        executor = Executor(self.registry, robot, plan.sites, plan.settings, observers, self.images)
        run.observer_faults = observers.faults  # as they come: each checkpoint reports them
        try:
            run_stations(run, executor, self._station_finished)
            run.state = RunState.COMPLETE
        except BaseException as exc:  # a bug, or Ctrl-C: say so in the run, then let it go on
            self._stopped(run, exc)
            raise
        finally:
            executor.emit(RunDone(robot.time_s, run.ok, run.error))
            robot.close()
        return run

    def _station_finished(self, run: NetworkRun) -> None:
        """Rewrite the report (if the deployment writes one), then hand the run on."""
        if self.outputs is not None:
            write_report(run, self.outputs.folder)
        if self.checkpoint is not None:
            self.checkpoint(run)

    def _stopped(self, run: NetworkRun, exc: BaseException, after: str = "") -> None:
        """Note in ``run`` why it stopped and where: at its step, or (a run complete by then)
        ``after`` it — "after the deployment", "writing the outputs"."""
        if after and run.state is not RunState.COMPLETE:
            return  # it stopped short already: that is what the run says
        where = after or (f"at step {run.step[0]} ({run.step[1]})" if run.step else "")
        at = f" {where}" if where else ""
        if isinstance(exc, KeyboardInterrupt):
            run.state = RunState.INTERRUPTED
            run.interrupted_by = getattr(exc, "signal_name", "SIGINT")
            run.error = f"interrupted by {run.interrupted_by}{at}"
        else:
            run.state = RunState.ERROR
            run.error = f"failed {after}: {exc}" if after else f"{type(exc).__name__}: {exc}{at}"
        for station in run.stations.values():
            if not station.ok and not station.failure:
                station.failure = f"not deployed: the run stopped{at}"

    def _write_report(self, run: NetworkRun, survey: SurveyResult | None) -> list[Path]:
        """Write ``run``'s report.json and report.md (none without outputs); return the
        paths."""
        if self.outputs is None:
            return []
        return list(write_report(run, self.outputs.folder, survey))

    def _gathers(self, run: NetworkRun) -> list[Gather]:
        """Return the survey's shot gathers of ``run`` (none without a survey): the shot
        table, the record section and the SEG-Y files are made from them."""
        if self.survey is None or self.sensor is None:
            return []
        return shot_gathers(self.survey, run, self.sensor)

    def _write(
        self, run: NetworkRun, survey: SurveyResult | None, gathers: list[Gather]
    ) -> list[Path]:
        """Write ``run``'s report, its map, the shot table and record section of its
        survey's ``gathers`` and (if asked) StationXML, each atomically; return the paths
        (none without outputs)."""
        if self.outputs is None:
            return []
        out, figures = self.outputs.folder, self._figures
        self._ask_map(run)
        csv: list[Path] = []
        if survey is not None and self.sensor is not None:
            shots = f"{len(gathers)} shot{'' if len(gathers) == 1 else 's'}"
            title = (
                f"{run.plan.layout.name}: record section of {shots} (each trace scaled to its peak)"
            )
            fit = survey.fit
            v1 = fit.v1.value if fit is not None and fit.v1.resolved else None
            layer = fit.layer if fit else None
            figures.ask("record_section", (gathers, layer, title, v1), out / RECORD_SECTION_FILE)
            csv.append(write_shot_csv(shot_rows([g.shot for g in gathers], run), out / SHOTS_CSV))
        report = self._write_report(run, survey)
        drawn = figures.finish()  # the map, then the record section
        written = [*report, drawn[0], *csv, *drawn[1:]]
        stationxml = self.outputs.stationxml_path
        if stationxml is not None and self.sensor is not None:
            written.append(write_stationxml(run, stationxml, self.sensor))
        return written

    def _ask_map(self, run: NetworkRun) -> None:
        """Ask for ``run``'s map (:data:`MAP_FILE`) unless it was asked for."""
        if self.outputs is not None and not self._figures.asked(self.outputs.folder / MAP_FILE):
            self._figures.ask("map", (MapInput.of(run),), self.outputs.folder / MAP_FILE)

    def _waveforms(self, run: NetworkRun, gathers: list[Gather]) -> list[Path]:
        """Write each shot of ``run``'s survey as miniSEED and, from its ``gathers``, SEG-Y,
        if asked; return the paths."""
        if self.survey is None or self.outputs is None or not self.outputs.waveforms:
            return []
        folder, sensor = self.outputs.folder / WAVEFORMS_FOLDER, self._sensor()
        written = write_miniseed(self.survey, run, sensor, folder)
        return written + write_segy(gathers, run, sensor, folder)


def deploy_network(
    plan: NetworkPlan,
    registry: Registry,
    seed: int | None = None,
    observers: Sequence[ObserverLike] = (),
    output_dir: Path | None = None,
    checkpoint: Callable[[NetworkRun], None] | None = None,
) -> NetworkRun:
    """Run ``plan`` on a simulated rover; return what happened at every station.

    Steps that write files (camera images) write them into ``output_dir``; ``checkpoint``
    is called with the run after every finished station. Nothing else is written and no
    self-survey runs: a :class:`Deployment` with :class:`Outputs` does both, and keeps the
    run so far when something stops it.
    """
    deployment = Deployment(
        plan.layout,
        registry,
        seed=seed,
        survey=False,
        images=output_dir,
        checkpoint=checkpoint,
        terrain=plan.terrain,
    )
    return deployment.deploy(plan, observers)
