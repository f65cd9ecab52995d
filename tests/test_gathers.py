"""The survey's shot gathers: SEG-Y with its geometry, the shot table, the record section."""

from __future__ import annotations

import csv
import json
import math
from datetime import timedelta
from pathlib import Path

import numpy as np
import pytest
import yaml

from action_templates.cli import main
from action_templates.execution.figures import plot_record_section
from action_templates.execution.network import NetworkRun, stations_of
from action_templates.execution.report import write_report
from action_templates.execution.self_survey import survey_network, write_miniseed
from action_templates.execution.shot_gathers import (
    check_segy,
    first_shot_time,
    shot_gathers,
    shot_rows,
    write_segy,
    write_shot_csv,
)
from action_templates.files.outputs import save_figure
from action_templates.network.layout import load_layout
from action_templates.paths import WORLDS_DIR
from action_templates.planning.planner import plan_network
from action_templates.survey.sensor import GeophoneSensor
from action_templates.survey.waveforms import ShotSettings
from action_templates.templates.registry import load_registry

SENSOR = GeophoneSensor(10.0, 0.7, 20.0, 500.0, 4e5)
#: Where each station is built off its site, m (x, y): the as-built is not the plan.
BUILT_OFF = {"G1": (0.0123, -0.0071), "G2": (-0.0312, 0.0456), "G3": (0.0089, 0.0234)}


@pytest.fixture(scope="module")
def surveyed(tmp_path_factory):
    """An Apollo 14 line built 0.9 m deep at its sites (off by ``BUILT_OFF``), surveyed
    with shots every 20 m; its report, gathers (SEG-Y and miniSEED) and shot table written."""
    pytest.importorskip("obspy")
    folder = tmp_path_factory.mktemp("gathers")
    data = yaml.safe_load((WORLDS_DIR / "apollo14_ase.yaml").read_text())
    data["survey"] = {"shot_spacing_m": 20}
    data["start_time"] = "2031-05-04T12:00:00.250Z"
    path = folder / "apollo.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    plan = plan_network(load_layout(path), load_registry())
    run = NetworkRun(plan, stations=stations_of(plan))
    run.start_time = plan.layout.start_time
    for i, s in enumerate(run.stations.values()):
        x, y, z = s.site_xyz
        dx, dy = BUILT_OFF[s.name]
        s.ok, s.true_xyz, s.as_built_xyz = True, s.site_xyz, (x + dx, y + dy, z - 0.09)
        s.covariance, s.true_depth_m, s.true_tilt_deg = ((1e-5, 0.0), (0.0, 1e-5)), 0.09, 0.1
        s.depth_m, s.deployed_s = 0.09, 300.0 + 200.4 * i
    result = survey_network(run.plan.layout, run.stations.values(), SENSOR, seed=3)
    write_report(run, folder, result)
    gathers = shot_gathers(result, run, SENSOR)
    segy = write_segy(gathers, run, SENSOR, folder / "waveforms")
    mseed = write_miniseed(result, run, SENSOR, folder / "waveforms")
    csv_path = write_shot_csv(shot_rows([g.shot for g in gathers], run), folder / "shots.csv")
    return run, result, gathers, folder, segy, mseed, csv_path


