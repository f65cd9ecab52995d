"""Robot files: every shipped arm's chain against PyBullet, mistakes in a robot file answered
in one line, nothing robot-specific in the package outside the code that reads robot files,
and the truth probe steering nothing."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from action_templates.cli import main
from action_templates.control.geometry import orientation_error, quat_multiply
from action_templates.description import robot as robot_files
from action_templates.description.robot import resolve_robot, shipped_robot_names
from action_templates.paths import PACKAGE_DIR, WORLDS_DIR
from action_templates.robot.kinematics import CORRECTION_RAD, DOWN, Kinematics
from action_templates.sim.arm import Arm
from action_templates.sim.world import World

ROBOTS = shipped_robot_names()


def test_three_robots_are_shipped_with_arms_of_six_and_seven_joints():
    assert {"iiwa_rover", "husky_panda", "rover_xarm6"} <= set(ROBOTS)
    assert {resolve_robot(name).dof for name in ROBOTS} == {6, 7}


def test_the_default_robot_is_the_one_worlds_robots_default_names(tmp_path, monkeypatch):
    shipped = robot_files.default_robot_name()
    assert shipped in ROBOTS and resolve_robot(None).name == shipped
    other = next(name for name in ROBOTS if name != shipped)
    (tmp_path / "default").write_text(f"{other}\n", encoding="utf-8")
    monkeypatch.setattr(robot_files, "DEFAULT_ROBOT_FILE", tmp_path / "default")
    assert resolve_robot(None).name == other


@pytest.mark.parametrize("name", ROBOTS)
def test_the_urdf_chain_matches_pybullets_arm(name: str):
    """The chain read from the URDF (no simulator) puts the docking face where PyBullet's
    own forward kinematics of the same URDF does, and its Jacobian is the chain's own
    finite difference, at random joint angles within the limits."""
    robot = resolve_robot(name)
    kinematics = Kinematics(robot)
    rng = np.random.default_rng(7)
    with World(9.80665) as world:
        arm = Arm(world.client, robot)
        arm.place(np.zeros(3), np.eye(3))  # the rover frame is the world's
        for _ in range(4):
            q = rng.uniform(0.9 * kinematics.lower_rad, 0.9 * kinematics.upper_rad)
            arm.reset(q)
            expected, orientation = arm.point_pose(kinematics.face)
            state = kinematics.state(q, kinematics.face)
            np.testing.assert_allclose(state.position, expected, atol=1e-6)
            assert abs(abs(float(np.dot(state.orientation, orientation))) - 1.0) < 1e-6
            h, numeric = 1e-6, np.zeros((6, robot.dof))
            for k in range(robot.dof):
                dq = np.zeros(robot.dof)
                dq[k] = h
                plus, minus = (
                    kinematics.state(q + dq, kinematics.face),
                    kinematics.state(q - dq, kinematics.face),
                )
                numeric[:3, k] = (plus.position - minus.position) / (2 * h)
                numeric[3:, k] = orientation_error(plus.orientation, minus.orientation) / (2 * h)
            np.testing.assert_allclose(state.jacobian, numeric, atol=1e-6)


@pytest.mark.parametrize("name", ROBOTS)
def test_every_arm_reaches_a_site_ahead_flange_down_from_its_own_ready_posture(name: str):
    kinematics = Kinematics(resolve_robot(name))
    tip = kinematics.nominal_tip
    q = kinematics.reach(np.array([0.55, 0.0, 0.0]), DOWN, tip, (0.0, 0.0, 0.0), 0.0)
    assert q is not None and len(q) == kinematics.robot.dof
    assert kinematics.reach(np.array([3.0, 0.0, 0.0]), DOWN, tip, (0.0, 0.0, 0.0), 0.0) is None


@pytest.mark.parametrize("name", ROBOTS)
def test_a_small_correction_of_the_pose_moves_the_joints_a_little(name: str):
    """An IMU realign's second move turns the flange by a fraction of a degree: solved near
    the arm's joints the answer is within 0.03 rad of them, still on the pose. From the
    ready posture alone the iiwa's answer for a tilt about the rover's x axis is the mirrored
    elbow and wrist, 4-5 rad away (what made each realign ~8 s longer). A move elsewhere
    keeps the plan's posture."""
    kinematics = Kinematics(resolve_robot(name))
    tip, base = kinematics.nominal_tip, (0.0, 0.0, 0.0)
    half = math.radians(0.2) / 2
    tilted = quat_multiply(np.array([math.sin(half), 0.0, 0.0, math.cos(half)]), DOWN)
    for x in (0.45, 0.55, 0.6):
        target = np.array([x, 0.0, 0.066])
        q = kinematics.reach(target, DOWN, tip, base, 0.0)
        assert q is not None
        near = kinematics.reach(target, tilted, tip, base, 0.0, near=q)
        assert near is not None and np.abs(near - q).max() < 0.03
        np.testing.assert_allclose(kinematics.state(near, tip).position, target, atol=1e-3)
        assert abs(abs(float(np.dot(kinematics.state(near, tip).orientation, tilted))) - 1) < 1e-8
        if name == "iiwa_rover":
            mirrored = kinematics.reach(target, tilted, tip, base, 0.0)
            assert mirrored is not None and np.abs(mirrored - q).max() > 4.0
    # A move between poses (not a correction) takes the posture plan time checked.
    away = np.array([0.3, 0.4, 0.25])
    planned = kinematics.reach(away, DOWN, tip, base, 0.0)
    assert planned is not None and np.abs(planned - q).max() > CORRECTION_RAD
    np.testing.assert_array_equal(kinematics.reach(away, DOWN, tip, base, 0.0, near=q), planned)


