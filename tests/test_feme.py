"""FEME N factors and forces against independent, hand-written calculations."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar

from action_templates.soil.feme import (
    FemeModel,
    beta_range_deg,
    critical_beta_deg,
    critical_n_factors,
    n_factors,
)
from action_templates.soil.parameters import GRAVITY_M_S2, resolve_soil


def hand_factors(alpha: float, delta: float, phi: float, beta: float) -> tuple[float, ...]:
    """McKyes' factors written out term by term (McKyes 1985, Soil Cutting and Tillage, ch. 4;
    degrees in)."""
    a, d, p, b = (math.radians(v) for v in (alpha, delta, phi, beta))
    cot = lambda x: math.cos(x) / math.sin(x)  # noqa: E731
    big_d = math.cos(a + d) + math.sin(a + d) * cot(b + p)
    return (
        (cot(a) + cot(b)) / (2 * big_d),
        (cot(a) + cot(b)) / big_d,
        (1 + cot(b) * cot(b + p)) / big_d,
        (1 - cot(a) * cot(b + p)) / big_d,
    )


@pytest.mark.parametrize(
    ("alpha", "beta_expected", "n_gamma_expected"), [(60.0, 28.1, 1.82), (90.0, 16.2, 4.16)]
)
def test_check_values_from_facts(alpha: float, beta_expected: float, n_gamma_expected: float):
    factors = critical_n_factors(alpha, 20.0, 35.0)
    assert factors.beta_deg == pytest.approx(beta_expected, abs=0.05)
    assert factors.n_gamma == pytest.approx(n_gamma_expected, abs=0.005)


def test_n_factors_match_hand_formulas_at_fixed_beta():
    got = n_factors(75.0, 18.0, 38.0, 22.0)
    assert (got.n_gamma, got.n_q, got.n_c, got.n_a) == pytest.approx(
        hand_factors(75.0, 18.0, 38.0, 22.0), rel=1e-12
    )


def test_vertical_spike_n_a_is_one_over_d():
    # cot 90° = 0, so N_a = 1 / D exactly.
    got = n_factors(90.0, 20.0, 35.0, 16.0)
    big_d = math.cos(math.radians(110)) + math.sin(math.radians(110)) / math.tan(math.radians(51))
    assert got.n_a == pytest.approx(1.0 / big_d, rel=1e-12)


@settings(max_examples=60, deadline=None)
@given(
    alpha=st.floats(30.0, 120.0),
    delta=st.floats(0.0, 35.0),
    phi=st.floats(15.0, 45.0),
    weights=st.tuples(*(st.floats(0.0, 1000.0) for _ in range(4))).filter(
        lambda w: w[0] + w[2] > 1
    ),
)
def test_golden_section_finds_the_minimum_of_a_dense_scan(alpha, delta, phi, weights):
    assume(alpha + delta + phi < 175.0)
    lo, hi = beta_range_deg(alpha, delta, phi)
    scan = np.linspace(max(lo, 0.05), hi - 0.05, 4000)
    values = [np.dot(weights, hand_factors(alpha, delta, phi, b)) for b in scan]
    best = float(critical_beta_deg(alpha, delta, phi, weights=weights)[0])
    lowest = min(values)  # may be negative where the adhesion term's N factor is
    assert np.dot(weights, hand_factors(alpha, delta, phi, best)) <= lowest + 1e-9 * abs(lowest)


def test_no_wedge_when_angles_sum_past_180():
    with pytest.raises(ValueError, match="no failure wedge"):
        beta_range_deg(120.0, 30.0, 40.0)
    with pytest.raises(ValueError, match="outside"):
        n_factors(90.0, 20.0, 35.0, 40.0)


def test_feme_force_matches_a_hand_calculation():
    soil = resolve_soil("martian_simulant")
    depth, width = 0.05, 0.008
    gamma = soil.density_kg_m3 * 9.80665
    q, c, ca = soil.surcharge_pa, soil.cohesion_pa, soil.adhesion_pa
    delta, phi = soil.soil_tool_friction_deg, soil.friction_angle_deg

    def total(beta: float) -> float:
        n_g, n_q, n_c, n_a = hand_factors(90.0, delta, phi, beta)
        return (
            gamma * depth**2 * n_g + q * depth * n_q + c * depth * n_c + ca * depth * n_a
        ) * width

    best = minimize_scalar(
        total,
        bounds=(0.01, 180 - 90 - delta - phi - 0.01),
        method="bounded",
        options={"xatol": 1e-10},
    )
    model = FemeModel(soil)
    assert model.total_force(depth)[0] == pytest.approx(best.fun, rel=1e-8)
    # Vertical spike: f_e,3 = F cos(0° + δ), see the module's angle convention.
    assert model.force(depth)[0] == pytest.approx(
        best.fun * math.cos(math.radians(delta)), rel=1e-8
    )


def test_weight_term_scales_with_gravity_and_depth_squared():
    sand = replace(resolve_soil("clay_particles"), cohesion_pa=0.0, adhesion_pa=0.0)
    depth = np.array([0.02, 0.04, 0.09])
    earth = FemeModel(sand.with_gravity(GRAVITY_M_S2["earth"])).force(depth)
    moon = FemeModel(sand.with_gravity(GRAVITY_M_S2["moon"])).force(depth)
    np.testing.assert_allclose(
        moon / earth, GRAVITY_M_S2["moon"] / GRAVITY_M_S2["earth"], rtol=1e-9
    )
    np.testing.assert_allclose(earth / earth[0], (depth / depth[0]) ** 2, rtol=1e-9)


def test_cohesive_force_grows_with_gravity_but_less_than_proportionally():
    soil = resolve_soil("lunar_regolith")
    depth = np.array([0.09])
    moon = FemeModel(soil).force(depth)[0]
    earth = FemeModel(soil.with_gravity(GRAVITY_M_S2["earth"])).force(depth)[0]
    assert moon < earth < moon * GRAVITY_M_S2["earth"] / GRAVITY_M_S2["moon"]


def test_force_is_zero_above_the_surface_and_increasing_below():
    force = FemeModel(resolve_soil("lunar_regolith")).force(np.linspace(-0.01, 0.09, 101))
    assert np.all(force[:10] == 0.0)
    assert np.all(np.diff(force[10:]) > 0.0)
