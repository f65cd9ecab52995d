"""The soil plant: what the simulated soil does to the spike, applied every step.

PyBullet is not a soil simulator (measured on this project's machines: a few hundred rigid
grains run at ~100 steps/s), so the soil acts on the spike through forces computed from a
truth model:

* **Vertical, rigid-plastic.** The soil beneath the tip yields at the truth force F(d) (N)
  at depth d (m). With p the depth of the plastic hole bottom and k a stiff elastic
  contact (N/m), the upward force is f = min(k (d − p) + c ḋ, F_y), never negative, and
  p = max(p, d − F_y/k), with the yield force F_y = F(d) + c_s max(ḋ, 0): pushing on
  advances the hole at the yield force; stopping leaves the force at whatever holds the
  spike, up to F(d); the soil never pushes the spike back out, and pulling up meets no
  resistance (shaft friction on withdrawal is neglected). c_s is the soil's own viscous
  resistance (N·s/m, :attr:`PlantTruth.damping_n_s_m`): the damping of the paper's Sec. 3.4
  viscoelastic soil, which it neglects at low speeds (0 unless a run sets it).
* **Lateral and rotational: a layered Winkler–Broms soil.** The spike's length is cut into
  ``LAYERS`` soil layers, fixed in the soil. A layer at depth z that the spike has reached
  pushes back on the spike's axis where it crosses the layer with a spring of Terzaghi's
  (1955) subgrade reaction n_h z per unit length (n_h = A γ / 1.35 in N/m³, A = 200 for a
  loose sand — the paper loosens its soils —, γ the truth's own, so n_h follows the soil and
  the body's gravity: :attr:`Strength.subgrade_gradient_n_m3`) on the horizontal distance w
  of the axis from the hole's centre line, beyond the layer's gap g: p = n_h z (|w| − g),
  towards the centre, at most Broms' (1964) ultimate reaction p_u(z) = 3 K_p γ z B + 9 c B
  (:class:`Strength`, with γ and c consistent with the vertical truth). Where p would exceed
  p_u the layer yields and its gap grows to |w| − p_u / (n_h z): the hole widens, and stays
  wider. The layers' forces are applied as one resultant at the surface crossing and one
  moment about it. So the spike is free laterally within the soil's resistance; its lateral
  and rocking stiffness are coupled (a free spike of embedded length L rocks at n_h L⁴/36,
  not n_h L⁴/4); its capacities are those of a free short pile with the soil passive on both
  sides of a rotation point (about 0.29 K_p γ B L³ + 2.25 c B L² under a moment alone); and
  everything the insertion did sideways — an arm that yielded, a controller that pushed — is
  left in the gaps, so how a released geophone stands depends on how it went in. Viscous
  damping (ratio ζ of each mode) keeps it stable.
* **Rocks** (:mod:`~action_templates.soil.rocks`): a coarse soil's truth carries rigid
  spheres fixed in the soil relative to where the spike entered. Each pushes on the spike's
  surface (a cylinder with the DEM's conical tip) along the contact normal with a
  spring-dashpot, k δ + c δ̇, never pulling, applied where they touch — so a rock met
  off-axis pushes the spike sideways as well as up — until that force reaches its give-way
  force, when the rock slips away for good. Sideways the soil holds a rock with at most its
  passive resistance P_r: pushed harder, the rock moves through the soil with the spike.
  The contact unloads on the stiff rebound k_u (Walton and Braun 1986), so what a rock
  stored is given back within F / k_u of the spike backing off. The lateral soil and the
  arm decide whether the spike is pushed round the rock or breaks it loose.
* **The housing.** A spike pushed (or sinking under the geophone's weight) past its own
  length brings the housing onto the surface, a stiff elastic contact.
* **A sloped site.** The surface is the terrain's local plane at the site, z = z₀ + g·(p − p₀)
  (g the height gradient): depths are vertical, below that plane at the tip, and the spike's
  axis crosses the plane where it meets it. The layers' reactions are not told which side
  is downhill (a simplification: on the downhill side a real slope holds less).

The truth law is the plant's own (:class:`PlantTruth`); it differs from any model a
controller uses by a seeded mismatch and the plant never reads the controller's model.

Every step's arithmetic is one compiled call (:func:`soil_reaction`, numba, cached on
disk); all its forces are summed into one force at the housing's frame origin and one
torque, two PyBullet calls a step.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from ..control.ahead import VECTOR, StepKernel
from ..control.vec3 import cross as _cross
from ..soil.plant_truth import PlantTruth
from ..soil.rocks import ROCK_UNLOADING_N_M, spike_point_distance
from ..soil.tabulated import sampled_force
from .bullet import pybullet
from .geophone import Geophone

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class PlantConfig:
    """Stiffness and damping of the soil plant (SI units)."""

    vertical_stiffness_n_m: float = 2.0e4
    #: Terzaghi's n_h (N/m³); None: the soil's own (:attr:`Strength.subgrade_gradient_n_m3`).
    subgrade_gradient_n_m3: float | None = None
    damping_ratio: float = 0.5


#: Soil layers along the spike's length for the lateral reaction.
LAYERS = 24

# The compiled step's one array (:class:`PlantState`), its head the constants: the site's
# surface, the spike, the soil's springs, then how many samples the law has and how many rocks.
(
    SURFACE_Z,
    GRADIENT_X,
    GRADIENT_Y,
    ORIGIN_X,
    ORIGIN_Y,
    TIP_Z,
    SPIKE_LENGTH,
    VERTICAL_STIFFNESS,
    VERTICAL_DAMPING,
    SUBGRADE,
    DAMPING_RATIO,
    MASS,
    ROCKING_INERTIA,
    SPIN_DAMPING,
    SPIKE_RADIUS,
    TIP_HALF_ANGLE,
    SHAPE_LENGTH,
    SOIL_DAMPING,
    ROCK_UNLOADING,
    SAMPLES,
    ROCKS,
) = range(21)
CONSTANTS = ROCKS + 1
# The soil's memory: the hole's plastic depth, whether the spike has entered (1.0), the
# entry point on the surface, the entry axis and each layer's gap.
HOLE, ENTERED, ENTRY_POINT, ENTRY_AXIS, GAPS = 0, 1, 2, 5, 8  # then each layer's gap
MEMORY = GAPS + LAYERS
# Each rock: offset of its centre from the entry point (x, y, depth), radius, give-way force,
# stiffness, damping, its centre in the world once the spike has entered, the sideways
# force the soil holds it with and its contact's plastic overlap (m).
(
    ROCK_OFFSET,
    ROCK_RADIUS,
    ROCK_GIVE_WAY,
    ROCK_STIFFNESS,
    ROCK_DAMPING,
    ROCK_CENTRE,
    ROCK_PASSIVE,
    ROCK_SEAT,
) = (0, 3, 4, 5, 6, 7, 10, 11)
ROCK_FIELDS = 12
# The soil layers: depth of each layer's middle (m), its spring (N/m) and Broms' ultimate
# reaction (N), one row each.
LAYER_DEPTH, LAYER_STIFFNESS, LAYER_ULTIMATE = 0, 1, 2
# What the step did: whether it acted (1.0), the force (at the housing's origin) and torque,
# then the figures a trace records.
(
    ACTED,
    FORCE,
    TORQUE,
    DEPTH,
    SPIKE_FORCE,
    HOUSING_FORCE,
    ROCK_FORCE,
    ROCK_LATERAL,
) = (0, 1, 4, 7, 8, 9, 10, 11)
REPORT = 12
# Where the parts of the compiled step's array start after the constants: the soil's memory,
# the report, the layers (3 rows of LAYERS), then the law's depths and forces, the rocks
# (ROCK_FIELDS each) and whether each holds (1.0) or gave way (0.0).
MEMORY_AT = CONSTANTS
REPORT_AT = MEMORY_AT + MEMORY
LAYERS_AT = REPORT_AT + REPORT
LAW_AT = LAYERS_AT + 3 * LAYERS


class PlantState:
    """The soil's memory of the spike and the last step's forces (m, N), held in the one
    array the compiled step reads and writes (:data:`CONSTANTS` …: the site's constants,
    the law, the layers and the rocks are in it too), for a law of ``samples`` samples and
    ``rocks`` rocks. One array, not seven: numba's dispatch costs about 0.06 µs an array."""

    def __init__(self, rocks: int, samples: int = 0) -> None:
        rocks_at = LAW_AT + 2 * samples
        holding_at = rocks_at + rocks * ROCK_FIELDS
        #: The compiled step's array.
        self.packed = np.zeros(holding_at + rocks)
        self.packed[SAMPLES], self.packed[ROCKS] = samples, rocks
        self.memory = self.packed[MEMORY_AT:REPORT_AT]
        #: Each layer's gap around the hole's centre line, m (a view of the memory).
        self.gaps_m = self.memory[GAPS:]
        self.report = self.packed[REPORT_AT:LAYERS_AT]
        #: The layers' rows (:data:`LAYER_DEPTH` …), the law's depths over its forces (m, N)
        #: and the rocks' rows (:data:`ROCK_OFFSET` …): views the plant fills.
        self.layers = self.packed[LAYERS_AT:LAW_AT].reshape(3, LAYERS)
        self.law = self.packed[LAW_AT:rocks_at].reshape(2, samples)
        self.rocks = self.packed[rocks_at:holding_at].reshape(rocks, ROCK_FIELDS)
        self._holding = self.packed[holding_at:]
        self._holding[:] = 1.0

    @property
    def rocks_holding(self) -> NDArray[np.bool_]:
        """Return which of the truth's rocks still hold (False: slipped away)."""
        return self._holding != 0.0

    @property
    def hole_depth_m(self) -> float:
        """Return the plastic hole's depth, m."""
        return float(self.memory[HOLE])

    @hole_depth_m.setter
    def hole_depth_m(self, depth_m: float) -> None:
        self.memory[HOLE] = depth_m

    @property
    def depth_m(self) -> float:
        """Return the tip's depth below the surface at the last step, m."""
        return float(self.report[DEPTH])

    @property
    def vertical_force_n(self) -> float:
        """Return the soil's upward force on the spike, N."""
        return float(self.report[SPIKE_FORCE])

    @property
    def housing_force_n(self) -> float:
        """Return the surface's upward force on the housing, N."""
        return float(self.report[HOUSING_FORCE])

    @property
    def rock_force_n(self) -> float:
        """Return the rocks' upward force on the spike, N."""
        return float(self.report[ROCK_FORCE])

    @property
    def rock_lateral_n(self) -> float:
        """Return the size of the rocks' horizontal force on the spike, N."""
        return float(self.report[ROCK_LATERAL])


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
        #: The surface's height gradient (dz/dx, dz/dy), taken about the tip's start.
        self.surface_gradient = np.array(surface_gradient, dtype=float)
        self.config = config or PlantConfig()
        cfg = self.config
        self.state = state = PlantState(len(truth.rocks), truth.law.depth_m.size)
        m = geophone.mass_kg
        geometry = geophone.geometry
        shape = truth.spike_shape
        constants = state.packed  # its head
        constants[SURFACE_Z] = surface_z
        constants[GRADIENT_X : GRADIENT_Y + 1] = self.surface_gradient
        constants[ORIGIN_X : ORIGIN_Y + 1] = geophone.tip()[:2]  # the plane is taken about it
        constants[TIP_Z] = geometry.spike_tip_z
        constants[SPIKE_LENGTH] = geometry.spike_length_m
        constants[VERTICAL_STIFFNESS] = cfg.vertical_stiffness_n_m
        # Damping of each mode from the geophone's own mass and inertia: the plant's forces
        # are explicit, so the coefficients must stay well inside c·dt / inertia < 2.
        constants[VERTICAL_DAMPING] = (
            2 * cfg.damping_ratio * math.sqrt(cfg.vertical_stiffness_n_m * m)
        )
        #: Terzaghi's n_h the lateral soil takes, N/m³.
        self.subgrade_n_m3 = (
            truth.strength.subgrade_gradient_n_m3
            if cfg.subgrade_gradient_n_m3 is None
            else cfg.subgrade_gradient_n_m3
        )
        constants[SUBGRADE] = self.subgrade_n_m3
        constants[DAMPING_RATIO] = cfg.damping_ratio
        constants[MASS] = m
        constants[ROCKING_INERTIA] = geophone.rocking_inertia_kgm2
        # Spin about the spike: soil friction, as a viscous term at a fifth of the explicit
        # stability limit for a 1 ms step.
        constants[SPIN_DAMPING] = 0.2 * geophone.axial_inertia_kgm2 / 1e-3
        constants[SPIKE_RADIUS] = shape.radius_m
        constants[TIP_HALF_ANGLE] = shape.half_angle_rad
        constants[SHAPE_LENGTH] = shape.length_m
        constants[SOIL_DAMPING] = truth.damping_n_s_m
        constants[ROCK_UNLOADING] = ROCK_UNLOADING_N_M
        state.law[:] = truth.law.depth_m, truth.law.force_n
        layer = geometry.spike_length_m / LAYERS
        depths = (np.arange(LAYERS) + 0.5) * layer
        state.layers[:] = (
            depths,
            self.subgrade_n_m3 * depths * layer,
            truth.strength.ultimate_reaction(depths) * layer,
        )
        rocks = state.rocks
        for i, rock in enumerate(truth.rocks):
            rocks[i, ROCK_OFFSET : ROCK_OFFSET + 3] = rock.centre_m
            rocks[i, ROCK_RADIUS] = rock.radius_m
            rocks[i, ROCK_GIVE_WAY] = rock.give_way_n
            rocks[i, ROCK_STIFFNESS] = rock.stiffness_n_m
            rocks[i, ROCK_DAMPING] = 2 * cfg.damping_ratio * math.sqrt(rock.stiffness_n_m * m)
            rocks[i, ROCK_PASSIVE] = rock.passive_n

    def surface_at(self, x: float, y: float) -> float:
        """Return the surface's height at a point (m): the site's plane."""
        return plane_height(self.state.packed, x, y)

    @property
    def depth_m(self) -> float:
        """Return the tip's depth below the surface (m, vertical, positive into the soil)."""
        tip = self.geophone.tip()
        return self.surface_at(tip[0], tip[1]) - float(tip[2])

    def step(self) -> None:
        """Compute the soil's action on the spike now and apply it for the next step."""
        self.stepper()()

    def stepper(self) -> Callable[[], None]:
        """Return a function that does :meth:`step`, what it needs looked up once (the
        geophone's body as it is now: a frozen and thawed geophone has a new one, so a
        stepper lasts one motion of the 1 kHz loop)."""
        body, client = self.geophone.body, self.geophone.client
        pose, velocity = pybullet.getBasePositionAndOrientation, pybullet.getBaseVelocity
        push, turn, world = (
            pybullet.applyExternalForce,
            pybullet.applyExternalTorque,
            pybullet.WORLD_FRAME,
        )
        plant, report = self.state.packed, self.state.report

        def step() -> None:
            # The client by position: a keyword costs 0.1 µs a call, and this runs every ms.
            position, orientation = pose(body, client)
            linear, angular = velocity(body, client)
            if soil_reaction(position, orientation, linear, angular, plant):
                numbers = report.tolist()
                push(body, -1, numbers[FORCE : FORCE + 3], position, world, client)
                turn(body, -1, numbers[TORQUE : TORQUE + 3], world, client)

        return step


