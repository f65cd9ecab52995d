"""The seismic self-survey: refraction times by hand, picks on the model's travel times,
the inversion's layer and offsets within their uncertainty, and the coupling flag."""

from __future__ import annotations

import math

import numpy as np
import pytest

from action_templates.survey.refraction import TwoLayer
from action_templates.survey.run import Receiver, SurveyPlan, self_survey, shots_along_line
from action_templates.survey.sensor import GeophoneSensor
from action_templates.templates.registry import load_registry

pytest.importorskip("obspy")
SENSOR = GeophoneSensor.from_properties(load_registry().classes["geophone"].properties)
APOLLO = TwoLayer(104.0, 299.0, 8.5)


def test_two_layer_times_by_hand():
    """Watkins and Kovach's Apollo 14 layer: the head wave's intercept 2 h √(1/v₁² − 1/v₂²),
    and the crossover 2 h √((v₂ + v₁)/(v₂ − v₁)) ≈ 24 m, where both arrive together."""
    assert APOLLO.intercept_s == pytest.approx(2 * 8.5 * math.sqrt(1 / 104**2 - 1 / 299**2))
    assert APOLLO.crossover_m == pytest.approx(24.4, abs=0.1)
    x = APOLLO.crossover_m
    assert float(APOLLO.direct_s(x)) == pytest.approx(float(APOLLO.head_s(x)))
    assert float(APOLLO.first_arrival_s(10.0)) == pytest.approx(10.0 / 104.0)
    assert float(APOLLO.first_arrival_s(90.0)) == pytest.approx(90 / 299 + APOLLO.intercept_s)
    assert math.isnan(float(APOLLO.head_s(APOLLO.critical_m - 0.1)))


def test_shots_go_along_the_line_every_spacing():
    shots = shots_along_line([(0.0, 0.0)], [(3.0, 0.0), (94.0, 0.0)], 5.0)
    assert shots[0] == (0.0, 0.0) and len(shots) == 1 + 18
    assert shots[1] == pytest.approx((5.0, 0.0)) and shots[-1] == pytest.approx((90.0, 0.0))
    assert shots_along_line([(0.0, 0.0)], [(94.0, 0.0)], 0.0) == ((0.0, 0.0),)


def _line(depth_g2: float = 0.09, seed: int = 3):
    rng = np.random.default_rng(seed)
    covariance = np.diag([0.01**2, 0.04**2])
    truth = {"G1": (3.0, 0.004), "G2": (49.0, -0.01), "G3": (94.02, 0.03)}
    receivers = []
    for name, xy in truth.items():
        estimate = tuple(np.array(xy) + rng.multivariate_normal(np.zeros(2), covariance))
        depth = depth_g2 if name == "G2" else 0.09
        receivers.append(Receiver(name, xy, estimate, covariance, depth, 0.2))
    shots = shots_along_line([(0.0, 0.0)], list(truth.values()), 5.0)
    return receivers, self_survey(SurveyPlan(APOLLO, shots), receivers, SENSOR, rng)


def test_picks_fall_on_the_models_travel_times_within_a_sample():
    receivers, result = _line()
    sample = 1.0 / SENSOR.sample_rate_hz
    assert len(result.picks) >= 0.9 * len(result.plan.shots) * len(receivers)
    true_xy = {r.name: r.true_xy for r in receivers}
    for p in result.picks:
        x = math.dist(true_xy[p.receiver], result.plan.shots[p.shot])
        assert abs(p.time_s - float(APOLLO.first_arrival_s(x))) <= sample + 1e-9


def test_the_inversion_finds_the_layer_and_offsets_within_their_uncertainty():
    receivers, result = _line()
    fit = result.fit
    for value, truth, sigma in zip(
        (fit.layer.v1_m_s, fit.layer.v2_m_s, fit.layer.thickness_m),
        (104.0, 299.0, 8.5),
        fit.layer_sigma,
        strict=True,
    ):
        assert abs(value - truth) <= 3 * sigma and sigma < 0.1 * truth
    for r in receivers:
        distance, sigma = fit.offset(r.name, (0.0, 0.0))
        assert abs(distance - math.hypot(*r.true_xy)) <= 3 * sigma
    assert fit.rms_s < 2.0 / SENSOR.sample_rate_hz


