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
