"""The rock model: the spike's surface geometry, and a trace split into matrix and rocks."""

import math

import numpy as np
import pytest

from action_templates.soil.dem import read_dem_ensemble
from action_templates.soil.parameters import SOILS_DIR, resolve_soil
from action_templates.soil.rocks import (
    JAM_GRID_M,
    SpikeShape,
    first_touch,
    spike_distance,
    split_trace,
    straight_push,
)

SHAPE = SpikeShape(radius_m=0.004, tip_angle_deg=60.0, length_m=0.09)
ALPHA = math.radians(30.0)


def test_distance_below_the_apex_points_straight_down():
    d, q_rho, q_h, n_rho, n_h = spike_distance(SHAPE, np.array([0.0]), np.array([-0.01]))
    assert d[0] == pytest.approx(0.01)
    assert (q_rho[0], q_h[0]) == pytest.approx((0.0, 0.0))
    assert (n_rho[0], n_h[0]) == pytest.approx((0.0, -1.0))


def test_distance_off_the_flank_is_along_its_normal():
    # Halfway up the cone, 5 mm out along the flank's outward normal (cos α, −sin α).
    a = 0.004
    foot = np.array([a / 2, a / 2 / math.tan(ALPHA)])
    normal = np.array([math.cos(ALPHA), -math.sin(ALPHA)])
    point = foot + 0.005 * normal
    d, q_rho, q_h, n_rho, n_h = spike_distance(SHAPE, point[:1], point[1:])
    assert d[0] == pytest.approx(0.005)
    assert (q_rho[0], q_h[0]) == pytest.approx(tuple(foot))
    assert (n_rho[0], n_h[0]) == pytest.approx(tuple(normal))


def test_distance_beside_the_shaft_is_horizontal_and_negative_inside():
    d, _, _, n_rho, n_h = spike_distance(SHAPE, np.array([0.007, 0.003]), np.array([0.05, 0.05]))
    assert d == pytest.approx([0.003, -0.001])
    assert (n_rho[0], n_h[0]) == pytest.approx((1.0, 0.0))
    assert (n_rho[1], n_h[1]) == pytest.approx((1.0, 0.0))  # outward from the spike still


def test_first_touch_on_the_apex_and_on_the_flank():
    # A rock centred on the line meets the apex head on, its centre one radius below.
    assert first_touch(SHAPE, 0.005, 0.0) == pytest.approx((0.0, -0.005))
    # Far enough out it meets the flank: the normal leans 90° − α = 60° from the vertical,
    # and its centre is at distance R from the flank along that normal.
    psi, height = first_touch(SHAPE, 0.005, 0.006)
    assert psi == pytest.approx(math.radians(60.0))
    d, *_ = spike_distance(SHAPE, np.array([0.006]), np.array([height]))
    assert d[0] == pytest.approx(0.005)


def test_a_straight_push_through_the_rocks_rebuilds_each_packing():
    """Matrix plus rocks met by a spike held on its line gives back the DEM trace: every jam
    peaks within 35 % of the trace's own peak (a stiffness cap may delay it by ≤ 3 mm),
    and the whole trace within 1.6 N rms."""
    grains = (0.008, 0.022)
    for seed, trace in enumerate(read_dem_ensemble(SOILS_DIR / "profiles/basalt_rocks_ensemble")):
        split = split_trace(trace.depth_m, trace.force_n, grains, 60.0, seed)
        order = np.argsort(trace.depth_m)
        force = np.interp(split.depth_m, trace.depth_m[order], trace.force_n[order])
        vertical, horizontal = straight_push(split.rocks, split.shape, split.depth_m)
        rebuilt = split.matrix_n + vertical
        assert split.rocks, "a basalt packing has jams"
        assert np.sqrt(np.mean((rebuilt - force) ** 2)) < 1.6
        for jam in split.jams:
            rise = (split.depth_m >= jam.start_m) & (split.depth_m <= jam.peak_m)
            met = (split.depth_m >= jam.start_m - 0.001) & (split.depth_m <= jam.peak_m + 0.003)
            assert rebuilt[met].max() > 0.65 * force[rise].max()
        # The rocks push sideways too: a stiff spike holds that, a compliant one yields.
        assert horizontal.max() > 1.0
        assert np.all(split.matrix_n <= force + 1e-9) and split.matrix_n.sum() < force.sum()
        assert split.depth_m[1] - split.depth_m[0] == pytest.approx(JAM_GRID_M)