def test_a_half_inserted_geophone_is_found_by_its_amplitudes():
    """G2 pushed in only 45 mm couples a quarter as well: the survey's amplitude estimate
    says so and flags it; the fully inserted ones estimate near 1."""
    _, result = _line(depth_g2=0.045)
    assert result.poorly_coupled == ["G2"]
    assert result.coupling["G2"] == pytest.approx(result.true_coupling["G2"], rel=0.2)
    assert result.coupling["G1"] == pytest.approx(1.0, rel=0.2)


def test_a_line_too_short_for_the_head_wave_still_fits_a_finite_layer():
    """Receivers at 3, 6 and 9 m see only the direct wave: v₁ comes back, v₂ and h stay
    finite (bounded) with a large σ, and the positions keep their prior's precision."""
    rng = np.random.default_rng(5)
    covariance = np.diag([0.005**2, 0.005**2])
    receivers = [
        Receiver(f"G{i}", (3.0 * i, 0.0), (3.0 * i, 0.0), covariance, 0.09, 0.1) for i in (1, 2, 3)
    ]
    shots = shots_along_line([(0.0, 0.0)], [r.true_xy for r in receivers], 0.0)
    fit = self_survey(SurveyPlan(APOLLO, shots), receivers, SENSOR, rng).fit
    assert fit.layer.v1_m_s == pytest.approx(104.0, rel=0.1)
    assert math.isfinite(fit.layer.v2_m_s) and math.isfinite(fit.layer.thickness_m)
    for r in receivers:
        assert fit.offset(r.name, (0.0, 0.0))[1] <= 0.0051


def test_the_layouts_regolith_and_thumper_make_the_records(tmp_path):
    """survey.regolith and survey.thumper act: the picks follow the given layer, the records
    the given noise."""
    import yaml

    from action_templates.execution.network import NetworkRun, _stations
    from action_templates.execution.self_survey import survey_network
    from action_templates.network.layout import load_layout
    from action_templates.paths import WORLDS_DIR
    from action_templates.planning.planner import plan_network

    results = {}
    for v1, noise in ((80.0, 1e-7), (120.0, 1e-6)):
        data = yaml.safe_load((WORLDS_DIR / "apollo14_ase.yaml").read_text())
        data["survey"] = {
            "shot_spacing_m": 10,
            "regolith": {"v1_m_s": v1, "v2_m_s": 300, "thickness_m": 8},
            "thumper": {"noise_m_s": noise},
        }
        path = tmp_path / f"s{v1}.yaml"
        path.write_text(yaml.safe_dump(data, sort_keys=False))
        plan = plan_network(load_layout(path), load_registry())
        run = NetworkRun(plan, stations=_stations(plan))
        for s in run.stations.values():
            s.ok, s.true_xyz, s.as_built_xyz = True, s.site_xyz, s.site_xyz
            s.covariance, s.true_depth_m, s.true_tilt_deg = ((1e-4, 0.0), (0.0, 1e-4)), 0.09, 0.1
        results[v1] = survey_network(run, SENSOR, seed=1)
    slow, fast = results[80.0], results[120.0]
    assert slow.plan.truth.v1_m_s == 80.0 and fast.plan.truth.v1_m_s == 120.0
    first = {(p.shot, p.receiver): p.time_s for p in slow.picks}
    g1 = next(p for p in fast.picks if p.receiver == "G1" and p.shot == 0)
    assert first[(0, "G1")] == pytest.approx(3.0 / 80.0, abs=0.002)
    assert g1.time_s == pytest.approx(3.0 / 120.0, abs=0.002)
    noise = [float(np.std(r["G3"][:100])) for r in (slow.records[0], fast.records[0])]
    assert noise[1] > 5 * noise[0]
