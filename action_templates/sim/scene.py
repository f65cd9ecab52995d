"""The simulated world of a deployment: a rover with the arm and a geophone rack, on the ground.

This is the truth only — what the robot believes and how it moves is the runtime's
(:mod:`action_templates.robot`). The ground is a height function (flat by default, a
generated terrain for a network). The rover's base is moved kinematically
(:meth:`DeploymentScene.set_base_pose`: no wheel-soil simulation); the arm's dynamics are
simulated at 1 kHz. Geophones stand in rack slots (held there by the rack), are docked to the
flange by the end effector, and are acted on by a soil plant from the moment their tip
reaches the surface. Lengths in m, angles in rad unless named ``_deg``, forces in N.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterator

import numpy as np
from numpy.typing import NDArray

from ..bodies import GeophoneGeometry
from ..control.geometry import axis_angle_quaternion, quat_to_matrix, rotate_z, yaw_quaternion
from ..description.robot import RobotDescription
from ..noise import generator, noise_streams
from ..soil.plant_truth import PlantTruth
from .arm import Arm
from .bullet import pybullet
from .camera import ground_patch
from .drive import Drive
from .geophone import Geophone
from .imu import Imu
from .motion import MotionTape
from .soil_plant import PlantConfig, SoilPlant
from .world import World

Vector = NDArray[np.float64]
#: The hand's release kick: σ of the angular impulse about each horizontal axis, N·m·s.
HAND_KICK_SIGMA_NMS = 0.006
#: The hand's grasp: σ of the tilt it seats the geophone with, degrees.
HAND_GRASP_TILT_SIGMA_DEG = 2.0
#: The camera's ground patch: side and grid step, m.
GROUND_PATCH_SIZE_M, GROUND_PATCH_RESOLUTION_M = 3.0, 0.05


#: Half the span over which a site's surface plane is taken from the terrain, m.
SLOPE_STEP_M = 0.05


class DeploymentScene:
    """The simulated rover, arm, rack, geophones and soil: the world's truth."""

    def __init__(
        self,
        robot: RobotDescription,
        gravity_m_s2: float,
        truth_at: Callable[[float, float], PlantTruth],
        geophones: list[str],
        end_effector: str = "docking",
        seed: int = 0,
        imu_noise_deg: float = 0.05,
        imu_bias_deg: float = 0.2,
        height_at: Callable[[float, float], float] | None = None,
        rack_capacity: int | None = None,
    ) -> None:
        if end_effector not in robot.end_effectors:
            carried = ", ".join(robot.end_effectors)
            raise ValueError(f"{robot.name} carries no {end_effector!r} (it carries: {carried})")
        slots = robot.rover.rack_capacity
        capacity = slots if rack_capacity is None else rack_capacity
        if capacity > slots or len(geophones) > capacity:
            raise ValueError(f"the rack of {robot.name} holds at most {slots} geophones")
        self.robot = robot
        self.world = World(gravity_m_s2)
        self.gravity_m_s2 = gravity_m_s2
        streams = noise_streams(seed)
        self._imu_stream = streams["imu"]
        #: The hand's grasp tilt and release kick.
        self._hand_rng = generator(streams["hand"])
        self.end_effector = end_effector
        self.truth_at = truth_at
        self.height_at = height_at or (lambda x, y: 0.0)
        self.arm = Arm(self.world.client, robot)
        self.base_pose = (0.0, 0.0, 0.0)
        self.arm.place(np.array([0.0, 0.0, self.height_at(0.0, 0.0)]), np.eye(3))
        self.geophones: dict[str, Geophone] = {}
        self.imus: dict[str, Imu] = {}
        self.plants: dict[str, SoilPlant] = {}
        #: Deployed geophones out of the dynamic simulation: their soil plants, kept.
        self.frozen: dict[str, SoilPlant | None] = {}
        self.rack: dict[str, int] = {}
        self.rack_capacity = capacity
        self._imu_noise_deg, self._imu_bias_deg = imu_noise_deg, imu_bias_deg
        for name in geophones:
            self.load_into_rack(name)
        self.time_s = 0.0
        #: A motion tape sampling the scene for observers (:mod:`.motion`), if attached.
        self.tape: MotionTape | None = None

    @property
    def timestep_s(self) -> float:
        """Return the simulation's step, s."""
        return self.world.timestep_s

    # -- the rack --------------------------------------------------------------------------
    def free_slot(self) -> int | None:
        """Return the first free rack slot, or None when the rack is full."""
        used = set(self.rack.values())
        return next((i for i in range(self.rack_capacity) if i not in used), None)

    def load_into_rack(self, name: str) -> int | None:
        """Put a new geophone ``name`` upright into a free slot; return the slot."""
        slot = self.free_slot()
        if slot is None:
            return None
        position, orientation = self.slot_pose(slot)
        # The rack holds it rigidly: out of the dynamic simulation until it is grasped (a
        # geophone held in a slot by a constraint cost every step 3.9 µs).
        self.add_geophone(name, position, orientation).freeze()
        self.rack[name] = slot
        return slot

    def add_geophone(self, name: str, position: Vector, orientation: Vector) -> Geophone:
        """Create geophone ``name`` with its housing at a pose (m, quaternion), free."""
        geophone = Geophone(self.world.client, position, orientation)
        self.geophones[name] = geophone
        self.imus[name] = Imu(
            geophone, self._imu_noise_deg, self._imu_bias_deg, generator(self._imu_stream)
        )
        return geophone

    # -- geometry --------------------------------------------------------------------------
    def rover_to_world(
        self, point: Vector, base_pose: tuple[float, float, float] | None = None
    ) -> Vector:
        """Return a point of the rover frame (origin on the ground under the arm) in the world,
        the rover where it stands or at ``base_pose`` (x, y m, yaw rad)."""
        x, y, yaw = self.base_pose if base_pose is None else base_pose
        return np.array([x, y, self.height_at(x, y)]) + rotate_z(point, yaw)

    def slot_pose(
        self, slot: int, base_pose: tuple[float, float, float] | None = None
    ) -> tuple[Vector, Vector]:
        """Return the housing pose of a geophone standing upright in rack slot ``slot``, the
        rover where it stands or at ``base_pose``."""
        base_pose = self.base_pose if base_pose is None else base_pose
        face = self.rover_to_world(np.array(self.robot.rover.rack_slots_m[slot]), base_pose)
        geometry = GeophoneGeometry()
        return face - np.array([0.0, 0.0, geometry.dock_face_z]), yaw_quaternion(base_pose[2])

    def set_base_pose(self, x: float, y: float, yaw: float) -> None:
        """Move the rover (and the arm and rack with it) to a true ground pose."""
        self.base_pose = (x, y, yaw)
        self.arm.place(np.array([x, y, self.height_at(x, y)]), quat_to_matrix(yaw_quaternion(yaw)))
        for name, slot in self.rack.items():
            self.geophones[name].place_frozen(*self.slot_pose(slot))

    def travel(self, drive: Drive) -> None:
        """Drive the rover along ``drive`` (:class:`~.drive.Drive`, from where it stands),
        taking the drive's time in simulated time.

        The drive is kinematic: nothing is stepped on the way (the arm is stowed, the rack's
        geophones ride in their slots, planted ones are frozen or stand still); the clock
        advances and an attached motion tape samples the way (:meth:`MotionTape.travel`).
        """
        if self.tape is not None:
            self.tape.travel(self, drive)
        self.time_s += drive.duration_s
        self.set_base_pose(*drive.end)

    # -- stepping --------------------------------------------------------------------------
    def step(self, torque: Vector) -> None:
        """Let every soil plant act, apply ``torque`` to the arm and advance one step."""
        self.stepper()(torque)

    def stepper(self, clipped: bool = False) -> Callable[[Vector], None]:
        """Return a function that does :meth:`step`, what it needs looked up once: the soil
        plants acting now, the arm's torque command (:meth:`.arm.Arm.torque_command`; with
        ``clipped``, one for torques clipped already), the world's step. The 1 kHz loop
        takes one a motion (nothing starts or stops a plant, freezes or thaws a geophone
        during one); a tape attached is looked for every step."""
        plants = tuple(plant.stepper() for plant in self.plants.values())
        apply_torque, advance, timestep = (
            self.arm.torque_command(clipped),
            self.world.step,
            self.timestep_s,
        )

        def step(torque: Vector) -> None:
            for plant in plants:
                plant()
            apply_torque(torque)
            advance()
            self.time_s += timestep
            tape = self.tape
            if tape is not None and self.time_s >= tape.due_s:
                tape.sample(self)

        return step

    # -- deployed geophones out of the loop ---------------------------------------------------
    def freeze(self, name: str) -> None:
        """Take a deployed, settled geophone out of the dynamic simulation: its body static
        where it stands, its soil plant (and the soil's memory of it) kept aside, so the
        steps that follow cost nothing for it."""
        if name in self.frozen:
            return
        self.frozen[name] = self.plants.pop(name, None)
        self.geophones[name].freeze()

    def thaw(self, name: str) -> None:
        """Put a frozen geophone back into the dynamic simulation, its soil as it was."""
        if name not in self.frozen:
            return
        plant = self.frozen.pop(name)
        self.geophones[name].thaw()
        if plant is not None:
            self.plants[name] = plant

    # -- the end effector ------------------------------------------------------------------
    def grasp(self, name: str) -> None:
        """Dock geophone ``name`` to the flange (taking it out of the rack if it is there).

        With ``hand`` the fingers seat it with a random tilt in the grasp (σ 2° about a
        random horizontal axis, an assumption); the docking interface seats it exactly.
        """
        self.thaw(name)  # a later step that touches a deployed geophone wakes it
        geophone = self.geophones[name]
        if name in self.rack:  # out of its slot, into the dynamic simulation
            geophone.thaw()
            del self.rack[name]
        offset = np.array([0.0, 0.0, 0.0, 1.0])
        if self.end_effector == "hand":
            heading = self._hand_rng.uniform(0, 2 * math.pi)
            angle = math.radians(self._hand_rng.normal(0.0, HAND_GRASP_TILT_SIGMA_DEG))
            axis = np.array([math.cos(heading), math.sin(heading), 0.0])
            offset = axis_angle_quaternion(axis, angle)
        geophone.dock(self.arm, grasp_offset=offset)

    def dock_new(self, name: str) -> Geophone:
        """Create geophone ``name`` already docked to the flange (a laboratory hand-over)."""
        position, orientation = Geophone.docked_pose(self.arm)
        geophone = self.add_geophone(name, position, orientation)
        geophone.dock(self.arm)
        return geophone

    def release(self, name: str, kick_nms: Vector | None = None) -> None:
        """Let go of geophone ``name``.

        ``kick_nms`` (N·m·s about world x, y, z) is the angular impulse the opening end
        effector gives the housing. By default the docking interface releases cleanly and
        the hand kicks: the adhesion between rubber fingers and housing the paper saw, an
        impulse with σ 6 mN·m·s about each horizontal axis (an assumption).
        """
        geophone = self.geophones[name]
        geophone.release(self.arm)
        if kick_nms is None and self.end_effector == "hand":
            kick_nms = np.array([*self._hand_rng.normal(0.0, HAND_KICK_SIGMA_NMS, 2), 0.0])
        if kick_nms is not None and np.any(kick_nms):
            geophone.kick(np.asarray(kick_nms, dtype=float), self.world.timestep_s)

    def start_soil(self, name: str, plant_config: PlantConfig | None = None) -> SoilPlant:
        """Let the soil act on geophone ``name`` from now on, with the truth at its site and
        the surface the terrain's plane there."""
        self.thaw(name)
        geophone = self.geophones[name]
        x, y, _ = geophone.tip()
        step = SLOPE_STEP_M  # the terrain's local plane, by central differences
        gradient = (
            (self.height_at(x + step, y) - self.height_at(x - step, y)) / (2 * step),
            (self.height_at(x, y + step) - self.height_at(x, y - step)) / (2 * step),
        )
        plant = SoilPlant(
            geophone, self.truth_at(x, y), self.height_at(x, y), plant_config, gradient
        )
        self.plants[name] = plant
        return plant

    def stop_soil(self, name: str) -> None:
        """Stop the soil acting on geophone ``name`` (it was pulled out)."""
        self.plants.pop(name, None)

    # -- what cameras see -----------------------------------------------------------------
    @contextlib.contextmanager
    def camera_view(self, x: float, y: float) -> Iterator[int]:
        """Show cameras the ground around the true point ``x``, ``y`` (m) and the frozen
        geophones while the block runs; yield the ground patch's body.

        The ground is only a height function; a camera needs a surface to see. The patch is
        a mesh of ``height_at`` (:func:`~.camera.ground_patch`, 3 m on a side at 5 cm, about
        6 ms to make) that collides with nothing; frozen geophones have no body
        (:meth:`~.geophone.Geophone.drawing`). Both are made for the view and removed after
        it: a body left standing costs every later step 0.26 µs, for PyBullet steps every
        body.
        """
        client = self.world.client
        patch = ground_patch(
            client, self.height_at, (x, y), GROUND_PATCH_SIZE_M, GROUND_PATCH_RESOLUTION_M
        )
        drawings = [g.drawing() for g in self.geophones.values() if g.frozen]
        try:
            yield patch
        finally:
            for body in (patch, *drawings):
                pybullet.removeBody(body, physicsClientId=client)

    def close(self) -> None:
        """Shut the simulation down."""
        self.world.close()
