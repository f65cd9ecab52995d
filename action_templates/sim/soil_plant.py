"""The soil plant: what the simulated soil does to the spike, applied every step.

PyBullet is not a soil simulator (shared/facts.md: a few hundred rigid grains already run at
~100 steps/s), so the soil acts on the spike through forces computed from a truth model:

* **Vertical, rigid-plastic.** The soil beneath the tip yields at the truth force F(d) (N)
  at depth d (m). With p the depth of the plastic hole bottom and k a stiff elastic
  contact (N/m), the upward force is f = min(k (d − p) + c ḋ, F(d)), never negative, and
  p = max(p, d − F(d)/k): pushing on advances the hole at the yield force; stopping leaves
  the force at whatever holds the spike, up to F(d); the soil never pushes the spike back
  out, and pulling up meets no resistance (shaft friction on withdrawal is neglected).
* **Lateral and rotational, elasto-plastic, growing with depth.** Winkler springs along the
  embedded length with Terzaghi's (1955) subgrade reaction growing linearly with depth,
  n_h z per unit length (n_h in N/m³; 2.2 MN/m³ for loose dry sand, the paper loosens its
  soils), give a lateral stiffness n_h d²/2 at the surface crossing and a rocking stiffness
  n_h d⁴/4 about it. Broms' (1964) ultimate soil reaction per unit length,
  p_u(z) = 3 K_p γ z B + 9 c B with K_p = tan²(45° + φ/2), limits them: a lateral force of
  1.5 K_p γ B d² + 9 c B d and an overturning moment about the surface of
  K_p γ B d³ + 4.5 c B d² (the cohesionless and cohesive forms added, an assumption). Past
  those the soil yields and the spike's rest position or rest axis moves with it, so a
  released geophone stands where the moment it carries is below the limit and tilts — and
  stays tilted — where it is not. Viscous damping (ratio ζ of each mode) keeps it stable.
* **The housing.** A spike pushed (or sinking under the geophone's weight) past its own
  length brings the housing onto the surface, a stiff elastic contact.

The truth law is the plant's own (:class:`PlantTruth`); it differs from any model a
controller uses by a seeded mismatch and the plant never reads the controller's model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet
from numpy.typing import NDArray

from ..control.geometry import cross
from ..soil.plant_truth import PlantTruth
from .geophone import Geophone

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class PlantConfig:
    """Stiffness and damping of the soil plant (SI units)."""

    vertical_stiffness_n_m: float = 2.0e4
    subgrade_gradient_n_m3: float = 2.2e6
    damping_ratio: float = 0.5


@dataclass
class PlantState:
    """The soil's memory of the spike: plastic depth, rest point and rest axis."""

    hole_depth_m: float = 0.0
    rest_point: Vector | None = None
    rest_axis: Vector | None = None
    vertical_force_n: float = 0.0  # the soil's upward force on the spike, N
    housing_force_n: float = 0.0  # the surface's upward force on the housing, N
    depth_m: float = 0.0


def _rotate(vector: Vector, axis: Vector, angle: float) -> Vector:
    """Rotate ``vector`` about the unit ``axis`` by ``angle`` rad (Rodrigues)."""
    return (
        vector * math.cos(angle)
        + cross(axis, vector) * math.sin(angle)
        + axis * np.dot(axis, vector) * (1.0 - math.cos(angle))
    )


