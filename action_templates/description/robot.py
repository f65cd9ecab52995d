"""A robot file: one rover with its arm, described as data (``kind: robot``).

What a robot is — the arm's URDF, its base and flange links, where it is mounted, the
tool it carries, its postures, the controllers' arm-dependent defaults, the rover's looks,
size, speed, turning, odometry, rack and mast camera — is read here, in one place,
and nowhere else in the project. The templates never name a robot: the same templates run
on every robot file (``worlds/robots/``).

Frames: the rover frame has its origin on the ground under the rover's reference point,
x forward, y left, z up. The flange link's z axis is the tool axis; the docking face sits
on it. Lengths in m, angles in rad unless named ``_deg``, torques in N·m.
"""

from __future__ import annotations

import importlib.util
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..paths import WORLDS_DIR
from ..yamlio import Document, brief, check_path_text, load_document, validate
from .urdf import ArmModel, KinematicTree, UrdfError, read_urdf, rpy_matrix

Vector = NDArray[np.float64]
ROBOTS_DIR = WORLDS_DIR / "robots"
#: The file naming the shipped robot a layout runs on unless it names another (one line).
DEFAULT_ROBOT_FILE = ROBOTS_DIR / "default"


@dataclass(frozen=True)
class NullSpace:
    """The posture spring of a redundant arm: N·m/rad and N·m·s/rad."""

    stiffness_nm_rad: float
    damping_nms_rad: float


@dataclass(frozen=True)
class ControllerDefaults:
    """The controllers' gains that depend on the arm: Cartesian stiffness (N/m,
    N·m/rad), the damping ratio, and the null-space spring (None: no null space)."""

    translational_n_m: tuple[float, float, float]
    rotational_nm_rad: tuple[float, float, float]
    damping_ratio: float
    null_space: NullSpace | None


@dataclass(frozen=True)
class Posture:
    """A posture by joint angles (rad) or by the docking face's point in the rover frame
    (m), the flange pointing down, which the runtime solves for."""

    joints_rad: tuple[float, ...] | None = None
    tool_xyz_m: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class RoverDescription:
    """The rover: its looks (a visual URDF placed at ``urdf_xyz_m`` in the rover frame),
    footprint (length, width, m), deck height (m), speed (m/s), how far a wheel rolls a
    radian of a turn on the spot (m), the odometry's 1 σ error per metre driven, the rack's
    slots (docking faces, rover frame, m) and the mast camera's eye (rover frame x, y and
    the height above the deck, m). The geophones' IMUs are the geophone's (its object
    class's ``imu_noise_deg``, ``imu_bias_deg``), not the rover's."""

    urdf: Path
    urdf_xyz_m: tuple[float, float, float]
    footprint_m: tuple[float, float]
    deck_height_m: float
    speed_m_s: float
    turn_radius_m: float
    odometry_drift: float
    rack_slots_m: tuple[tuple[float, float, float], ...]
    mast_camera_xyz_m: tuple[float, float, float]

    @property
    def rack_capacity(self) -> int:
        """Return how many geophones the rack holds."""
        return len(self.rack_slots_m)


@dataclass(frozen=True)
class RobotDescription:
    """One robot file, read and checked."""

    name: str
    description: str
    path: Path
    arm_urdf: Path
    base_link: str
    flange_link: str
    #: The base link's frame in the rover frame: rotation and position (m).
    mount_rotation: Vector
    mount_position: Vector
    arm: ArmModel
    #: The URDF's links and joints (the simulator loads the whole file).
    tree: KinematicTree
    torque_limits_nm: Vector
    dock_face_m: Vector
    end_effectors: tuple[str, ...]
    ready: Posture
    stowed: Posture
    controller: ControllerDefaults
    rover: RoverDescription
    #: The file's lines, for errors found after it was read (:meth:`line_of`).
    document: Document = field(compare=False, repr=False, default=None)  # type: ignore[assignment]

    def line_of(self, path: tuple[str | int, ...]) -> int | None:
        """Return the robot file's line of a field (None when it was built in code)."""
        return None if self.document is None else self.document.line_of(path)

    @property
    def dof(self) -> int:
        """Return the arm's number of joints."""
        return self.arm.dof

    def arm_root_in_rover(self) -> tuple[Vector, Vector]:
        """Return the arm URDF's root link frame in the rover frame (rotation, position m):
        the mount places the base link, which may hang below the root by fixed joints."""
        fixed_rotation, fixed_position = self.tree.fixed_transform(self.tree.root, self.base_link)
        rotation = self.mount_rotation @ fixed_rotation.T
        return rotation, self.mount_position - rotation @ fixed_position


