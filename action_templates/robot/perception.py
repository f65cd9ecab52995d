"""What the robot senses: the docking interface's force sensor, the geophones' IMUs, its
cameras, and sightings of geophones.

Each reading is what a sensor would give, in the rover's believed world where it is a
position: the force sensor's vertical force tared for the held payload with its errors
(N), an IMU's averaged tilt or "up" (its own noise and bias, :mod:`~..sim.imu`), the
spike direction estimated from the held geophone's IMU, a released geophone's docking face
and axis as the rover's cameras see it, and rendered camera images. Lengths in m.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from ..bodies import GeophoneGeometry
from ..control.geometry import quat_multiply, quat_to_matrix, rotation_between
from ..sim.camera import render_rgb
from ..sim.scene import DeploymentScene
from .belief import Belief
from .end_effector import EndEffector

Vector = NDArray[np.float64]


class Perception:
    """The robot's sensors over a simulated world."""

    def __init__(
        self,
        scene: DeploymentScene,
        belief: Belief,
        end_effector: EndEffector,
    ) -> None:
        self._scene, self._belief, self._end_effector = scene, belief, end_effector

    def sensed_force_z(self) -> float:
        """Return the vertical force the docking interface's sensor reads, tared for the
        held geophone's weight, with the sensor's errors (N, up positive;
        :mod:`~..sim.force_sensor`); 0 with nothing held."""
        read = self.force_reader()
        return 0.0 if read is None else read()

    def force_reader(self) -> Callable[[], float] | None:
        """Return a function that reads :meth:`sensed_force_z` now, each time it is called,
        for the geophone held now (None with nothing held): the 1 kHz loop takes one a
        motion, and nothing is taken or let go during one."""
        held = self._end_effector.held
        if held is None:
            return None
        scene, read = self._scene, self._end_effector.force_sensor.read
        geophone = scene.geophones[held.name]
        dock_force_z, weight = geophone.dock_force_z, geophone.mass_kg * scene.gravity_m_s2

        def sensed() -> float:
            return read(float(dock_force_z() + weight), scene.time_s)

        return sensed

    def has_imu(self, name: str) -> bool:
        """Return whether geophone ``name`` is in the world (its IMU answers)."""
        return name in self._scene.imus

    def imu_tilt_deg(self, name: str, samples: int) -> float:
        """Return the tilt of geophone ``name`` its IMU reads, averaged over samples, degrees."""
        return self._scene.imus[name].tilt_deg(samples)

    def flange_orientation(self) -> Vector:
        """Return the flange's orientation quaternion (the arm's joint encoders)."""
        return self._scene.arm.flange_pose()[1]

    def spike_direction_world(self) -> Vector:
        """Return the robot's estimate of the held spike's direction, face to tip, world."""
        held = self._end_effector.held
        if held is None:
            raise RuntimeError("nothing is held")
        return quat_to_matrix(self.flange_orientation()) @ held.spike_in_flange

    def estimate_spike_in_flange(self, samples: int) -> Vector:
        """Estimate the held spike's direction in the flange frame from its IMU; keep it.

        The accelerometer gives "up" in the sensor frame, u_s. With the flange orientation F
        and the nominal mounting G0 (spike along the flange z), the small grasp rotation δ
        with G = G0 δ satisfies δ u_s = G0ᵀ Fᵀ ẑ; the spike, −z in the sensor frame, is then
        G0 δ (−z) in the flange frame. δ's rotation about the vertical is unobservable and
        irrelevant to the spike's direction.
        """
        held = self._end_effector.held
        if held is None:
            raise RuntimeError("nothing is held")
        up_sensor = self._scene.imus[held.name].up(samples)
        flip = quat_to_matrix(np.array([1.0, 0.0, 0.0, 0.0]))
        flange = quat_to_matrix(self.flange_orientation())
        up_nominal = flip.T @ flange.T @ np.array([0.0, 0.0, 1.0])
        delta = quat_to_matrix(rotation_between(up_sensor, up_nominal))
        held.spike_in_flange = flip @ delta @ np.array([0.0, 0.0, -1.0])
        return held.spike_in_flange

    def realign_target(self, axis_world: Vector, desired_axis_world: Vector) -> Vector:
        """Return the flange orientation that turns the spike from one axis onto another."""
        return quat_multiply(
            rotation_between(axis_world, desired_axis_world), self.flange_orientation()
        )

    def sight_geophone(self, name: str) -> tuple[Vector, Vector]:
        """Return a released geophone's docking face (believed world, m) and its axis (tip
        to housing), as the rover's cameras see it."""
        geophone = self._scene.geophones[name]
        face = geophone.point(GeophoneGeometry().dock_face_z)
        return self._belief.to_belief(face), geophone.axis()

    def sight_tip(self, name: str) -> Vector:
        """Return a released geophone's spike tip as the cameras place it (believed world,
        m): the sighted face and axis carried down the spike's length."""
        face, axis = self.sight_geophone(name)
        return face - GeophoneGeometry().dock_to_tip_m * axis

    def slot_face(self, name: str) -> Vector:
        """Return the docking face of a geophone in the rack, believed world (m)."""
        position, _ = self._scene.geophones[name].pose()
        face = position + np.array([0.0, 0.0, GeophoneGeometry().dock_face_z])
        return self._belief.to_belief(face)

    def camera_image(
        self,
        eye: Vector,
        target: Vector,
        width_px: int,
        height_px: int,
        fov_deg: float,
    ) -> NDArray[np.uint8]:
        """Return the RGB image (uint8, height × width × 3) of a camera at ``eye`` looking at
        ``target`` (believed world, m) with a vertical field of view ``fov_deg``.

        Both points are carried into the true world (the camera rides on the rover, which
        stands where it really is); the ground around the target is drawn from the world's
        height function while the picture is taken, and the geophones planted before
        (:meth:`DeploymentScene.camera_view`, visual only).
        """
        eye_true, target_true = self._belief.to_truth(eye), self._belief.to_truth(target)
        with self._scene.camera_view(float(target_true[0]), float(target_true[1])):
            return render_rgb(
                self._scene.world.client, eye_true, target_true, width_px, height_px, fov_deg
            )