def test_a_gather_read_back_gives_the_geometry_of_the_report(surveyed):
    """obspy.read(format="SEGY") of every written gather gives each trace's source and
    receiver coordinates, elevations and offset within 1 mm of report.json's shot table and
    as-built stations (the header's offset is whole metres, as SEG-Y rev 1 holds it), the
    shot's origin time as time zero, and the miniSEED's counts."""
    import obspy

    _, result, _, folder, segy, mseed, _ = surveyed
    report = json.loads((folder / "report.json").read_text())
    table = report["survey"]["shot_table"]
    stations = report["stations"]
    assert len(segy) == len(table) == len(result.plan.shots) == 5
    for row, path, counts in zip(table, segy, mseed, strict=True):
        stream = obspy.read(str(path), format="SEGY", unpack_trace_headers=True)
        binary = stream.stats.binary_file_header
        assert binary.seg_y_format_revision_number == 0x0100
        assert (binary.measurement_system, binary.fixed_length_trace_flag) == (1, 1)
        assert binary.data_sample_format_code == 2
        assert b"C39 SEG Y REV1" in stream.stats.textual_file_header
        origin = obspy.UTCDateTime(row["origin_utc"])
        assert origin == origin.replace(microsecond=0)  # a whole second: the header holds it
        expected = {tr.stats.station: tr.data for tr in obspy.read(str(counts))}
        assert len(stream) == len(stations)
        for trace in stream:
            h = trace.stats.segy.trace_header
            assert h.scalar_to_be_applied_to_all_coordinates == -1000  # negative: divides
            assert h.scalar_to_be_applied_to_all_elevations_and_depths == -1000
            assert h.coordinate_units == 1
            station = stations[h.trace_number_within_the_original_field_record - 1]
            source = np.array([h.source_coordinate_x, h.source_coordinate_y]) / 1000
            group = np.array([h.group_coordinate_x, h.group_coordinate_y]) / 1000
            assert np.abs(source - [row["x_m"], row["y_m"]]).max() <= 1e-3
            assert np.abs(group - station["as_built_xyz"][:2]).max() <= 1e-3
            surface = station["as_built_xyz"][2] + station["depth_m"]
            assert abs(h.receiver_group_elevation / 1000 - surface) <= 1e-3
            assert abs(h.surface_elevation_at_source / 1000 - row["z_m"]) <= 1e-3
            distance = math.dist(station["as_built_xyz"][:2], (row["x_m"], row["y_m"]))
            assert abs(float(np.hypot(*(group - source))) - distance) <= 1e-3
            offset = h.distance_from_center_of_the_source_point_to_the_center_of_the_receiver_group
            # The line runs east from the first source: a station west of the shot is behind.
            behind = station["as_built_xyz"][0] < row["x_m"]
            assert offset == (-1 if behind else 1) * round(distance)
            assert h.number_of_samples_in_this_trace == trace.stats.npts == 650
            assert h.sample_interval_in_ms_for_this_trace == 2000  # µs
            # the first sample: 0.3 s before the shot, the shot anywhere within a sample (2 ms)
            assert -302 <= h.delay_recording_time <= -298 and h.time_basis_code == 4
            constant = h.transduction_constant_mantissa * 10.0**h.transduction_constant_exponent
            assert constant == pytest.approx(1 / (20.0 * 4e5), rel=1e-6)  # m/s a count
            assert (h.transduction_units, h.source_type_orientation) == (6, 4)
            assert trace.stats.starttime == origin
            assert np.array_equal(trace.data, expected[station["code"]])


