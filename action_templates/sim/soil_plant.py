"""The soil plant: what the simulated soil does to the spike, applied every step.

PyBullet is not a soil simulator (measured on this project's machines: a few hundred rigid
grains run at ~100 steps/s), so the soil acts on the spike through forces computed from a
truth model:

* **Vertical, rigid-plastic.** The soil beneath the tip yields at the truth force F(d) (N)
  at depth d (m). With p the depth of the plastic hole bottom and k a stiff elastic
  contact (N/m), the upward force is f = min(k (d − p) + c ḋ, F(d)), never negative, and
  p = max(p, d − F(d)/k): pushing on advances the hole at the yield force; stopping leaves
  the force at whatever holds the spike, up to F(d); the soil never pushes the spike back
  out, and pulling up meets no resistance (shaft friction on withdrawal is neglected).
* **Lateral and rotational: a layered Winkler–Broms soil.** The spike's length is cut into
  ``LAYERS`` soil layers, fixed in the soil. A layer at depth z that the spike has reached
  pushes back on the spike's axis where it crosses the layer with a spring of Terzaghi's
  (1955) subgrade reaction n_h z per unit length (n_h in N/m³; 2.2 MN/m³ for loose dry sand,
  the paper loosens its soils) on the horizontal distance w of the axis from the hole's
  centre line, beyond the layer's gap g: p = n_h z (|w| − g), towards the centre, at most
  Broms' (1964) ultimate reaction p_u(z) = 3 K_p γ z B + 9 c B (:class:`Strength`, with γ and
  c consistent with the vertical truth). Where p would exceed p_u the layer yields and its
  gap grows to |w| − p_u / (n_h z): the hole widens, and stays wider. The layers' forces are
  applied as one resultant at the surface crossing and one moment about it. So the spike is
  free laterally within the soil's resistance; its lateral and rocking stiffness are coupled
  (a free spike of embedded length L rocks at n_h L⁴/36, not n_h L⁴/4); its capacities are
  those of a free short pile with the soil passive on both sides of a rotation point (about
  0.29 K_p γ B L³ + 2.25 c B L² under a moment alone); and everything the insertion did
  sideways — an arm that yielded, a controller that pushed — is left in the gaps, so how a
  released geophone stands depends on how it went in. Viscous damping (ratio ζ of each mode)
  keeps it stable.
* **Rocks** (:mod:`~action_templates.soil.rocks`): a coarse soil's truth carries rigid
  spheres fixed in the soil relative to where the spike entered. Each pushes on the spike's
  surface (a cylinder with the DEM's conical tip) along the contact normal with a
  spring-dashpot, k δ + c δ̇, never pulling, applied where they touch — so a rock met
  off-axis pushes the spike sideways as well as up — until that force reaches its give-way
  force, when the rock slips away for good. The lateral soil and the arm decide whether the
  spike is pushed round the rock or breaks it loose.
* **The housing.** A spike pushed (or sinking under the geophone's weight) past its own
  length brings the housing onto the surface, a stiff elastic contact.
* **A sloped site.** The surface is the terrain's local plane at the site, z = z₀ + g·(p − p₀)
  (g the height gradient): depths are vertical, below that plane at the tip, and the spike's
  axis crosses the plane where it meets it. The layers' reactions are not told which side
  is downhill (a simplification: on the downhill side a real slope holds less).

The truth law is the plant's own (:class:`PlantTruth`); it differs from any model a
controller uses by a seeded mismatch and the plant never reads the controller's model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pybullet
from numpy.typing import NDArray

from ..control.geometry import cross
from ..soil.plant_truth import PlantTruth
from ..soil.rocks import spike_distance
from .geophone import Geophone

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class PlantConfig:
    """Stiffness and damping of the soil plant (SI units)."""

    vertical_stiffness_n_m: float = 2.0e4
    subgrade_gradient_n_m3: float = 2.2e6
    damping_ratio: float = 0.5


#: Soil layers along the spike's length for the lateral reaction.
LAYERS = 24


@dataclass
class PlantState:
    """The soil's memory of the spike: plastic depth, the hole's centre line (where the
    spike entered: a point on the surface and the axis) and each layer's gap (m)."""

    hole_depth_m: float = 0.0
    entry_point: Vector | None = None
    entry_axis: Vector | None = None
    gaps_m: Vector = field(default_factory=lambda: np.zeros(LAYERS))
    vertical_force_n: float = 0.0  # the soil's upward force on the spike, N
    housing_force_n: float = 0.0  # the surface's upward force on the housing, N
    lateral_force_n: float = 0.0  # the size of the soil's horizontal force on the spike, N
    depth_m: float = 0.0
    #: Which of the truth's rocks still hold (False: slipped away), and what they push with.
    rocks_holding: NDArray[np.bool_] = field(default_factory=lambda: np.zeros(0, dtype=bool))
    rock_force_n: float = 0.0  # the rocks' upward force on the spike, N
    rock_lateral_n: float = 0.0  # the size of the rocks' horizontal force on the spike, N