def _robot_file(tmp_path: Path, edit) -> Path:
    """Write the xArm rover's robot file with one mistake ``edit(text)`` made in it."""
    source = WORLDS_DIR / "robots" / "rover_xarm6.yaml"
    text = source.read_text().replace(
        "urdf: small_rover.urdf", f"urdf: {WORLDS_DIR / 'robots' / 'small_rover.urdf'}"
    )
    path = tmp_path / "mistake.yaml"
    path.write_text(edit(text))
    return path


@pytest.mark.parametrize(
    ("edit", "field", "said"),
    [
        (
            lambda t: t.replace("flange_link: link6", "flange_link: link9"),
            "arm.flange_link",
            "has no link 'link9'",
        ),
        (
            lambda t: t.replace("0.0, 0.3508, -0.8274, 0.0, 0.4766, 0.0]", "0.0, 0.3508, 0.0]"),
            "postures.ready.joints_rad",
            "3 joint angles for an arm of 6 joints",
        ),
        (
            lambda t: t.replace("deck_height_m: 0.20", "deck_height_m: 2.5"),
            "rover.rack_slots_m.0",
            "cannot point its flange down",
        ),
        (
            lambda t: t.replace("speed_m_s: 0.042", "speed_m_s: fast"),
            "rover.speed_m_s",
            "",
        ),
    ],
    ids=["unknown-link", "posture-length", "flange-cannot-point-down", "mistyped"],
)
def test_a_robot_file_with_a_mistake_is_one_line_naming_its_line_and_field(
    tmp_path: Path, capsys, edit, field: str, said: str
):
    path = _robot_file(tmp_path, edit)
    layout = WORLDS_DIR / "apollo14_ase.yaml"
    status = main(["plan", str(layout), "--robot", str(path)])  # in-process: no import to pay
    stderr = capsys.readouterr().err
    assert status == 2, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in stderr
    assert re.match(
        rf"{re.escape(str(path))}:\d+: {re.escape(field)}: .*{re.escape(said)}", lines[0]
    )


def test_an_unknown_robot_name_lists_the_shipped_ones(tmp_path: Path, capsys):
    assert main(["plan", "apollo14_ase", "--robot", "r2d2"]) == 2
    stderr = capsys.readouterr().err
    assert "unknown robot" in stderr
    assert all(name in stderr for name in ROBOTS)


def _package_sources() -> list[Path]:
    """Return the package's Python files outside the code that reads robot files."""
    return [
        p
        for p in PACKAGE_DIR.rglob("*.py")
        if "description" not in p.relative_to(PACKAGE_DIR).parts
    ]


