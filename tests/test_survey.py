"""The seismic self-survey: refraction times by hand, picks on the model's travel times,
the inversion's layer and offsets within their uncertainty, and the coupling flag."""

from __future__ import annotations

import ast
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


def test_picks_fall_on_their_branchs_travel_time_within_their_sigma():
    """Every pick the inversion keeps lies on the true travel time of the branch it was
    put on (direct x/v₁ or head x/v₂ + tᵢ, from the true positions) within 4 σ; the σ,
    from the records alone, hold 90 % of them within 2 σ."""
    receivers, result = _line()
    assert len(result.picks) >= 0.9 * len(result.plan.shots) * len(receivers)
    true_xy = {r.name: r.true_xy for r in receivers}
    z = []
    for p, branch in zip(result.picks, result.fit.branches, strict=True):
        if branch == "set aside":
            continue
        x = math.dist(true_xy[p.receiver], result.plan.shots[p.shot])
        truth = APOLLO.direct_s(x) if branch == "direct" else APOLLO.head_s(x)
        z.append(abs(p.time_s - float(truth)) / p.sigma_s)
    assert len(z) >= 0.9 * len(result.picks)
    assert max(z) <= 4.0 and np.mean(np.array(z) <= 2.0) >= 0.9


def test_the_inversion_finds_v1_and_offsets_and_says_why_the_rest_is_unresolved():
    """On the Apollo 14 line under the default noise the head wave, which decays as
    x^(−1/2) L^(−3/2), is lost in the noise beyond its crossover: v₁ comes back within
    3 σ, v₂ and h are unresolved with the reason, and the offsets hold the truth."""
    receivers, result = _line()
    fit = result.fit
    assert abs(fit.v1.value - 104.0) <= 3 * fit.v1.sigma and fit.v1.sigma < 0.01 * 104
    for unresolved in (fit.v2, fit.thickness):
        assert unresolved.value is None and unresolved.sigma is None
        assert unresolved.reason.startswith("no head-wave arrival")
    assert fit.layer is None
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


def test_a_line_too_short_for_the_head_wave_leaves_v2_and_h_unresolved():
    """Receivers at 3, 6 and 9 m see only the direct wave: v₁ comes back, v₂ and h are
    unresolved (no number, no σ) and say why, and the positions keep their prior's
    precision."""
    rng = np.random.default_rng(5)
    covariance = np.diag([0.005**2, 0.005**2])
    receivers = [
        Receiver(f"G{i}", (3.0 * i, 0.0), (3.0 * i, 0.0), covariance, 0.09, 0.1) for i in (1, 2, 3)
    ]
    shots = shots_along_line([(0.0, 0.0)], [r.true_xy for r in receivers], 0.0)
    fit = self_survey(SurveyPlan(APOLLO, shots), receivers, SENSOR, rng).fit
    assert fit.v1.value == pytest.approx(104.0, rel=0.1)
    assert not fit.v2.resolved and not fit.thickness.resolved
    assert "no head-wave arrival" in fit.v2.reason and "9.0 m" in fit.v2.reason
    for r in receivers:
        assert fit.offset(r.name, (0.0, 0.0))[1] <= 0.0051


def _surveyed_layout(tmp_path, name: str, survey: dict):
    """Return the Apollo 14 layout with ``survey``, its stations set as deployed where
    planned (no simulation), and the self-survey of that run."""
    import yaml

    from action_templates.execution.network import NetworkRun, stations_of
    from action_templates.execution.self_survey import survey_network
    from action_templates.network.layout import load_layout
    from action_templates.paths import WORLDS_DIR
    from action_templates.planning.planner import plan_network

    data = yaml.safe_load((WORLDS_DIR / "apollo14_ase.yaml").read_text())
    data["survey"] = survey
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    plan = plan_network(load_layout(path), load_registry())
    run = NetworkRun(plan, stations=stations_of(plan))
    for s in run.stations.values():
        s.ok, s.true_xyz, s.as_built_xyz = True, s.site_xyz, s.site_xyz
        s.covariance, s.true_depth_m, s.true_tilt_deg = ((1e-4, 0.0), (0.0, 1e-4)), 0.09, 0.1
    return run, survey_network(plan.layout, run.stations.values(), SENSOR, seed=1)