def _one_rock_insertion(controller: str, offset_m: float):
    from dataclasses import replace

    from action_templates.experiment.insertion import InsertionSettings, run_insertion
    from action_templates.soil.rocks import Rock
    from action_templates.soil.truth import Mismatch, plant_truth

    soil = resolve_soil("martian_simulant")
    truth = plant_truth(soil, "empirical", Mismatch(1.0, 1.0))
    rock = Rock((offset_m, 0.0, 0.045), radius_m=0.006, give_way_n=12.0, stiffness_n_m=2.0e4)
    truth = replace(truth, rocks=(rock,), spike_shape=SpikeShape())
    return run_insertion(controller, truth, None, InsertionSettings(depth_m=0.07)).metrics


def test_a_stiff_arm_pushes_a_rock_loose_and_a_compliant_one_goes_round_it():
    """A 12 N rock 4 mm off the spike's line: the state-space arm holds its line and breaks
    the rock loose; plain impedance is pushed aside by the rock's slanted face, passes it
    without breaking it, with a smaller force and a larger sideways excursion. Met head on
    (no offset) the rock pushes nobody aside and both break it."""
    stiff, compliant = (_one_rock_insertion(c, 0.004) for c in ("state_space", "impedance"))
    assert stiff.rocks_given_way == 1 and compliant.rocks_given_way == 0
    assert compliant.max_lateral_mm > stiff.max_lateral_mm + 1.0
    assert compliant.peak_force_n < stiff.peak_force_n
    assert compliant.peak_rock_lateral_n < 12.0
    head_on = _one_rock_insertion("impedance", 0.0)
    assert head_on.rocks_given_way == 1 and head_on.max_lateral_mm < 0.5


def test_the_soil_holds_a_rock_sideways_with_broms_reaction_and_terzaghis_modulus():
    """P_r = (3 K_p γ z D + 9 c D) D, by hand; n_h = 200 γ / 1.35 follows the soil and its
    body's gravity (Terzaghi's 2.2 MN/m³ at γ ≈ 15 kN/m³)."""
    from action_templates.experiment.suite import SuiteSettings, soil_truth
    from action_templates.soil.truth import Mismatch, plant_truth

    soil = resolve_soil("basalt_rocks")
    strength = soil_truth(soil, SuiteSettings()).strength
    k_p = math.tan(math.radians(45.0 + 40.0 / 2.0)) ** 2
    assert strength.passive_coefficient == pytest.approx(k_p)
    hand = 3 * k_p * strength.unit_weight_n_m3 * 0.05 * 0.015 * 0.015
    assert strength.rock_passive_n(0.05, 0.015) == pytest.approx(hand)
    assert strength.subgrade_gradient_n_m3 == pytest.approx(200 * strength.unit_weight_n_m3 / 1.35)
    feme = {  # a FEME truth weighs with the body's gravity, and so does its soil's n_h
        g: plant_truth(soil.with_gravity(g), "feme", Mismatch(1.0, 1.0)).strength
        for g in (9.81, 1.62)
    }
    ratio = feme[1.62].subgrade_gradient_n_m3 / feme[9.81].subgrade_gradient_n_m3
    assert ratio == pytest.approx(1.62 / 9.81, rel=1e-6)
    moduli = {
        name: soil_truth(resolve_soil(name), SuiteSettings()).strength.subgrade_gradient_n_m3
        for name in ("clay_particles", "martian_simulant")
    }
    assert 1.8e6 < moduli["clay_particles"] < 2.6e6  # γ ≈ 15 kN/m³: Terzaghi's loose sand
    assert moduli["martian_simulant"] < 0.8 * moduli["clay_particles"]  # Mars' gravity


def test_every_jam_rock_sits_where_its_soil_can_hold_it():
    """A spike on its line pushes each rock sideways until it gives way; the placement keeps
    that push within the rock's passive resistance, in every packing."""
    from action_templates.soil.truth import Mismatch, plant_truth

    soil = resolve_soil("basalt_rocks")
    for packing in range(8):
        truth = plant_truth(soil, "dem", Mismatch(1.0, 1.0, packing))
        depth = np.arange(0.0, 0.09, 0.0001)
        for rock in truth.rocks:
            assert math.isfinite(rock.passive_n) and rock.passive_n > 0.0
            _, side = straight_push((rock,), truth.spike_shape, depth)
            assert side.max() <= rock.passive_n * 1.001 + 1e-9