def test_nothing_robot_specific_is_written_into_the_package():
    """No arm's name, no iiwa joint path, no 7-element joint posture literal outside the
    robot-file reader: the robot is what its file says."""
    seven_numbers = re.compile(
        r"[\[(]\s*(-?\d+\.?\d*(e-?\d+)?\s*,\s*){6}-?\d+\.?\d*(e-?\d+)?\s*[\])]"
    )
    found = []
    for path in _package_sources():
        text = path.read_text()
        for needle in ("iiwa", "lbr_", "panda", "xarm", "husky"):
            if needle in text.lower():
                found.append(f"{path.name}: {needle}")
        if seven_numbers.search(text):
            found.append(f"{path.name}: a 7-number literal")
    assert not found


def test_only_the_runtime_and_the_simulator_touch_the_simulated_world():
    """Process models, the executor, the experiment and the recorder act through the
    robot's parts, never through ``.scene``."""
    touching = [
        f"{p.relative_to(PACKAGE_DIR)}:{i}"
        for p in _package_sources()
        if p.relative_to(PACKAGE_DIR).parts[0] not in ("robot", "sim")
        for i, line in enumerate(p.read_text().splitlines(), 1)
        if re.search(r"(?<!sim)\.scene\b", line)
    ]
    assert not touching


def _one_station_layout(tmp_path: Path) -> Path:
    data = yaml.safe_load((WORLDS_DIR / "apollo14_ase.yaml").read_text())
    data["receivers"] = data["receivers"][:1]
    data.pop("survey", None)
    path = tmp_path / "one.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _deploy(layout: Path, out: Path):
    from action_templates.execution.service import deploy_network
    from action_templates.network.layout import load_layout
    from action_templates.planning.planner import plan_network
    from action_templates.templates.registry import load_registry

    registry = load_registry()
    return deploy_network(plan_network(load_layout(layout), registry), registry, output_dir=out)


def test_the_truth_steers_nothing(tmp_path: Path, monkeypatch):
    """A deployment whose truth probe answers NaN for every ``true_…`` value takes the same
    steps to the same sensed measurements as one that sees the truth."""
    from action_templates.robot import runtime
    from action_templates.robot.truth import TruthProbe

    layout = _one_station_layout(tmp_path)
    seeing = _deploy(layout, tmp_path / "seeing")
    monkeypatch.setattr(runtime, "TruthProbe", lambda scene: TruthProbe(scene, blind=True))
    blind = _deploy(layout, tmp_path / "blind")

    def sensed(run):
        return [
            (s.action, s.ok, {k: v for k, v in s.measurements.items() if not k.startswith("true_")})
            for s in run.steps
        ]

    assert [s.action for s in seeing.steps] == [s.action for s in blind.steps]
    assert sensed(seeing) == sensed(blind)
    true_values = [
        v for s in blind.steps for k, v in s.measurements.items() if k.startswith("true_")
    ]
    assert true_values and all(math.isnan(v) for v in true_values)
    assert any(
        not math.isnan(v)
        for s in seeing.steps
        for k, v in s.measurements.items()
        if k.startswith("true_")
    )


@pytest.mark.parametrize("name", ROBOTS)
def test_every_robots_urdfs_load_in_rerun(tmp_path: Path, name: str):
    """The recorder draws each robot's own arm and rover: rerun's URDF reader takes them,
    every mesh found (the Husky's ROS substitutions resolved to their defaults, the Panda's
    and the xArm's package:// names found from their URDF's folder)."""
    import rerun.urdf as rru

    from action_templates.description.urdf import plain_urdf

    robot = resolve_robot(name)
    for urdf in (robot.arm_urdf, robot.rover.urdf):
        plain = plain_urdf(urdf, tmp_path)
        text = plain.read_text()
        assert "$(" not in text and "package://" not in text
        meshes = re.findall(r'<mesh filename="([^"]+)"', text)
        assert all((plain.parent / mesh).is_file() for mesh in meshes)  # absolute stays
        tree = rru.UrdfTree.from_file_path(str(plain))
        assert any("/visual_geometries/" in chunk.entity_path for chunk in tree.stream())