def test_the_layouts_regolith_and_thumper_make_the_records(tmp_path):
    """survey.regolith and survey.thumper act: the picks follow the given layer, the records
    the given noise."""
    results = {}
    for v1, noise in ((80.0, 1e-7), (120.0, 1e-6)):
        survey = {
            "shot_spacing_m": 10,
            "regolith": {"v1_m_s": v1, "v2_m_s": 300, "thickness_m": 8},
            "thumper": {"noise_m_s": noise},
        }
        results[v1] = _surveyed_layout(tmp_path, f"s{v1}", survey)[1]
    slow, fast = results[80.0], results[120.0]
    assert slow.plan.truth.v1_m_s == 80.0 and fast.plan.truth.v1_m_s == 120.0
    first = {(p.shot, p.receiver): p.time_s for p in slow.picks}
    g1 = next(p for p in fast.picks if p.receiver == "G1" and p.shot == 0)
    assert first[(0, "G1")] == pytest.approx(3.0 / 80.0, abs=0.002)
    assert g1.time_s == pytest.approx(3.0 / 120.0, abs=0.002)
    noise = [float(np.std(r["G3"][:100])) for r in (slow.records[0], fast.records[0])]
    assert noise[1] > 5 * noise[0]


def test_a_deep_regolith_is_reported_unresolved_with_the_reason(tmp_path):
    """25 m of regolith at 100 m/s over 150 m/s: the crossover, 2 h √((v₂ + v₁)/(v₂ − v₁))
    = 112 m, lies beyond the 94 m line, so no head wave comes first anywhere on it. The
    report gives v₁ with its σ and v₂ and the thickness as unresolved, saying why, in
    report.json and report.md (it once printed v₂ 4695 ± 0.07 and h 51.4 ± 0)."""
    import json

    from action_templates.execution.network import RunState
    from action_templates.execution.report import write_report

    deep = TwoLayer(100.0, 150.0, 25.0)
    assert deep.crossover_m == pytest.approx(2 * 25 * math.sqrt(250 / 50))
    assert deep.crossover_m > 94.0
    survey = {"shot_spacing_m": 5, "regolith": {"v1_m_s": 100, "v2_m_s": 150, "thickness_m": 25}}
    run, result = _surveyed_layout(tmp_path, "deep", survey)
    run.state = RunState.COMPLETE
    json_path, md_path = write_report(run, tmp_path / "out", result)
    layer = json.loads(json_path.read_text())["survey"]["layer"]
    assert abs(layer["v1_m_s"]["value"] - 100.0) <= 3 * layer["v1_m_s"]["sigma"]
    for key in ("v2_m_s", "thickness_m"):
        assert layer[key]["value"] is None and layer[key]["sigma"] is None
        assert layer[key]["unresolved"].startswith("no head-wave arrival")
        assert "crossover lies beyond" in layer[key]["unresolved"]
    md = md_path.read_text()
    assert "| thickness_m | unresolved: no head-wave arrival" in md
    assert "| v2_m_s | unresolved: no head-wave arrival" in md


class _Poisoned:
    """The simulator's truth after the records are made: any use of it fails."""

    def __getattr__(self, name):
        raise AssertionError(f"the survey read the truth's {name}")

    def __float__(self):
        raise AssertionError("the survey read the truth")


def test_the_survey_reads_nothing_of_the_truth_after_the_records():
    """The analysis (picks, inversion, coupling) takes the records, their start times, the
    shots, the rover's estimates and the instrument only: run on a thumper whose noise is
    NaN and with the true layer, positions and couplings poisoned, it gives the very same
    fit as the survey that made the records."""
    import dataclasses
    import inspect

    from action_templates.survey.refraction import invert
    from action_templates.survey.run import analyse

    receivers, result = _line()
    prior = {r.name: (r.estimate_xy, r.covariance) for r in receivers}
    settings = dataclasses.replace(result.plan.settings, noise_m_s=float("nan"))
    poisoned_plan = SurveyPlan(_Poisoned(), result.plan.shots, settings)
    for r in receivers:  # the truth is gone from the objects the test still holds
        object.__setattr__(r, "true_xy", _Poisoned())
    again = analyse(
        result.records, result.record_start_s, poisoned_plan.shots, prior, SENSOR, settings
    )
    assert again.picks == result.picks and again.missed == result.missed
    for name in ("v1", "v2", "thickness", "positions", "branches", "rms_s", "chi2_dof"):
        assert getattr(again.fit, name) == getattr(result.fit, name), name
    for name, covariance in result.fit.position_covariance.items():
        assert np.array_equal(again.fit.position_covariance[name], covariance)
    assert again.coupling == {r.name: result.coupling[r.name] for r in receivers}
    for function in (analyse, invert):
        names = set(inspect.signature(function).parameters)
        assert not names & {"truth", "plan", "receivers", "layer", "start"}, function


