"""The robot runtime: one object per concern, composed over a simulated world.

:class:`Robot` stands between the simulated world (:class:`~..sim.scene.DeploymentScene`, the
truth) and what acts on it (process models, the insertion experiment, tests, benchmarks). It
is made of parts that each keep their own state:

* :attr:`Robot.kinematics` and :attr:`Robot.geometry` — the arm's serial chain from its
  URDF, forward and inverse, and its reach over the rover's map and rack
  (:mod:`.kinematics`: no simulator, what the planner uses too);
* :attr:`Robot.belief` — the odometry error and the localisation filter (:mod:`.belief`);
* :attr:`Robot.perception` — the force sensor, the IMUs, sightings and cameras
  (:mod:`.perception`), every reading in the believed world;
* :attr:`Robot.motion` — the one 1 kHz loop (:mod:`.loop`), the only code that steps the
  simulation;
* :attr:`Robot.end_effector` — docking, holding, letting go (:mod:`.end_effector`);
* :attr:`Robot.truth` — the read-only probe of the simulator's truth for ``true_…``
  measurements (:mod:`.truth`), which steers nothing.

What is left on :class:`Robot` itself are the verbs that cross concerns (driving: the arm
folds, the base moves, the belief drifts) and the world's life cycle (the soil under a
spike, the rack, a deployed geophone leaving the dynamics). Each noise source draws from its
own stream (:mod:`..noise`). Lengths in m, angles in rad, forces in N, times in s.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from ..control.state import RobotState
from ..noise import generator, noise_streams
from ..sim.arm import StateReader
from ..sim.drive import Drive
from ..sim.force_sensor import DEPLOYMENT_FORCE_SENSOR, ForceSensor, ForceSensorModel
from ..sim.motion import MotionTape
from ..sim.scene import DeploymentScene
from ..sim.soil_plant import PlantConfig
from .belief import Belief
from .controllers import impedance_gains
from .end_effector import EndEffector
from .kinematics import Kinematics, RobotGeometry
from .localisation import Beacon
from .loop import MotionLoop
from .perception import Perception
from .truth import TruthProbe

Vector = NDArray[np.float64]


class Robot:
    """The robot as its software sees it, acting on a simulated world."""

    def __init__(
        self,
        scene: DeploymentScene,
        odometry_drift: float | None = None,
        force_sensor: ForceSensorModel = DEPLOYMENT_FORCE_SENSOR,
        seed: int = 0,
        beacon: Beacon | None = None,
    ) -> None:
        """Compose the robot of ``scene.robot`` over ``scene``; ``odometry_drift`` (per metre
        driven, 1 σ per axis) defaults to the robot file's; ``seed`` seeds every noise
        stream of the robot (the world's own are the scene's)."""
        #: The simulated world (for the simulator's side and tests; process models never
        #: touch it: they act through the parts below).
        self.scene = scene
        self.description = scene.robot
        self.kinematics = Kinematics(scene.robot)
        #: The arm's reach over the rover's map and rack: what plan time asks too.
        self.geometry = RobotGeometry(self.kinematics, self.height_at, scene.rack_capacity)
        streams = noise_streams(seed)
        drift = scene.robot.rover.odometry_drift if odometry_drift is None else odometry_drift
        self.belief = Belief(
            drift, beacon, generator(streams["odometry"]), generator(streams["beacon"])
        )
        sensor = ForceSensor(force_sensor, generator(streams["force_sensor"]))
        self.end_effector = EndEffector(scene, self.kinematics.face, sensor)
        self.perception = Perception(scene, self.belief, self.end_effector)
        #: The impedance gains of the robot file (its stiffness, damping, null space).
        self.gains = impedance_gains(scene.robot)
        self.motion = MotionLoop(scene, self.state_reader, self.reach, self.gains)
        self.truth = TruthProbe(scene)
        scene.arm.reset(self.kinematics.stowed)

    @property
    def name(self) -> str:
        """Return the robot's name (its robot file's)."""
        return self.description.name

    @property
    def time_s(self) -> float:
        """Return the simulated time, s."""
        return self.scene.time_s

    @property
    def timestep_s(self) -> float:
        """Return the control (and simulation) step, s."""
        return self.scene.timestep_s

    def close(self) -> None:
        """Shut the simulated world down."""
        self.scene.close()

    # -- where the rover believes it is, and what the arm reaches from there ---------------
    @property
    def base_pose(self) -> tuple[float, float, float]:
        """Return where the rover believes its base stands: x, y (m), yaw (rad)."""
        return self.belief.believed_pose(self.scene.base_pose)

    def height_at(self, x: float, y: float) -> float:
        """Return the ground's height in the rover's map, m."""
        return float(self.scene.height_at(x, y))

    def down(self, yaw: float | None = None) -> Vector:
        """Return the flange-down orientation turned with a base heading (default the rover's)."""
        return self.geometry.down(self.base_pose[2] if yaw is None else yaw)

    def tool_point(self) -> Vector:
        """Return the controlled point in the flange frame: the held spike's tip, or the face."""
        held = self.end_effector.held
        return self.kinematics.face if held is None else held.tip_in_flange()

    def reach(
        self,
        position: Vector,
        orientation: Vector,
        point: Vector | None = None,
        base_pose: tuple[float, float, float] | None = None,
        near: Vector | None = None,
    ) -> Vector | None:
        """Return joint angles putting a tool point at a believed pose, or None if out of reach.

        ``point`` is in the flange frame (default: the current tool point); ``base_pose`` is
        a believed base pose (default: where the rover believes it stands); ``near``, joint
        angles the answer should stay near (:meth:`.kinematics.Kinematics.reach`)."""
        point = self.tool_point() if point is None else np.asarray(point, dtype=float)
        base_pose = self.base_pose if base_pose is None else base_pose
        return self.geometry.reach(position, orientation, point, base_pose, near)

    @property
    def beacon(self) -> Beacon | None:
        """Return the lander's beacon the rover can sight, or None (as plan time sees it)."""
        return self.belief.beacon

    def rack_faces(self, base_pose: tuple[float, float, float]) -> list[Vector]:
        """Return the docking faces of the rack's slots for a believed base pose, m (as
        :class:`.kinematics.RobotGeometry` answers it at plan time)."""
        return self.geometry.rack_faces(base_pose)

    def robot_state(self) -> RobotState:
        """Return the controller's view of the arm at the tool point, in the believed world,
        with the wrist sensor's tared vertical force (0 with nothing held)."""
        return self.state_reader().read()

    def state_reader(self) -> StateReader:
        """Return a function that reads :meth:`robot_state` now, each time it is called,
        for what is held now (its tool point, its sensor): what the 1 kHz loop takes once a
        motion (:meth:`.arm.Arm.state_reader`)."""
        held = self.end_effector.held
        arm, offset = self.scene.arm, self.belief.odometry_error  # changed in place only
        if held is None:
            return arm.state_reader(self.kinematics.face, offset)
        return arm.state_reader(held.tip_in_flange(), offset, self.perception.force_reader())

    # -- verbs across concerns ---------------------------------------------------------------
    def drive(self, yaw: float, way: Sequence[tuple[float, float]]) -> tuple[float, float]:
        """Fold the arm and drive the base along believed waypoints ``way`` (m; the first is
        where the rover believes it stands, the last its goal), ending at heading ``yaw``
        (rad); return the distance driven (m) and the drive's time (s; the arm's folding
        and settling left out).

        The belief drifts along the way (:meth:`.belief.Belief.drive`); the drive takes
        simulated time (:class:`~..sim.drive.Drive` at the rover's speed and turning radius).
        """
        self.motion.move_joints(self.kinematics.stowed)
        driven, true_way = self.belief.drive(way)
        rover = self.description.rover
        drive = Drive.along(
            self.scene.base_pose, true_way, yaw, rover.speed_m_s, rover.turn_radius_m
        )
        self.scene.travel(drive)
        self.motion.idle(0.1)
        return driven, drive.duration_s

    def localise(self, samples: int) -> int:
        """Sight the lander's beacon ``samples`` times from where the base truly stands (the
        beacon's range and bearing are measured there); return how many sightings there were."""
        return self.belief.localise(np.array(self.scene.base_pose[:2]), samples)

    def release_and_retreat(
        self, retreat_m: float, settle_s: float, kick_nms: Vector | None = None
    ) -> str:
        """Release, back the flange straight up by ``retreat_m`` at 0.1 m/s, hold ``settle_s``."""
        name = self.end_effector.release(kick_nms)
        state = self.robot_state()
        self.motion.line(state.position + np.array([0.0, 0.0, retreat_m]), state.orientation, 0.1)
        self.motion.idle(settle_s)
        return name

    # -- the world's life cycle ----------------------------------------------------------------
    def start_soil(
        self, name: str, plant_config: PlantConfig | None = None, restart: bool = True
    ) -> None:
        """Let the soil act on geophone ``name``'s spike from now on, at the site under its
        tip; with ``restart`` False, a soil already acting is kept."""
        if restart or name not in self.scene.plants:
            self.scene.start_soil(name, plant_config)

    def stop_soil(self, name: str) -> None:
        """Stop the soil acting on geophone ``name`` (its spike is being pulled out)."""
        self.scene.stop_soil(name)

    def in_rack(self, name: str) -> bool:
        """Return whether the rover's rack holds geophone ``name`` (its inventory)."""
        return name in self.scene.rack

    def load_rack(self, name: str) -> int | None:
        """Have the lander load geophone ``name`` into a free rack slot; return the slot, or
        None when the rack is full."""
        return self.scene.load_into_rack(name)

    def leave_dynamics(self, name: str) -> None:
        """Take a released, settled geophone out of the dynamic simulation (it stays put)."""
        self.scene.freeze(name)

    def place_arm(self, joints: Vector) -> None:
        """Set the arm's joints at once, at rest (a laboratory's set-up: the bench, tests)."""
        self.scene.arm.reset(joints)

    def motion_tape(self) -> MotionTape:
        """Return a tape sampling the world's motion for an observer (none: no cost)."""
        return MotionTape.attach(self.scene)
