"""Every layout field a user writes acts: tolerances, controller, end effector, goals."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import pytest
import yaml

from action_templates.cli import main
from action_templates.execution.service import deploy_network
from action_templates.network.layout import load_layout
from action_templates.paths import WORLDS_DIR
from action_templates.planning.planner import plan_network
from action_templates.templates.registry import load_registry


def one_station(tmp_path: Path, **changes) -> Path:
    """Write the Apollo layout cut to its first receiver (3 m out) on flat ground."""
    data = yaml.safe_load((WORLDS_DIR / "apollo14_ase.yaml").read_text())
    data["receivers"] = data["receivers"][:1]
    data["world"]["terrain"].update({"size_m": [12, 8], "rocks": 0, "craters": 0})
    data.update(changes)
    path = tmp_path / "one.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def run(path: Path, out: Path, *extra: str) -> tuple[int, dict]:
    code = main(["deploy-network", str(path), "--out", str(out), "--no-record", *extra])
    return code, json.loads((out / "report.json").read_text())


@pytest.mark.slow  # a three-station deployment for one field
def test_a_tilt_tolerance_no_station_can_meet_fails_every_station_on_the_tilt(tmp_path):
    tolerances = {"distance_m": 0.10, "tilt_deg": 0.001, "max_slope_deg": 15}
    code, report = run(one_station(tmp_path, tolerances=tolerances), tmp_path / "out")
    assert code == 1
    for station in report["stations"]:
        assert not station["ok"]
        assert "tilt_deg <= tilt_limit_deg" in station["failure"]
        assert station["attempts"] == 3  # re-seated, as the template's on_failure asks
    releases = [s for s in report["plan"] if s["action"].startswith("release_and_check_tilt")]
    assert len(releases) == 3 and all(0.001 < s["measurements"]["tilt_deg"] < 1 for s in releases)


@pytest.mark.slow  # a deployment for one field
def test_the_layout_controller_sets_the_insertion_controller(tmp_path):
    code, report = run(one_station(tmp_path, controller="impedance"), tmp_path / "out")
    assert code in (0, 1)  # the depth tolerance decides; the controller is what is tested
    insert = next(s for s in report["plan"] if s["action"].startswith("insert("))
    assert "with impedance" in insert["message"] and "impedance_ff" not in insert["message"]
    # Plain impedance stops short by the soil force over the stiffness: millimetres here,
    # where the feed-forward ends within a fraction of one.
    assert insert["measurements"]["depth_error_mm"] > 0.5
    data = yaml.safe_load(one_station(tmp_path).read_text())
    del data["controller"]
    path = tmp_path / "no_controller.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    assert load_layout(path).controller is None
    assert "controller" not in plan_network(load_layout(path), load_registry()).settings


@pytest.mark.slow  # a deployment
def test_the_executed_base_pose_is_the_planned_one_and_clear_of_the_rock(tmp_path):
    # A rock where the base would stand when approaching G1 (3, 0) from the lander (west).
    rock = {"center": [2.45, 0.0], "radius_m": 0.2}
    path = one_station(tmp_path)
    data = yaml.safe_load(path.read_text())
    data["world"]["terrain"]["rocks"] = [rock]
    data["rover"]["odometry_drift"] = 0.0
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    registry = load_registry()
    plan = plan_network(load_layout(path), registry)
    drive = next(s for s in plan.steps if s.template == "drive_to")
    run_ = deploy_network(plan, registry)
    executed = next(s for s in run_.steps if s.template == "drive_to").measurements
    x, y, yaw = drive.option.poses["base"]
    assert (executed["base_x_m"], executed["base_y_m"]) == (x, y)
    assert math.isclose(executed["base_yaw_rad"], yaw)
    assert math.dist((x, y), rock["center"]) > rock["radius_m"] + 0.5
    assert float(plan.terrain.rock_clearance_m(x, y)) > 0.5
    assert run_.ok


def test_a_network_goal_is_planned_on_the_last_leg(tmp_path, capsys):
    path = one_station(tmp_path, goals=["at_base(rover, lander)"])
    assert main(["plan", str(path)]) == 0
    steps = [
        line.split(". ", 1)[1] for line in capsys.readouterr().out.splitlines() if ". " in line
    ]
    assert steps[-1].startswith("drive_to(rover, site_G1, lander)")
    bad = one_station(tmp_path, goals=["at_base(rover, crater)"])
    assert main(["plan", str(bad)]) == 2
    assert "goals[0]: no object 'crater'" in capsys.readouterr().err


def test_the_distance_tolerance_is_the_limit_of_the_insertion_postcondition(tmp_path):
    registry = load_registry()
    check = next(
        c
        for c in registry.template("insert").postconditions
        if c.measurement == "distance_error_95_m"
    )
    limits = {}
    for tolerance in (0.10, 0.02):
        tolerances = {"distance_m": tolerance, "tilt_deg": 7.0, "max_slope_deg": 15}
        plan = plan_network(load_layout(one_station(tmp_path, tolerances=tolerances)), registry)
        limits[tolerance] = check.limit_in(plan.settings)
        assert check.holds({"distance_error_95_m": 0.05}, plan.settings) is (tolerance == 0.10)
    assert limits == {0.10: 0.10, 0.02: 0.02}
    assert check.limit_in({}) == registry.classes["geophone"].properties["distance_tolerance_m"]


def test_the_description_reaches_the_report(tmp_path):
    path = one_station(tmp_path, description="A line for the test.")
    registry = load_registry()
    plan = plan_network(load_layout(path), registry)
    from action_templates.execution.network import NetworkRun
    from action_templates.execution.report import write_report

    _, md = write_report(NetworkRun(plan), tmp_path / "out")
    assert "A line for the test." in md.read_text()


@pytest.mark.slow  # a deployment
def test_without_obspy_the_deployment_surveys_and_refuses_only_seed_files(
    tmp_path, monkeypatch, capsys
):
    """The quickstart installs no ObsPy: a layout with a survey deploys and surveys (the
    filter and the picker are the project's own), and only the StationXML and miniSEED
    files that need ObsPy are refused, before any simulation."""
    from action_templates import extras

    monkeypatch.setitem(extras.EXTRAS, "seismo", ("no_such_module_obspy", "ObsPy"))
    monkeypatch.setitem(sys.modules, "obspy", None)  # any import of ObsPy fails
    path = one_station(tmp_path)
    code, report = run(path, tmp_path / "out")
    assert code == 0 and report["survey"] is not None
    hint = "needs ObsPy: pip install 'action-templates[seismo]'"
    assert "no self-survey" not in capsys.readouterr().err
    for option in ("--waveforms", "--stationxml"):
        out = tmp_path / option.strip("-")
        assert main(["deploy-network", str(path), "--out", str(out), option]) == 2
        error = capsys.readouterr().err
        assert error == f"{option}: missing package: StationXML and miniSEED {hint}\n"
        assert not out.exists()  # refused before any simulation or folder
    assert not (tmp_path / "w").exists()