def _analysis_functions() -> dict[str, ast.FunctionDef]:
    """Return every function (and method) of the survey package that :func:`analyse`
    reaches by name, the simulator's and the coverage study's modules included in the
    search so that a call into them would be caught."""
    from action_templates.paths import PROJECT_ROOT

    defs: dict[str, list[ast.FunctionDef]] = {}
    for path in sorted((PROJECT_ROOT / "action_templates" / "survey").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef):
                defs.setdefault(node.name, []).append(node)
    reached: dict[str, ast.FunctionDef] = {}
    todo = ["analyse"]
    while todo:
        name = todo.pop()
        if name in reached or name not in defs:
            continue
        for function in defs[name]:
            reached[name] = function
            for node in ast.walk(function):
                if isinstance(node, ast.Name):
                    todo.append(node.id)
                elif isinstance(node, ast.Attribute):
                    todo.append(node.attr)
    return reached


def test_no_inversion_or_estimator_of_the_survey_reaches_the_truth():
    """Statically, over every function the analysis (picks, inversion, coupling) reaches:
    none is the simulator's (``shoot``, ``ground_velocity``, ``record``, the true
    ``coupling``, ``self_survey``) and none names anything true (``truth``, ``true_xy``,
    ``true_coupling``, ...); the dynamic check is the poisoned run above."""
    reached = _analysis_functions()
    analysis = {"analyse", "invert", "find_branches", "pick_records", "sta_lta", "akaike"}
    assert analysis | {"trigger_spans", "_couplings"} <= set(reached)
    simulator = {"shoot", "ground_velocity", "record", "coupling", "self_survey", "survey"}
    assert not simulator & set(reached), simulator & set(reached)
    for name, function in reached.items():
        for node in ast.walk(function):
            identifier = (
                node.id
                if isinstance(node, ast.Name)
                else node.attr
                if isinstance(node, ast.Attribute)
                else node.arg
                if isinstance(node, ast.arg | ast.keyword)
                else ""
            )
            assert "true" not in (identifier or "").lower(), (name, identifier)
            assert "truth" not in (identifier or "").lower(), (name, identifier)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("case", "resolved"),
    [(0, {"v1_m_s"}), (1, {"v1_m_s", "v2_m_s", "thickness_m"})],
    ids=["apollo14", "thin-quiet"],
)
def test_the_sigmas_cover_the_truth_over_200_noise_seeds(case: int, resolved: set[str]):
    """Over 200 noise seeds (records, the shots' place within a sample, the rover's
    estimates), every quantity a fit resolves has the truth within ±1 σ in 60–76 % of the
    fits and within ±2 σ in ≥ 90 %: on the Apollo 14 regolith, where the head wave is lost
    in the noise and v₂ and h are unresolved in every fit, and on a thin regolith under a
    quiet ground, where all three are resolved in every fit (the table, and its command,
    in docs/survey.md)."""
    from action_templates.survey.coverage import CASES, coverage, survey

    table = coverage([survey(CASES[case], seed, SENSOR) for seed in range(200)])
    layer = {"v1_m_s", "v2_m_s", "thickness_m"}
    for key, c in table.items():
        if key in layer - resolved:
            assert c.resolved == 0, (key, c)
            continue
        assert c.resolved == c.seeds == 200, (key, c)
        assert 0.60 <= c.within_1 <= 0.76 and c.within_2 >= 0.90, (key, c)


def test_picks_that_make_no_branch_leave_everything_unresolved():
    """Two picks 0.2 and 0.4 m from the shot (too close for an offset to mean anything, too
    few for a branch) make no branch: v₁, v₂ and h are unresolved as such (not as a missing
    head or direct wave), and the positions keep their prior."""
    from action_templates.survey.refraction import Pick, invert

    covariance = np.diag([0.01**2, 0.01**2])
    prior = {"G1": ((0.2, 0.0), covariance), "G2": ((0.4, 0.0), covariance)}
    picks = [Pick(0, "G1", 0.002, 0.0006), Pick(0, "G2", 0.004, 0.0006)]
    fit = invert(picks, [(0.0, 0.0)], prior)
    for estimate in (fit.v1, fit.v2, fit.thickness):
        assert not estimate.resolved and estimate.reason.startswith("no travel-time branch")
    assert fit.positions["G2"] == pytest.approx((0.4, 0.0))
    assert fit.offset("G2", (0.0, 0.0))[1] == pytest.approx(0.01, rel=1e-3)


