"""Outputs and interrupts: checked output folders, atomic files, signals, a killed run."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from collections import namedtuple
from pathlib import Path

import pytest
import yaml

from action_templates.cli import main
from action_templates.errors import InputError
from action_templates.files import outputs
from action_templates.files.outputs import OutputFolder, plain_name, replacing, write_text
from action_templates.paths import PROJECT_ROOT, WORLDS_DIR

APOLLO = WORLDS_DIR / "apollo14_ase.yaml"


def _layout(tmp_path: Path, **change) -> Path:
    """Return the Apollo layout with ``change`` applied to its top level."""
    data = {**yaml.safe_load(APOLLO.read_text()), **change}
    path = tmp_path / "layout.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _one_line(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    return err


def test_an_out_that_is_a_file_or_cannot_be_made_is_an_input_error(tmp_path: Path, capsys):
    taken = tmp_path / "a_file"
    taken.write_text("mine")
    assert main(["deploy-network", str(APOLLO), "--out", str(taken)]) == 2
    assert f"{taken}: --out: exists and is not a folder" in _one_line(capsys)
    assert taken.read_text() == "mine"
    assert main(["deploy-network", str(APOLLO), "--out", "/proc/self/no/such"]) == 2
    assert "/proc/self/no/such: --out: cannot be written" in _one_line(capsys)
    too_long = tmp_path / ("a" * 300)
    assert main(["deploy-network", str(APOLLO), "--out", str(too_long)]) == 2
    assert "--out: cannot be written: File name too long" in _one_line(capsys)
    assert main(["deploy-one", "--soil", "martian_simulant", "--out", str(too_long)]) == 2
    assert "--out: cannot be written: File name too long" in _one_line(capsys)


def test_a_full_disk_is_refused_before_the_run(tmp_path: Path, capsys, monkeypatch):
    usage = namedtuple("usage", "total used free")
    monkeypatch.setattr(outputs.shutil, "disk_usage", lambda path: usage(10**9, 10**9, 10**5))
    out = tmp_path / "out"
    assert main(["deploy-network", str(APOLLO), "--out", str(out)]) == 2
    assert f"{out}: --out: has only 0.1 MB free" in _one_line(capsys)


def test_a_folder_that_is_not_empty_is_refused_unless_forced(tmp_path: Path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "earlier.txt").write_text("keep")
    assert main(["deploy-network", str(APOLLO), "--out", str(out)]) == 2
    err = _one_line(capsys)
    assert f"{out}: --out: is not empty" in err and "--force" in err
    with OutputFolder(out, force=True), pytest.raises(InputError, match="another run"):
        OutputFolder(out, force=True)  # locked while the first one writes
    with OutputFolder(out, force=True):
        pass  # released
    assert sorted(p.name for p in out.iterdir()) == ["earlier.txt"]
    killed = tmp_path / "killed"
    killed.mkdir()
    (killed / outputs.LOCK_NAME).touch()  # what a run killed outright leaves
    with OutputFolder(killed):
        pass
    assert main(["identify", "--soil", "clay_particles", "--out", str(out)]) == 2
    assert f"{out}: --out: is not empty" in _one_line(capsys)


@pytest.mark.parametrize(
    "name",
    ["../..", "/tmp/elsewhere", "a/b", "..", "net\nwork", "net\u2028work", "-rf", "~root"],
)
def test_a_layout_name_never_leads_out_of_the_output_folder(
    tmp_path: Path, capsys, monkeypatch, name
):
    layout = _layout(tmp_path, name=name)
    monkeypatch.chdir(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["deploy-network", str(layout)]) == 2
    assert f"{layout}: name:" in _one_line(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert plain_name("apollo14-ase", layout, "name") == "apollo14-ase"


def test_files_are_replaced_atomically_and_links_are_not_followed(tmp_path: Path):
    target = tmp_path / "elsewhere.json"
    target.write_text("not yours")
    link = tmp_path / "report.json"
    link.symlink_to(target)
    write_text(link, "{}")
    assert not link.is_symlink() and link.read_text() == "{}"
    assert target.read_text() == "not yours"
    with pytest.raises(RuntimeError), replacing(link) as temporary:
        temporary.write_text('{"half": ')
        raise RuntimeError("killed while writing")
    assert link.read_text() == "{}"  # the old file stands, no temporary is left
    assert sorted(p.name for p in tmp_path.iterdir()) == ["elsewhere.json", "report.json"]
    assert oct(link.stat().st_mode & 0o777) != oct(0o600)  # the umask's, not mkstemp's


@pytest.mark.slow  # a deployment; the quick commands' links stay (test_output_links)
def test_a_planted_report_link_is_not_written_through(tmp_path: Path):
    out = tmp_path / "out"
    out.mkdir()
    target = tmp_path / "precious.txt"
    target.write_text("precious")
    (out / "report.json").symlink_to(target)
    data = yaml.safe_load(APOLLO.read_text())
    data["receivers"] = data["receivers"][:1]
    layout = tmp_path / "one.yaml"
    layout.write_text(yaml.safe_dump(data, sort_keys=False))
    args = ["deploy-network", str(layout), "--out", str(out), "--no-record", "--force"]
    assert main(args) == 0
    assert target.read_text() == "precious"
    report = json.loads((out / "report.json").read_text())
    assert not (out / "report.json").is_symlink()
    assert (report["seed"], report["state"], report["interrupted"]) == (14, "complete", None)
    assert not (out / outputs.LOCK_NAME).exists()
    assert main([*args[:-1], "--seed", "3"]) == 2  # not empty now, not forced


def test_a_planted_figure_link_is_not_written_through(tmp_path: Path):
    out = tmp_path / "out"
    out.mkdir()
    target = tmp_path / "victim.txt"
    target.write_text("precious")
    (out / "forces.png").symlink_to(target)
    args = ["soil", "predict", "--soil", "clay_particles", "--out", str(out), "--force"]
    assert main(args) == 0
    assert target.read_text() == "precious"
    assert not (out / "forces.png").is_symlink()
    assert (out / "forces.png").read_bytes().startswith(b"\x89PNG")
    assert sorted(p.name for p in out.iterdir()) == ["forces.csv", "forces.png"]


def test_stationxml_problems_are_found_before_the_run(tmp_path: Path, capsys):
    pytest.importorskip("obspy")
    out = tmp_path / "out"
    (out / "stations.xml").mkdir(parents=True)
    args = ["deploy-network", str(APOLLO), "--out", str(out), "--stationxml", "--force"]
    assert main(args) == 2
    assert "stations.xml: --out: is a folder, where this command writes a file" in _one_line(capsys)
    out = tmp_path / "polar"
    polar = _layout(
        tmp_path, origin={"lat_deg": 90.0, "lon_deg": 0.0, "body": "moon"}, receivers=[]
    )
    data = yaml.safe_load(polar.read_text())
    data["receivers"] = [{"name": "G1", "position": [3.0, 2.0]}]
    polar.write_text(yaml.safe_dump(data, sort_keys=False))
    assert main(["deploy-network", str(polar), "--out", str(out), "--stationxml"]) == 2
    assert f"{polar}: origin: the stations would not make valid StationXML" in _one_line(capsys)
    assert not (out / "report.json").exists()  # nothing was simulated


def _deploy_in_background(out: Path) -> subprocess.Popen:
    command = [sys.executable, "-m", "action_templates", "deploy-network", str(APOLLO)]
    return subprocess.Popen(
        [*command, "--out", str(out)],
        cwd=PROJECT_ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )


def _wait_for(path: Path, process: subprocess.Popen) -> None:
    """Wait until ``path`` exists (the first station's checkpoint) while the run goes on
    (however long a loaded machine takes)."""
    while not path.exists():
        assert process.poll() is None, process.stderr.read()
        time.sleep(0.05)


def _verify(recording: Path) -> None:
    if shutil.which("rerun") is None:
        return
    env = dict(os.environ, CI="1")
    verify = subprocess.run(
        ["rerun", "rrd", "verify", str(recording)], capture_output=True, env=env, text=True
    )
    assert verify.returncode == 0, verify.stderr


@pytest.mark.parametrize(
    ("signum", "status"),
    # slow: SIGTERM takes the same path as SIGINT (a run in a fresh process each)
    [(signal.SIGINT, 130), pytest.param(signal.SIGTERM, 143, marks=pytest.mark.slow)],
)
def test_a_signal_mid_run_leaves_the_report_map_and_recording_so_far(
    tmp_path: Path, signum, status
):
    """Ctrl-C (or SIGTERM) half-way through the Apollo deployment, once the first station
    is done: one line, exit 130 (143), a valid report naming the step, a recording that
    verifies. It stops at once: counted in stations, not seconds (the last is not deployed)."""
    out = tmp_path / "out"
    process = _deploy_in_background(out)
    _wait_for(out / "report.json", process)
    process.send_signal(signum)
    _, err = process.communicate()
    assert process.returncode == status, err
    name = signal.Signals(signum).name
    *shown, last = err.splitlines()  # the progress so far, then one line
    assert last.startswith(f"interrupted by {name} at step "), err
    assert shown and all(line.startswith("deploy apollo14-ase ") for line in shown), err
    assert "stopped" in shown[-1] and "100%" not in shown[-1]
    report = json.loads((out / "report.json").read_text())
    assert report["state"] == "interrupted" and report["seed"] == 14
    stopped = report["interrupted"]
    assert stopped["signal"] == name and stopped["step"] >= 7 and stopped["action"]
    assert f"at step {stopped['step']} ({stopped['action']})" in err
    assert report["stations"][0]["ok"] and not report["ok"]
    assert not report["stations"][-1]["ok"]
    assert "the run stopped at step" in report["stations"][-1]["failure"]
    assert (out / "map.png").stat().st_size > 20_000 and (out / "report.md").exists()
    _verify(out / "recording.rrd")
    assert not list(out.glob(".*"))  # no segment, temporary or lock left


@pytest.mark.slow  # an Apollo run in a fresh process
def test_a_killed_run_leaves_what_it_measured(tmp_path: Path):
    """SIGKILL cannot be caught: the report rewritten after the first station and the
    recording merged then are what survives, both whole."""
    out = tmp_path / "out"
    process = _deploy_in_background(out)
    _wait_for(out / "report.json", process)
    process.kill()
    process.communicate()
    report = json.loads((out / "report.json").read_text())
    assert report["state"] == "running" and report["stations"][0]["ok"] and not report["ok"]
    assert report["stations"][0]["as_built_xyz"] is not None
    _verify(out / "recording.rrd")
    from action_templates.recording.rerun_recorder import read_series

    assert len(read_series(out / "recording.rrd")["/insertion/G1/depth/measured"][0]) > 100


def _real_then(monkeypatch, module, name: str, signum: int) -> None:
    """Make ``module.name`` run for real once, then behave as if ``signum`` arrived."""
    from action_templates.execution.interrupts import Interrupted

    real, calls = getattr(module, name), []

    def once(*args, **kwargs):
        calls.append(1)
        if len(calls) > 1:
            raise Interrupted(signum)
        return real(*args, **kwargs)

    monkeypatch.setattr(module, name, once)


def test_an_interrupted_experiment_writes_the_soils_finished(tmp_path: Path, capsys, monkeypatch):
    """SIGTERM in the second soil: the first soil's metrics, traces, figures and recording,
    written atomically past planted links (with --force), then one line and exit 143."""
    from action_templates.cli import experiment

    out = tmp_path / "out"
    out.mkdir()
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (out / "traces").symlink_to(elsewhere)
    (out / "metrics.csv").symlink_to(tmp_path / "precious.csv")
    (tmp_path / "precious.csv").write_text("precious")
    args = ["experiment", "--soil", "clay_particles", "--soil", "martian_simulant"]
    args += ["--out", str(out), "--controllers", "impedance_ff", "--depth-mm", "90", "--record"]
    assert main(args) == 2  # not empty
    assert "--out: is not empty" in _one_line(capsys)
    _real_then(monkeypatch, experiment, "run_suite", signal.SIGTERM)
    assert main([*args, "--force"]) == 143
    stopped, err = capsys.readouterr().err.splitlines()[-2:]
    assert stopped.startswith("experiment stopped ")  # the progress display is ended
    assert (
        err
        == f"interrupted by SIGTERM after 1 of 2 soils (clay_particles); their trials are in {out}"
    )
    rows = (out / "metrics.csv").read_text().splitlines()
    assert len(rows) == 2 and rows[1].startswith("clay_particles,")
    assert [p.name for p in (out / "traces").iterdir()] == [
        "clay_particles_impedance_ff_90mm_K1000.csv"
    ]
    assert not (out / "traces").is_symlink() and not list(elsewhere.iterdir())
    assert (tmp_path / "precious.csv").read_text() == "precious"
    assert (out / "fig6.png").exists() and (out / "fig7.png").exists()
    _verify(out / "recording.rrd")
    assert not list(out.glob(".*"))


def test_deploy_one_checks_its_recording_and_keeps_it_when_interrupted(
    tmp_path: Path, capsys, monkeypatch
):
    from action_templates.execution import single  # the command imports it as it runs

    args = ["deploy-one", "--soil", "martian_simulant", "--seeds", "2", "--out"]
    (tmp_path / "taken").mkdir()
    (tmp_path / "taken" / "earlier.rrd").write_text("keep")
    assert main([*args, str(tmp_path / "taken")]) == 2
    assert f"{tmp_path / 'taken'}: --out: is not empty" in _one_line(capsys)
    _real_then(monkeypatch, single, "deploy_one", signal.SIGINT)
    recording = tmp_path / "one" / "recording.rrd"
    assert main([*args, str(recording.parent)]) == 130
    err = capsys.readouterr().err.splitlines()[-1]
    assert (
        err == f"interrupted by SIGINT in seed 1 (1 of 2 done); the recording so far is {recording}"
    )
    _verify(recording)
    from action_templates.recording.rerun_recorder import read_series

    assert len(read_series(recording)["/insertion/g1/depth/measured"][0]) > 100
    assert sorted(p.name for p in recording.parent.iterdir()) == ["recording.rrd"]


def test_a_recording_that_cannot_be_written_keeps_its_last_checkpoint(tmp_path: Path):
    """A full disk stops rerun's file writer (its flush raises): one InputError naming the
    recording, no more recording, and the file as merged at the last checkpoint stays whole;
    without a failure every checkpoint leaves a file that reads back."""
    import numpy as np

    from action_templates.execution.events import RunDone
    from action_templates.recording.rerun_recorder import RerunRecorder, read_series

    path = tmp_path / "run.rrd"
    recorder = RerunRecorder(path, "test")
    columns = {"time_s": np.linspace(0, 1, 50), "measured_depth_m": np.linspace(0, 0.09, 50)}
    recorder.log_trace("first", columns)
    recorder.checkpoint()
    assert len(read_series(path)["/insertion/depth/first/measured_depth_m"][0]) == 50
    recorder.log_trace("second", columns)

    def full(**_) -> None:
        raise RuntimeError("File-writer thread shut down prematurely")

    recorder.stream.flush = full
    with pytest.raises(InputError, match=f"{path}: output: cannot be written"):
        recorder(RunDone(1.0, True))
    recorder(RunDone(2.0, True))  # ignored now
    recorder.close()
    series = read_series(path)
    assert "/insertion/depth/first/measured_depth_m" in series
    assert "/insertion/depth/second/measured_depth_m" not in series
    _verify(path)


def test_an_append_never_goes_through_a_link(tmp_path: Path):
    """append_text (trials.csv's writer) refuses a symbolic link and a hard link."""
    from action_templates.files.outputs import append_text

    outside = tmp_path / "outside.csv"
    outside.write_text("keep\n")
    (tmp_path / "soft.csv").symlink_to(outside)
    os.link(outside, tmp_path / "hard.csv")
    for name in ("soft.csv", "hard.csv"):
        with pytest.raises(InputError, match="not written through"):
            append_text(tmp_path / name, "row\n")
    assert outside.read_text() == "keep\n"
    append_text(tmp_path / "new.csv", "a\n")
    append_text(tmp_path / "new.csv", "b\n")
    assert (tmp_path / "new.csv").read_text() == "a\nb\n"


def test_an_output_folder_replaces_a_planted_link(tmp_path: Path):
    from action_templates.files.outputs import subfolder

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (tmp_path / "waveforms").symlink_to(elsewhere)
    made = subfolder(tmp_path / "waveforms")
    assert made.is_dir() and not made.is_symlink() and elsewhere.is_dir()


def test_an_output_taken_by_a_folder_is_refused_before_the_work(tmp_path: Path, capsys):
    """recording.rrd a folder in an --out given --force: exit 2 in one line before any
    planning (nothing written, no recording segment left)."""
    out = tmp_path / "out"
    (out / "recording.rrd").mkdir(parents=True)
    assert main(["deploy-network", str(APOLLO), "--out", str(out), "--force"]) == 2
    line = _one_line(capsys)
    assert line.startswith(f"{out / 'recording.rrd'}: --out: is a folder, where this command")
    assert sorted(p.name for p in out.iterdir()) == ["recording.rrd"]


def test_force_removes_the_outputs_this_run_will_not_write(tmp_path: Path):
    """--force without --stationxml, --waveforms or a recording: the old stations.xml,
    waveforms/ and recording.rrd go (each said), so none is taken for this run's; the
    outputs this run writes and files of no command are kept for it to replace."""
    from action_templates.cli.network import deploy_outputs
    from action_templates.files.outputs import check_outputs

    (tmp_path / "waveforms").mkdir()
    (tmp_path / "waveforms" / "shot_00.mseed").write_bytes(b"old")
    for name in ("stations.xml", "recording.rrd", "report.json", "notes.txt"):
        (tmp_path / name).write_text("old")
    args = namedtuple("Args", "no_record stationxml waveforms")(True, False, False)
    removed = check_outputs(tmp_path, deploy_outputs(args), force=True)
    gone = {"stations.xml", "recording.rrd", "waveforms"}
    assert {p.name for p in removed} == gone
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt", "report.json"]
    (tmp_path / "stations.xml").write_text("old")
    assert check_outputs(tmp_path, deploy_outputs(args), force=False) == []
    assert (tmp_path / "stations.xml").exists()  # without --force nothing is removed


@pytest.mark.slow  # a deployment; a station's fault stays (test_deploy_network)
def test_a_failed_write_leaves_a_report_that_says_it_failed(tmp_path, capsys, monkeypatch):
    """map.png cannot be written after the deployment (as on a full disk): exit 2 in one
    line naming it, and report.json says the run failed writing its outputs, not
    'complete'."""
    import action_templates.execution.figure_worker as figure_worker
    import action_templates.execution.service as service

    def full(figure, path):
        raise InputError(path, None, "output", "cannot be written: No space left on device")

    # Drawn here (the worker, a process of its own, would write): tests/test_figure_worker.py
    # shows a figure the worker cannot write failing here the same way.
    monkeypatch.setattr(
        service, "FigureWorker", lambda start=True: figure_worker.FigureWorker(False)
    )
    monkeypatch.setattr(figure_worker, "save_figure", full)
    out = tmp_path / "out"
    assert main(["deploy-network", str(APOLLO), "--out", str(out), "--no-record"]) == 2
    error = capsys.readouterr().err.strip().splitlines()[-1]
    assert error == f"{out / 'map.png'}: output: cannot be written: No space left on device"
    report = json.loads((out / "report.json").read_text())
    assert report["state"] == "error" and not report["ok"]
    assert report["error"].startswith("failed writing the outputs: ")
    assert "map.png: output: cannot be written" in report["error"]