class SoilPlant:
    """Applies the soil's forces and torques to one geophone every simulation step."""

    def __init__(
        self,
        geophone: Geophone,
        truth: PlantTruth,
        surface_z: float,
        config: PlantConfig | None = None,
    ) -> None:
        self.geophone = geophone
        self.truth = truth
        self.surface_z = surface_z
        self.config = config or PlantConfig()
        self.state = PlantState()
        m = geophone.mass_kg
        # Damping of each mode from the geophone's own mass and inertia: the plant's forces
        # are explicit, so the coefficients must stay well inside c·dt / inertia < 2.
        self._vertical_damping = (
            2 * self.config.damping_ratio * math.sqrt(self.config.vertical_stiffness_n_m * m)
        )
        self._mass = m
        self._rocking_inertia = geophone.rocking_inertia_kgm2
        # Spin about the spike: soil friction, as a viscous term at a fifth of the explicit
        # stability limit for a 1 ms step.
        self._spin_damping = 0.2 * geophone.axial_inertia_kgm2 / 1e-3

    @property
    def depth_m(self) -> float:
        """Return the tip's depth below the surface (m, positive into the soil)."""
        return self.surface_z - float(self.geophone.tip()[2])

    def step(self) -> None:
        """Compute the soil's action on the spike now and apply it for the next step."""
        geophone, state, cfg = self.geophone, self.state, self.config
        position, axis = geophone.frame()  # one pose query a step
        tip = position + geophone.geometry.spike_tip_z * axis
        depth = self.surface_z - float(tip[2])
        state.depth_m = depth
        if depth <= 0.0:
            state.vertical_force_n = state.housing_force_n = 0.0
            return
        linear, angular = geophone.velocity()
        body, client = geophone.body, geophone.client

        # Vertical: rigid-plastic with an elastic contact.
        yield_force = self.truth.law.force(depth)
        k = cfg.vertical_stiffness_n_m
        state.hole_depth_m = max(state.hole_depth_m, depth - yield_force / k)
        sinking = -float(linear[2])
        elastic = k * (depth - state.hole_depth_m) + self._vertical_damping * sinking
        spike_force = min(max(elastic, 0.0), yield_force)
        # Past the spike's length the housing rests on the surface: a stiff elastic contact.
        spike = self.geophone.geometry.spike_length_m
        embedded = min(depth, spike)
        housing = 0.0
        if depth > spike:
            housing = max(0.0, k * (depth - spike) + self._vertical_damping * sinking)
        state.vertical_force_n, state.housing_force_n = spike_force, housing
        pybullet.applyExternalForce(
            body,
            -1,
            [0.0, 0.0, spike_force + housing],
            tip.tolist(),
            pybullet.WORLD_FRAME,
            physicsClientId=client,
        )

        # Lateral: a spring at the surface crossing, its rest point yielding past Broms' limit.
        crossing = tip + axis * (depth / max(axis[2], 1e-3))
        if state.rest_point is None:
            state.rest_point = crossing.copy()
            state.rest_axis = axis.copy()
        offset = crossing - state.rest_point
        offset[2] = 0.0
        k_lat = cfg.subgrade_gradient_n_m3 * embedded**2 / 2.0
        limit = self.truth.lateral_limit_n(embedded)
        spring = k_lat * offset
        if np.linalg.norm(spring) > limit:
            spring *= limit / np.linalg.norm(spring)
            state.rest_point = crossing - spring / k_lat
            state.rest_point[2] = crossing[2]
        velocity_at_crossing = linear + cross(angular, crossing - position)
        lateral_damping = 2 * cfg.damping_ratio * math.sqrt(k_lat * self._mass)
        lateral = -spring - lateral_damping * np.array(
            [velocity_at_crossing[0], velocity_at_crossing[1], 0.0]
        )
        pybullet.applyExternalForce(
            body,
            -1,
            lateral.tolist(),
            crossing.tolist(),
            pybullet.WORLD_FRAME,
            physicsClientId=client,
        )

        # Rocking: a spring on the tilt from the rest axis, yielding past Broms' moment.
        k_rot = cfg.subgrade_gradient_n_m3 * embedded**4 / 4.0
        moment_limit = self.truth.moment_limit_nm(embedded)
        tilt_axis = cross(state.rest_axis, axis)
        sin_tilt = float(np.linalg.norm(tilt_axis))
        torque = np.zeros(3)
        if sin_tilt > 1e-12:
            tilt_axis /= sin_tilt
            tilt = math.asin(min(sin_tilt, 1.0))
            elastic_tilt = min(tilt, moment_limit / k_rot)
            if elastic_tilt < tilt:
                state.rest_axis = _rotate(axis, tilt_axis, -elastic_tilt)
            torque = -k_rot * elastic_tilt * tilt_axis
        rocking = angular - np.dot(angular, axis) * axis
        rocking_damping = 2 * cfg.damping_ratio * math.sqrt(k_rot * self._rocking_inertia)
        torque -= rocking_damping * rocking
        torque -= self._spin_damping * np.dot(angular, axis) * axis
        pybullet.applyExternalTorque(
            body, -1, torque.tolist(), pybullet.WORLD_FRAME, physicsClientId=client
        )