def _kernel_rock(
    rock_offset, radius=0.005, stiffness=2.0e3, passive=math.inf, law=None, soil_damping=0.0
):
    """The compiled step on its own arrays: a vertical spike, no lateral soil, one rock
    (offset x, y and depth of its centre), the matrix ``law`` (none by default) with the
    soil's viscous ``soil_damping`` (N·s/m); ``step(depth, sinking)`` returns the report."""
    from action_templates.sim import soil_plant as sp

    law = np.array([[0.0, 1.0], [0.0, 0.0]]) if law is None else law
    state = sp.PlantState(1, law.shape[1])
    constants = state.packed  # its head
    constants[sp.TIP_Z] = -0.11
    constants[sp.SPIKE_LENGTH] = constants[sp.SHAPE_LENGTH] = 0.09
    constants[sp.VERTICAL_STIFFNESS] = 2.0e4
    constants[sp.MASS], constants[sp.ROCKING_INERTIA] = 0.265, 1e-4
    constants[sp.SPIKE_RADIUS], constants[sp.TIP_HALF_ANGLE] = 0.004, math.radians(30.0)
    constants[sp.ROCK_UNLOADING] = 1.0e5
    constants[sp.SOIL_DAMPING] = soil_damping
    state.law[:] = law
    state.layers[0] = 1.0  # every layer below the spike: none acts
    rocks = state.rocks
    rocks[0, sp.ROCK_OFFSET : sp.ROCK_OFFSET + 3] = rock_offset
    rocks[0, sp.ROCK_RADIUS], rocks[0, sp.ROCK_STIFFNESS] = radius, stiffness
    rocks[0, sp.ROCK_GIVE_WAY], rocks[0, sp.ROCK_PASSIVE] = 1e3, passive

    def step(depth: float, sinking: float = 0.0) -> np.ndarray:
        position = (0.0, 0.0, 0.11 - depth)
        still = (0.0, 0.0, 0.0)
        sp.soil_reaction(position, (0.0, 0.0, 0.0, 1.0), (0.0, 0.0, -sinking), still, state.packed)
        return state.report.copy()

    return step, rocks


def test_a_rock_loads_on_its_stiffness_and_lets_go_within_f_over_the_rebound():
    """Walton and Braun's contact, against the arithmetic: pressed 2 mm on k = 2 kN/m the
    rock pushes back k δ = 4 N; backing off F / k_u = 0.04 mm sheds all of it (on k alone
    it would take the whole 2 mm)."""
    from action_templates.sim import soil_plant as sp

    step, _ = _kernel_rock((0.0, 0.0, 0.035), radius=0.005)  # its top 30 mm deep
    step(0.001)  # the spike enters: the rock is placed
    assert step(0.030)[sp.ROCK_FORCE] == pytest.approx(0.0, abs=1e-9)
    assert step(0.032)[sp.ROCK_FORCE] == pytest.approx(2.0e3 * 0.002, rel=1e-6)
    back = 4.0 / 1.0e5
    assert step(0.032 - back / 2)[sp.ROCK_FORCE] == pytest.approx(2.0, rel=1e-3)
    assert step(0.032 - back * 1.01)[sp.ROCK_FORCE] == 0.0
    assert step(0.032)[sp.ROCK_FORCE] == pytest.approx(4.0, rel=1e-6)  # reloads on k_u


def test_a_rock_pushed_sideways_past_its_passive_resistance_moves_through_the_soil():
    """A rock beside the shaft, 1 mm into it on k = 2 kN/m (2 N), held by only 0.5 N: it
    pushes with 0.5 N and its centre moves away by the excess over the rebound stiffness."""
    from action_templates.sim import soil_plant as sp

    step, rocks = _kernel_rock((0.004 + 0.005 - 0.001, 0.0, 0.05), passive=0.5)
    step(0.09)
    report = step(0.09)
    assert report[sp.ROCK_LATERAL] == pytest.approx(0.5, rel=1e-9)
    assert rocks[0, sp.ROCK_CENTRE] == pytest.approx(0.008 + (2.0 - 0.5) / 1.0e5, rel=1e-6)
    assert step(0.09)[sp.ROCK_LATERAL] == pytest.approx(0.5, rel=1e-6)  # still at its limit


def test_the_soils_viscous_part_adds_c_s_times_the_speed_while_the_spike_advances():
    """The yield force is F(d) + c_s ḋ while sinking, F(d) at rest (the paper's Sec. 3.4
    damping): a spike 50 mm deep, pushed on, meets 200 N/m · d + 20 N·s/m · 38 mm/s."""
    from action_templates.sim import soil_plant as sp

    law = np.array([[0.0, 0.2], [0.0, 40.0]])  # F(d) = 200 N/m · d
    forces = {}
    for speed in (0.0, 0.038):
        step, _ = _kernel_rock((0.0, 0.0, 1.0), law=law, soil_damping=20.0)  # rock far off
        step(0.001)
        forces[speed] = step(0.05, sinking=speed)[sp.SPIKE_FORCE]
    assert forces[0.0] == pytest.approx(200.0 * 0.05, rel=1e-9)
    assert forces[0.038] == pytest.approx(200.0 * 0.05 + 20.0 * 0.038, rel=1e-9)