def _urdf_path(doc: Document, where: tuple[str, ...], text: str) -> Path:
    """Return a URDF named relative to the robot file, or a file of pybullet_data (found
    without importing it)."""
    check_path_text(doc.path, doc.line_of(where), ".".join(where), text)
    local = (doc.path.parent / text).resolve()
    if local.is_file():
        return local
    spec = importlib.util.find_spec("pybullet_data")
    if spec is not None and spec.submodule_search_locations:
        shipped = Path(next(iter(spec.submodule_search_locations))) / text
        if shipped.is_file():
            return shipped
    raise doc.error(where, f"no such file {brief(text, 80)} (here or in pybullet_data)")


def _xyz(values) -> tuple[float, float, float]:
    return (float(values[0]), float(values[1]), float(values[2]))


def _posture(doc: Document, name: str, dof: int) -> Posture:
    data = doc.data["postures"][name]
    if "joints_rad" in data:
        joints = tuple(float(v) for v in data["joints_rad"])
        if len(joints) != dof:
            raise doc.error(
                ("postures", name, "joints_rad"),
                f"{len(joints)} joint angles for an arm of {dof} joints",
            )
        return Posture(joints_rad=joints)
    return Posture(tool_xyz_m=_xyz(data["tool_xyz_m"]))


def robot_from_document(doc: Document) -> RobotDescription:
    """Build a :class:`RobotDescription` from a parsed robot file, checking it."""
    validate(doc, "robot")
    data = doc.data
    arm_data, tool, rover = data["arm"], data["tool"], data["rover"]
    arm_urdf = _urdf_path(doc, ("arm", "urdf"), arm_data["urdf"])
    try:
        tree = read_urdf(arm_urdf)
    except UrdfError as exc:
        raise doc.error(("arm", "urdf"), str(exc)) from None
    for key in ("base_link", "flange_link"):
        if arm_data[key] not in tree.links:
            known = brief(", ".join(tree.links), 160)
            raise doc.error(
                ("arm", key), f"{arm_urdf.name} has no link {arm_data[key]!r} ({known})"
            )
    try:
        model = tree.arm(arm_data["base_link"], arm_data["flange_link"])
    except UrdfError as exc:
        raise doc.error(("arm", "flange_link"), str(exc)) from None
    limits = arm_data.get("torque_limits_nm")
    if limits is None:
        if np.any(model.effort_nm <= 0):
            raise doc.error(
                ("arm", "torque_limits_nm"),
                f"{arm_urdf.name} gives no effort limit for every joint: give them here",
            )
        torque_limits = model.effort_nm.copy()
    else:
        if len(limits) != model.dof:
            raise doc.error(
                ("arm", "torque_limits_nm"),
                f"{len(limits)} limits for an arm of {model.dof} joints",
            )
        torque_limits = np.array([float(v) for v in limits])
    mount = arm_data["mount"]
    deck = float(rover["deck_height_m"])
    rpy = [math.radians(float(v)) for v in mount.get("rpy_deg", (0.0, 0.0, 0.0))]
    x, y, z = _xyz(mount["xyz_m"])
    null_space = data["controller"]["null_space"]
    if model.dof <= 6 and null_space is not None:
        raise doc.error(
            ("controller", "null_space"),
            f"an arm of {model.dof} joints has no null space: give null",
        )
    if model.dof > 6 and null_space is None:
        raise doc.error(
            ("controller", "null_space"),
            f"an arm of {model.dof} joints is redundant: give its null-space spring",
        )
    controller = data["controller"]
    slots = tuple(_xyz(s) for s in rover["rack_slots_m"])
    return RobotDescription(
        name=data["name"],
        description=data["description"],
        path=doc.path,
        arm_urdf=arm_urdf,
        base_link=arm_data["base_link"],
        flange_link=arm_data["flange_link"],
        mount_rotation=rpy_matrix(*rpy),
        mount_position=np.array([x, y, deck + z]),
        arm=model,
        tree=tree,
        torque_limits_nm=torque_limits,
        dock_face_m=np.array(_xyz(tool["dock_face_xyz_m"])),
        end_effectors=tuple(tool["end_effectors"]),
        ready=_posture(doc, "ready", model.dof),
        stowed=_posture(doc, "stowed", model.dof),
        controller=ControllerDefaults(
            _xyz(controller["translational_stiffness_n_m"]),
            _xyz(controller["rotational_stiffness_nm_rad"]),
            float(controller["damping_ratio"]),
            None
            if null_space is None
            else NullSpace(
                float(null_space["stiffness_nm_rad"]), float(null_space["damping_nms_rad"])
            ),
        ),
        rover=RoverDescription(
            urdf=_urdf_path(doc, ("rover", "urdf"), rover["urdf"]),
            urdf_xyz_m=_xyz(rover.get("urdf_xyz_m", (0.0, 0.0, 0.0))),
            footprint_m=(float(rover["footprint_m"][0]), float(rover["footprint_m"][1])),
            deck_height_m=deck,
            speed_m_s=float(rover["speed_m_s"]),
            turn_radius_m=float(rover["turn_radius_m"]),
            odometry_drift=float(rover["odometry_drift"]),
            rack_slots_m=slots,
            mast_camera_xyz_m=_xyz(rover["mast_camera_xyz_m"]),
        ),
        document=doc,
    )