def test_the_shot_table_in_report_json_and_csv(surveyed):
    """Shots on whole seconds, one a minute from the first whole second a minute after the
    last deployment; the source first (named), then the line's shots every 20 m; the CSV
    holds the same rows; the positions lie on the ground."""
    run, _, _, folder, *_ = surveyed
    table = json.loads((folder / "report.json").read_text())["survey"]["shot_table"]
    last = run.start_time + timedelta(seconds=300.0 + 2 * 200.4 + 60.0)  # 12:12:41.050
    first = first_shot_time(run)
    assert first.isoformat().startswith("2031-05-04T12:12:42+00:00")
    assert first - last == timedelta(seconds=0.95)
    assert [r["origin_utc"] for r in table] == [
        (first + timedelta(minutes=k)).isoformat().replace("+00:00", "Z") for k in range(5)
    ]
    assert [(r["kind"], r["source"]) for r in table] == [("source", "thumper_start")] + [
        ("line", None)
    ] * 4
    assert [r["x_m"] for r in table] == pytest.approx([0, 20, 40, 60, 80], abs=1e-9)
    terrain = run.plan.terrain
    for row in table:
        assert row["z_m"] == pytest.approx(terrain.height_at(row["x_m"], row["y_m"]), abs=1e-4)
        assert row["lat_deg"] == pytest.approx(
            -3.6453 + math.degrees(row["y_m"] / 1_737_400.0), abs=1e-9
        )
    with (folder / "shots.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [r["origin_utc"] for r in rows] == [r["origin_utc"] for r in table]
    assert [float(r["x_m"]) for r in rows] == [r["x_m"] for r in table]
    assert [r["kind"] for r in rows] == [r["kind"] for r in table]
    assert rows[1]["source"] == ""
    assert "On the Moon; robot: iiwa_rover; end effector" in (folder / "report.md").read_text()


def test_the_record_section_is_drawn_from_the_gathers(surveyed, tmp_path: Path):
    """Every trace at its distance from its shot, the picks on them, and the fitted
    branches: the figure holds a line a trace and a tick a pick (two collections), the
    branches and t = 0 as lines, written as PNG."""
    _, result, gathers, *_ = surveyed
    fit = result.fit
    figure = plot_record_section(gathers, fit.layer, "record section", fit.v1.value)
    ax = figure.axes[0]
    traces = sum(len(g.traces) for g in gathers)
    picks = sum(t.pick_s is not None for g in gathers for t in g.traces)
    assert picks == len(result.picks) > 0
    branches = 2 if fit.layer is not None else 1  # the head wave's only where it is resolved
    lines, ticks = (len(c.get_segments()) for c in ax.collections)
    assert (lines, ticks) == (traces, picks)
    assert len(ax.lines) == branches + 1  # the branches, t = 0
    direct = ax.lines[-branches - 1]
    assert direct.get_linestyle() == "--"
    x, t = direct.get_data()
    assert np.allclose(t, x / fit.v1.value)
    path = save_figure(figure, tmp_path / "record_section.png")
    assert path.stat().st_size > 30_000


def test_a_sample_rate_segy_cannot_hold_is_refused_before_the_run():
    """300 Hz is 3333.3 µs a sample, 10 Hz 100 000 µs: SEG-Y holds whole µs up to 65 535."""
    from action_templates.errors import InputError

    check_segy(SENSOR, ShotSettings())
    for rate in (300.0, 10.0):
        sensor = GeophoneSensor(10.0, 0.7, 20.0, rate, 4e5, source="g.yaml")
        with pytest.raises(InputError, match=r"^g\.yaml: properties\.sensor_sample_rate_hz"):
            check_segy(sensor, ShotSettings())


def test_help_names_the_survey_outputs(capsys):
    with pytest.raises(SystemExit):
        main(["deploy-network", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for name in ("shots.csv", "record_section.png", "shot_KK.segy", "shot_KK.mseed"):
        assert name in text, name
    readme = (WORLDS_DIR.parent / "README.md").read_text()
    row = next(
        line
        for line in readme.splitlines()
        if line.startswith("| `action-templates deploy-network")
    )
    for name in ("shots.csv", "record_section.png", "shot_KK.segy"):
        assert name in row, name


def test_bodies_are_named_as_english_names_them(capsys):
    """'on Mars', 'on the Moon', never 'on the mars': the plan's heading and the report."""
    assert main(["plan", str(WORLDS_DIR / "mars_jezero_array.yaml")]) == 0
    printed = capsys.readouterr().out
    assert "network mars-jezero-array on Mars: 8 receivers" in printed
    assert " the mars" not in printed.lower()
    layout = load_layout(WORLDS_DIR / "apollo14_ase.yaml")
    assert layout.body_name == "the Moon"


def test_deploy_network_refuses_a_rate_segy_cannot_hold_before_the_run(
    tmp_path: Path, monkeypatch, capsys
):
    """--waveforms with a 300 Hz geophone: exit 2 naming the field, before any planning
    or simulation (the output folder stays empty)."""
    pytest.importorskip("obspy")
    import action_templates.execution.service as service

    slow = GeophoneSensor(10.0, 0.7, 20.0, 300.0, 4e5, source="geophone.yaml")
    monkeypatch.setattr(service.GeophoneSensor, "from_properties", lambda *a, **k: slow)
    out = tmp_path / "out"
    layout = str(WORLDS_DIR / "apollo14_ase.yaml")
    assert main(["deploy-network", layout, "--waveforms", "--out", str(out)]) == 2
    error = capsys.readouterr().err
    assert "geophone.yaml: properties.sensor_sample_rate_hz: 300 Hz cannot be written" in error
    assert not out.exists() or not any(out.iterdir())