@pytest.mark.parametrize("frequency_hz", [5.0, 25.0, 100.0])
def test_the_recorders_causal_filter_is_the_stationxml_response(frequency_hz: float):
    """The digital filter the records go through has the StationXML response's gain within
    1 % and phase within 2° (the bilinear transform's warping is under 3 % even at 100 Hz),
    and nothing comes out before an arrival goes in."""
    from action_templates.survey.waveforms import respond, wavelet

    fs = SENSOR.sample_rate_hz
    t = np.arange(int(4 * fs)) / fs
    counts = respond(1e-5 * np.sin(2 * np.pi * frequency_hz * t), SENSOR)
    steady = slice(int(2 * fs), None)  # the geophone's transient long gone
    basis = np.stack([np.sin(2 * np.pi * frequency_hz * t), np.cos(2 * np.pi * frequency_hz * t)])
    a, b = np.linalg.lstsq(basis[:, steady].T, counts[steady], rcond=None)[0]
    expected = SENSOR.counts_per_m_s(np.array([frequency_hz]))[0]
    assert abs(complex(a, b)) / 1e-5 == pytest.approx(abs(expected), rel=0.01)
    assert math.degrees(abs(np.angle(complex(a, b) / expected))) < 2.0
    onset = respond(1e-5 * wavelet(t - 0.5, 25.0), SENSOR)
    gain_25 = abs(SENSOR.counts_per_m_s(np.array([25.0]))[0])
    assert np.all(onset[t < 0.5] == 0.0) and np.abs(onset).max() > 0.3 * 1e-5 * gain_25


def test_the_recorders_filter_is_scipys_to_the_bit():
    """The response's digital filter (coefficients and the filtering of one record or many
    at once) is what SciPy's bilinear_zpk, zpk2sos and sosfilt make of it, bit for bit,
    over sensors drawn across their ranges."""
    from scipy.signal import bilinear_zpk, sosfilt, zpk2sos

    from action_templates.survey.waveforms import respond, response_section

    def section(sensor: GeophoneSensor) -> np.ndarray:
        return np.concatenate(response_section(sensor))[np.newaxis]

    rng = np.random.default_rng(5)
    for _ in range(200):
        sensor = GeophoneSensor(
            rng.uniform(1.0, 40.0),
            rng.uniform(0.05, 0.95),
            rng.uniform(1.0, 100.0),
            float(rng.choice([100.0, 250.0, 500.0, 2000.0])),
            rng.uniform(1e3, 1e6),
        )
        gain = sensor.sensitivity_v_m_s * sensor.digitizer_counts_per_v
        gain *= sensor.normalization_factor()
        sos = zpk2sos(*bilinear_zpk([0.0, 0.0], sensor.poles, gain, sensor.sample_rate_hz))
        assert np.array_equal(section(sensor), sos)
    velocity = rng.normal(0.0, 1e-5, (3, 700))
    assert np.array_equal(respond(velocity, SENSOR), sosfilt(section(SENSOR), velocity))
    assert np.array_equal(respond(velocity[1], SENSOR), sosfilt(section(SENSOR), velocity[1]))


def test_the_trigger_is_obspys_to_the_bit():
    """The picker's recursive STA/LTA and its trigger spans are ObsPy's recursive_sta_lta and
    trigger_onset, bit for bit, on every record of a survey line (a record at a time or all
    at once) and on noise with bursts that start, stop and run to the record's end."""
    from obspy.signal.trigger import recursive_sta_lta, trigger_onset

    from action_templates.survey.waveforms import TRIGGER_ON, sta_lta, trigger_spans

    _, result = _line()
    records = [counts.astype(float) for shot in result.records for counts in shot.values()]
    rng = np.random.default_rng(2)
    for k in range(20):
        noise = rng.normal(0.0, 3.0, 650)
        end = None if k % 3 == 0 else int(rng.integers(600, 650))  # to the end, or not
        burst = slice(int(rng.integers(80, 600)), end)
        noise[burst] *= rng.uniform(2.0, 40.0)
        records.append(noise)
    records.append(np.zeros(650))
    data = np.array(records)
    together = sta_lta(data, 10, 75)
    spans = 0
    for trace, ratio in zip(data, together, strict=True):
        expected = recursive_sta_lta(trace, 10, 75)
        assert np.array_equal(sta_lta(trace[np.newaxis], 10, 75)[0], expected, equal_nan=True)
        assert np.array_equal(ratio, expected, equal_nan=True)
        onsets = [tuple(int(i) for i in span) for span in trigger_onset(expected, TRIGGER_ON, 1.0)]
        assert trigger_spans(expected, TRIGGER_ON, 1.0) == onsets
        spans += len(onsets)
    assert spans > len(records) // 2


def test_a_survey_without_shots_or_receivers_records_and_picks_nothing():
    """No shots: no records, no picks, no fit, the receivers' coupling 0; no receivers:
    one empty record set a shot, all filtered and picked at once without an error."""
    receivers, _ = _line()
    empty = self_survey(SurveyPlan(APOLLO, ()), receivers, SENSOR, np.random.default_rng(1))
    assert empty.records == [] and empty.picks == [] and empty.fit is None
    assert empty.coupling == dict.fromkeys((r.name for r in receivers), 0.0)
    nobody = self_survey(
        SurveyPlan(APOLLO, ((0.0, 0.0), (5.0, 0.0))), [], SENSOR, np.random.default_rng(1)
    )
    assert nobody.records == [{}, {}] and nobody.picks == [] and nobody.missed == 0