def load_robot(path: str | Path) -> RobotDescription:
    """Read the robot file at ``path``; raise :class:`InputError` on any mistake in it.

    Beyond the schema, the arm must be able to do what every template asks of it: the
    runtime checks its postures and reach when it builds the robot
    (:func:`~..robot.kinematics.check_robot`)."""
    doc = load_document(path)
    if isinstance(doc.data, dict) and doc.data.get("kind") not in (None, "robot"):
        raise doc.error(("kind",), f"this is a {brief(doc.data.get('kind'))} file, not a robot")
    return robot_from_document(doc)


def shipped_robot_names() -> list[str]:
    """Return the names of the robot files in ``worlds/robots/``."""
    return sorted(p.stem for p in ROBOTS_DIR.glob("*.yaml"))


def default_robot_name() -> str:
    """Return the name of the shipped robot a layout runs on unless it names another, as
    ``worlds/robots/default`` gives it (:data:`DEFAULT_ROBOT_FILE`)."""
    return DEFAULT_ROBOT_FILE.read_text(encoding="utf-8").strip()


def resolve_robot(name_or_path: str | Path | None) -> RobotDescription:
    """Load a robot given a file path or the name of a shipped one (default:
    :func:`default_robot_name`)."""
    text = default_robot_name() if name_or_path is None else str(name_or_path)
    if text in shipped_robot_names():
        return _shipped(text)
    check_path_text(brief(text, 40), None, "robot", text)
    candidate = Path(text)
    if candidate.suffix in (".yaml", ".yml") or candidate.exists():
        return load_robot(candidate)
    known = ", ".join(shipped_robot_names())
    raise InputError(text[:200], None, "robot", f"unknown robot (shipped: {known})")


_SHIPPED: dict[str, RobotDescription] = {}


def _shipped(name: str) -> RobotDescription:
    """Return a shipped robot, read once per process."""
    if name not in _SHIPPED:
        _SHIPPED[name] = load_robot(ROBOTS_DIR / f"{name}.yaml")
    return _SHIPPED[name]