@numba.njit(cache=True, error_model="numpy")
def plane_height(constants, x, y):
    """Return the site's surface plane's height at (x, y), m, from the plant's constants
    (the head of its array, :class:`PlantState`)."""
    c = constants
    return c[SURFACE_Z] + c[GRADIENT_X] * (x - c[ORIGIN_X]) + c[GRADIENT_Y] * (y - c[ORIGIN_Y])


@numba.njit(cache=True, error_model="numpy")
def soil_reaction(
    position,
    orientation,
    linear,
    angular,
    plant,
):
    """Compute one step of the soil's action on the spike (module doc) into the report;
    return whether it acted (the tip below the surface).

    Takes the housing's motion as PyBullet gives it, tuples (typed by numba in a third of
    the time an array built from them takes): position (m), quaternion (x, y, z, w), linear
    and angular velocity (m/s, rad/s); and the plant's one array (:class:`PlantState`): the
    constants, the truth's law (depths over forces), the layers (:data:`LAYER_DEPTH` …),
    the rocks (:data:`ROCK_OFFSET` …), the soil's memory (the layers' gaps in it), the
    rocks' centres and which still hold, all updated in place.
    """
    c = plant
    samples, count = int(c[SAMPLES]), int(c[ROCKS])
    memory = plant[MEMORY_AT:REPORT_AT]
    report = plant[REPORT_AT:LAYERS_AT]
    layer_depths = plant[LAYERS_AT + LAYER_DEPTH * LAYERS : LAYERS_AT + (LAYER_DEPTH + 1) * LAYERS]
    layer_stiffness = plant[
        LAYERS_AT + LAYER_STIFFNESS * LAYERS : LAYERS_AT + (LAYER_STIFFNESS + 1) * LAYERS
    ]
    layer_ultimate = plant[
        LAYERS_AT + LAYER_ULTIMATE * LAYERS : LAYERS_AT + (LAYER_ULTIMATE + 1) * LAYERS
    ]
    law_depth = plant[LAW_AT : LAW_AT + samples]
    law_force = plant[LAW_AT + samples : LAW_AT + 2 * samples]
    rocks_at = LAW_AT + 2 * samples
    holding_at = rocks_at + count * ROCK_FIELDS
    rocks = plant[rocks_at:holding_at].reshape(count, ROCK_FIELDS)
    holding = plant[holding_at : holding_at + count]
    gaps = memory[GAPS:]
    qx, qy, qz, qw = orientation
    axis = (2 * (qx * qz + qy * qw), 2 * (qy * qz - qx * qw), 1 - 2 * (qx * qx + qy * qy))
    tip_z = c[TIP_Z]
    tip = (
        position[0] + tip_z * axis[0],
        position[1] + tip_z * axis[1],
        position[2] + tip_z * axis[2],
    )
    gx, gy = c[GRADIENT_X], c[GRADIENT_Y]
    depth = plane_height(c, tip[0], tip[1]) - tip[2]
    report[:] = 0.0
    report[DEPTH] = depth
    if depth <= 0.0:
        return False

    # Vertical: rigid-plastic with an elastic contact, the soil's viscous part while advancing.
    sinking = -linear[2]
    # np.interp's arithmetic at one depth (> 0 here), without its compile.
    truth_force = sampled_force(depth, law_depth, law_force)
    yield_force = truth_force + c[SOIL_DAMPING] * max(sinking, 0.0)
    k = c[VERTICAL_STIFFNESS]
    memory[HOLE] = max(memory[HOLE], depth - yield_force / k)
    elastic = k * (depth - memory[HOLE]) + c[VERTICAL_DAMPING] * sinking
    spike_force = min(max(elastic, 0.0), yield_force)
    # Past the spike's length the housing rests on the surface: a stiff elastic contact.
    spike = c[SPIKE_LENGTH]
    embedded = min(depth, spike)
    housing = 0.0
    if depth > spike:
        housing = max(0.0, k * (depth - spike) + c[VERTICAL_DAMPING] * sinking)
    report[SPIKE_FORCE], report[HOUSING_FORCE] = spike_force, housing
    fx, fy, fz = 0.0, 0.0, spike_force + housing  # about the housing's frame origin
    lever = (tip[0] - position[0], tip[1] - position[1], tip[2] - position[2])
    tx, ty, tz = _cross(lever, (0.0, 0.0, fz))

    # Where the axis crosses the surface plane; the hole's centre line is fixed there.
    rise = axis[2] - (gx * axis[0] + gy * axis[1])
    reach = depth / max(rise, 1e-3)
    crossing = (tip[0] + axis[0] * reach, tip[1] + axis[1] * reach, tip[2] + axis[2] * reach)
    # Rocks the spike touches push along the contact normal, until they give way (from
    # the step after it entered, when they are placed).
    if rocks.shape[0] and memory[ENTERED]:
        vx, vy, vz = linear
        wx, wy, wz = angular
        rock_up = rock_side = 0.0
        for i in range(rocks.shape[0]):
            if holding[i] == 0.0:
                continue
            rel = (
                rocks[i, ROCK_CENTRE] - tip[0],
                rocks[i, ROCK_CENTRE + 1] - tip[1],
                rocks[i, ROCK_CENTRE + 2] - tip[2],
            )
            along = rel[0] * axis[0] + rel[1] * axis[1] + rel[2] * axis[2]
            radial = (rel[0] - along * axis[0], rel[1] - along * axis[1], rel[2] - along * axis[2])
            rho = math.sqrt(radial[0] ** 2 + radial[1] ** 2 + radial[2] ** 2)
            if rho > 1e-12:
                outward = (radial[0] / rho, radial[1] / rho, radial[2] / rho)
            else:
                outward = (0.0, 0.0, 0.0)
            distance, q_rho, q_h, n_rho, n_h = spike_point_distance(
                c[SPIKE_RADIUS], c[TIP_HALF_ANGLE], c[SHAPE_LENGTH], rho, along
            )
            overlap = rocks[i, ROCK_RADIUS] - distance
            if overlap <= 0.0:
                continue
            # Loading on k, unloading on k_u from the plastic overlap (Walton and Braun).
            k_load = rocks[i, ROCK_STIFFNESS]
            k_unload = max(c[ROCK_UNLOADING], k_load)
            seat = max(rocks[i, ROCK_SEAT], overlap * (1.0 - k_load / k_unload))
            rocks[i, ROCK_SEAT] = seat
            elastic = k_unload * (overlap - seat)
            if elastic <= 0.0:
                continue
            normal = (  # from the spike towards the rock
                n_rho * outward[0] + n_h * axis[0],
                n_rho * outward[1] + n_h * axis[1],
                n_rho * outward[2] + n_h * axis[2],
            )
            point = (
                tip[0] + q_rho * outward[0] + q_h * axis[0],
                tip[1] + q_rho * outward[1] + q_h * axis[1],
                tip[2] + q_rho * outward[2] + q_h * axis[2],
            )
            arm = (point[0] - position[0], point[1] - position[1], point[2] - position[2])
            spin = _cross((wx, wy, wz), arm)
            closing = (
                (vx + spin[0]) * normal[0] + (vy + spin[1]) * normal[1] + (vz + spin[2]) * normal[2]
            )
            push = max(elastic + rocks[i, ROCK_DAMPING] * closing, 0.0)
            if push >= rocks[i, ROCK_GIVE_WAY]:
                holding[i] = 0.0  # the rock slips out of the way
                continue
            # Sideways the soil holds the rock with at most P_r: beyond, the rock is pushed
            # through the soil, away from the spike, until it carries no more.
            side = math.hypot(normal[0], normal[1])
            if side > 1e-9 and push * side > rocks[i, ROCK_PASSIVE]:
                carried = rocks[i, ROCK_PASSIVE] / side
                shift = (push - carried) / (k_unload * side)
                rocks[i, ROCK_CENTRE] += shift * normal[0] / side
                rocks[i, ROCK_CENTRE + 1] += shift * normal[1] / side
                push = carried
            force = (-push * normal[0], -push * normal[1], -push * normal[2])
            rock_up += force[2]
            rock_side += math.hypot(force[0], force[1])
            moment = _cross(arm, force)
            fx, fy, fz = fx + force[0], fy + force[1], fz + force[2]
            tx, ty, tz = tx + moment[0], ty + moment[1], tz + moment[2]
        report[ROCK_FORCE], report[ROCK_LATERAL] = rock_up, rock_side

    if not memory[ENTERED]:
        memory[ENTERED] = 1.0
        # By element: a slice assignment compiles numba's shape message (seconds).
        memory[ENTRY_POINT], memory[ENTRY_POINT + 1], memory[ENTRY_POINT + 2] = crossing
        memory[ENTRY_AXIS], memory[ENTRY_AXIS + 1], memory[ENTRY_AXIS + 2] = axis
        for i in range(rocks.shape[0]):  # the rocks are fixed in the soil from now on
            x = crossing[0] + rocks[i, ROCK_OFFSET]
            y = crossing[1] + rocks[i, ROCK_OFFSET + 1]
            rocks[i, ROCK_CENTRE], rocks[i, ROCK_CENTRE + 1] = x, y
            ground = plane_height(c, x, y)
            rocks[i, ROCK_CENTRE + 2] = ground - rocks[i, ROCK_OFFSET + 2]

    # Lateral and rocking: the layers the spike has reached push its axis back towards
    # the hole's centre line, beyond their gaps, at most with Broms' reaction.
    entry_rise = max(memory[ENTRY_AXIS + 2], 1e-3)
    axis_rise = max(axis[2], 1e-3)
    lx = ly = 0.0
    mx = my = mz = 0.0
    for j in range(layer_depths.size):
        z = layer_depths[j]
        if z >= depth:
            break
        along = z / axis_rise
        point = (
            crossing[0] - along * axis[0],
            crossing[1] - along * axis[1],
            crossing[2] - along * axis[2],
        )
        back = z / entry_rise
        ox = point[0] - (memory[ENTRY_POINT] - back * memory[ENTRY_AXIS])
        oy = point[1] - (memory[ENTRY_POINT + 1] - back * memory[ENTRY_AXIS + 1])
        distance = math.hypot(ox, oy)
        push = layer_stiffness[j] * max(distance - gaps[j], 0.0)
        limit = layer_ultimate[j]
        if push > limit:  # the layer yields: the hole widens, and stays wider
            gaps[j] = distance - limit / layer_stiffness[j]
            push = limit
        if distance > 1e-12:
            px, py = -push * ox / distance, -push * oy / distance
            lx, ly = lx + px, ly + py
            moment = _cross(
                (point[0] - crossing[0], point[1] - crossing[1], point[2] - crossing[2]),
                (px, py, 0.0),
            )
            mx, my, mz = mx + moment[0], my + moment[1], mz + moment[2]
    # Damping of the lateral and rocking modes, on their free stiffnesses.
    subgrade, ratio = c[SUBGRADE], c[DAMPING_RATIO]
    k_lat = subgrade * embedded**2 / 2.0
    k_rot = subgrade * embedded**4 / 36.0
    offset = (crossing[0] - position[0], crossing[1] - position[1], crossing[2] - position[2])
    spin = _cross(angular, offset)
    lateral_damping = 2 * ratio * math.sqrt(k_lat * c[MASS])
    lx -= lateral_damping * (linear[0] + spin[0])
    ly -= lateral_damping * (linear[1] + spin[1])
    fx, fy = fx + lx, fy + ly
    moment = _cross(offset, (lx, ly, 0.0))
    tx, ty, tz = tx + moment[0] + mx, ty + moment[1] + my, tz + moment[2] + mz
    # Rocking and spin damping.
    about = angular[0] * axis[0] + angular[1] * axis[1] + angular[2] * axis[2]
    rocking_damping = 2 * ratio * math.sqrt(k_rot * c[ROCKING_INERTIA])
    spin_damping = c[SPIN_DAMPING]
    for r in range(3):
        rocking = angular[r] - about * axis[r]
        damp = rocking_damping * rocking + spin_damping * about * axis[r]
        if r == 0:
            tx -= damp
        elif r == 1:
            ty -= damp
        else:
            tz -= damp
    report[ACTED] = 1.0
    report[FORCE], report[FORCE + 1], report[FORCE + 2] = fx, fy, fz
    report[TORQUE], report[TORQUE + 1], report[TORQUE + 2] = tx, ty, tz
    return True


_TRIPLE, _QUATERNION = (
    numba.types.UniTuple(numba.float64, 3),
    numba.types.UniTuple(numba.float64, 4),
)
#: The kernel and the argument types :meth:`SoilPlant.stepper` passes (PyBullet's tuples of
#: floats, the plant's array): what a first run compiles ahead
#: (:func:`~..control.ahead.compile_ahead`, named ``action_templates.sim.soil_plant:SOIL_KERNEL``).
SOIL_KERNEL = StepKernel(soil_reaction, (_TRIPLE, _QUATERNION, _TRIPLE, _TRIPLE, VECTOR))