class SoilPlant:
    """Applies the soil's forces and torques to one geophone every simulation step."""

    def __init__(
        self,
        geophone: Geophone,
        truth: PlantTruth,
        surface_z: float,
        config: PlantConfig | None = None,
        surface_gradient: tuple[float, float] = (0.0, 0.0),
    ) -> None:
        self.geophone = geophone
        self.truth = truth
        self.surface_z = surface_z
        #: The surface's height gradient (dz/dx, dz/dy) and the point it is taken about.
        self.surface_gradient = np.array(surface_gradient, dtype=float)
        self._surface_origin = np.array(geophone.tip()[:2], dtype=float)
        self.config = config or PlantConfig()
        self.state = PlantState(rocks_holding=np.ones(len(truth.rocks), dtype=bool))
        m = geophone.mass_kg
        rocks = truth.rocks
        self._rock_offsets = np.array([r.centre_m for r in rocks]).reshape(-1, 3)
        self._rock_radii = np.array([r.radius_m for r in rocks])
        self._rock_give_way = np.array([r.give_way_n for r in rocks])
        self._rock_stiffness = np.array([r.stiffness_n_m for r in rocks])
        self._rock_centres: Vector | None = None  # world positions, from the entry point
        self._rock_damping = (
            2 * self.config.damping_ratio * np.sqrt(self._rock_stiffness * geophone.mass_kg)
        )
        # Damping of each mode from the geophone's own mass and inertia: the plant's forces
        # are explicit, so the coefficients must stay well inside c·dt / inertia < 2.
        self._vertical_damping = (
            2 * self.config.damping_ratio * math.sqrt(self.config.vertical_stiffness_n_m * m)
        )
        self._mass = m
        self._rocking_inertia = geophone.rocking_inertia_kgm2
        spike = geophone.geometry.spike_length_m
        self._layer_m = spike / LAYERS
        self._layer_depths = (np.arange(LAYERS) + 0.5) * self._layer_m
        self._ultimate = truth.strength.ultimate_reaction(self._layer_depths) * self._layer_m
        self._stiffness = self.config.subgrade_gradient_n_m3 * self._layer_depths * self._layer_m
        # Spin about the spike: soil friction, as a viscous term at a fifth of the explicit
        # stability limit for a 1 ms step.
        self._spin_damping = 0.2 * geophone.axial_inertia_kgm2 / 1e-3

    def surface_at(self, x: float, y: float) -> float:
        """Return the surface's height at a point (m): the site's plane."""
        offset = np.array([x, y]) - self._surface_origin
        return self.surface_z + float(self.surface_gradient @ offset)

    @property
    def depth_m(self) -> float:
        """Return the tip's depth below the surface (m, vertical, positive into the soil)."""
        tip = self.geophone.tip()
        return self.surface_at(tip[0], tip[1]) - float(tip[2])

    def step(self) -> None:
        """Compute the soil's action on the spike now and apply it for the next step."""
        geophone, state, cfg = self.geophone, self.state, self.config
        position, axis = geophone.frame()  # one pose query a step
        tip = position + geophone.geometry.spike_tip_z * axis
        depth = self.surface_at(tip[0], tip[1]) - float(tip[2])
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
        if self._rock_radii.size:
            self._push_rocks(tip, axis, position, linear, angular)
        pybullet.applyExternalForce(
            body,
            -1,
            [0.0, 0.0, spike_force + housing],
            tip.tolist(),
            pybullet.WORLD_FRAME,
            physicsClientId=client,
        )

        # Lateral and rocking: the layers the spike has reached push its axis back towards
        # the hole's centre line, beyond their gaps, at most with Broms' reaction.
        rise = axis[2] - float(self.surface_gradient @ axis[:2])  # the plane along the axis
        crossing = tip + axis * (depth / max(rise, 1e-3))
        if state.entry_point is None:
            state.entry_point = crossing.copy()
            state.entry_axis = axis.copy()
        reached = self._layer_depths < depth
        z = self._layer_depths[reached]
        along = z / max(axis[2], 1e-3)
        points = crossing - along[:, None] * axis
        centre = state.entry_point - (z / max(state.entry_axis[2], 1e-3))[:, None] * (
            state.entry_axis
        )
        offset = (points - centre)[:, :2]
        distance = np.hypot(offset[:, 0], offset[:, 1])
        gaps = state.gaps_m[reached]
        push = self._stiffness[reached] * np.clip(distance - gaps, 0.0, None)
        limit = self._ultimate[reached]
        yielding = push > limit
        if yielding.any():
            gaps[yielding] = (
                distance[yielding] - limit[yielding] / self._stiffness[reached][yielding]
            )
            state.gaps_m[reached] = gaps
            push = np.minimum(push, limit)
        direction = np.zeros_like(offset)
        np.divide(offset, distance[:, None], out=direction, where=distance[:, None] > 1e-12)
        layer_forces = np.zeros((z.size, 3))
        layer_forces[:, :2] = -push[:, None] * direction
        resultant = layer_forces.sum(axis=0)
        moment = np.cross(points - crossing, layer_forces).sum(axis=0)
        state.lateral_force_n = float(np.hypot(resultant[0], resultant[1]))
        # Damping of the lateral and rocking modes, on their free stiffnesses.
        k_lat = cfg.subgrade_gradient_n_m3 * embedded**2 / 2.0
        k_rot = cfg.subgrade_gradient_n_m3 * embedded**4 / 36.0
        velocity_at_crossing = linear + cross(angular, crossing - position)
        lateral_damping = 2 * cfg.damping_ratio * math.sqrt(k_lat * self._mass)
        resultant[:2] -= lateral_damping * velocity_at_crossing[:2]
        pybullet.applyExternalForce(
            body,
            -1,
            resultant.tolist(),
            crossing.tolist(),
            pybullet.WORLD_FRAME,
            physicsClientId=client,
        )
        torque = moment
        rocking = angular - np.dot(angular, axis) * axis
        rocking_damping = 2 * cfg.damping_ratio * math.sqrt(k_rot * self._rocking_inertia)
        torque -= rocking_damping * rocking
        torque -= self._spin_damping * np.dot(angular, axis) * axis
        pybullet.applyExternalTorque(
            body, -1, torque.tolist(), pybullet.WORLD_FRAME, physicsClientId=client
        )

    def _push_rocks(
        self, tip: Vector, axis: Vector, position: Vector, linear: Vector, angular: Vector
    ) -> None:
        """Apply the rocks the spike touches (module doc); drop those that give way."""
        state = self.state
        state.rock_force_n = state.rock_lateral_n = 0.0
        if state.entry_point is None:
            return
        holding = state.rocks_holding
        if not holding.any():
            return
        if self._rock_centres is None:  # fixed in the soil once the spike has entered
            centres = np.empty_like(self._rock_offsets)
            centres[:, :2] = state.entry_point[:2] + self._rock_offsets[:, :2]
            gradient = self.surface_gradient
            heights = self.surface_z + (centres[:, :2] - self._surface_origin) @ gradient
            centres[:, 2] = heights - self._rock_offsets[:, 2]
            self._rock_centres = centres
        relative = self._rock_centres - tip
        along = relative @ axis
        radial = relative - along[:, None] * axis
        rho = np.linalg.norm(radial, axis=1)
        outward = np.zeros_like(radial)
        np.divide(radial, rho[:, None], out=outward, where=rho[:, None] > 1e-12)
        distance, q_rho, q_h, n_rho, n_h = spike_distance(self.truth.spike_shape, rho, along)
        overlap = self._rock_radii - distance
        touching = holding & (overlap > 0.0)
        if not touching.any():
            return
        body, client = self.geophone.body, self.geophone.client
        for i in np.flatnonzero(touching):
            normal = n_rho[i] * outward[i] + n_h[i] * axis  # from the spike towards the rock
            point = tip + q_rho[i] * outward[i] + q_h[i] * axis
            closing = float(np.dot(linear + cross(angular, point - position), normal))
            push = self._rock_stiffness[i] * overlap[i] + self._rock_damping[i] * closing
            push = max(push, 0.0)
            if push >= self._rock_give_way[i]:
                state.rocks_holding[i] = False  # the rock slips out of the way
                continue
            force = -push * normal
            state.rock_force_n += float(force[2])
            state.rock_lateral_n += float(np.hypot(force[0], force[1]))
            pybullet.applyExternalForce(
                body,
                -1,
                force.tolist(),
                point.tolist(),
                pybullet.WORLD_FRAME,
                physicsClientId=client,
            )
