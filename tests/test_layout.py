"""Layouts: loading, their errors, placing sites on the terrain, the route and the plan."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import pytest
import yaml

from action_templates.cli import main
from action_templates.errors import InputError, PlanningError
from action_templates.network.layout import distance, load_layout
from action_templates.paths import WORLDS_DIR
from action_templates.planning.planner import plan_network
from action_templates.templates.registry import load_registry

APOLLO = WORLDS_DIR / "apollo14_ase.yaml"


@pytest.fixture(scope="module")
def registry():
    return load_registry()


def test_apollo_layout_resolves_distances_and_bearings():
    layout = load_layout(APOLLO)
    assert layout.gravity_m_s2 == pytest.approx(1.62519)
    planned = [layout.planned_distances(r)["thumper_start"] for r in layout.receivers]
    assert planned == pytest.approx([3.0, 49.0, 94.0])
    g2 = layout.receivers[1].position
    assert g2 == pytest.approx((49.0, 0.0), abs=1e-9)  # bearing 90° = east


@pytest.mark.parametrize(
    "name", ["apollo14_ase.yaml", "lab_three_soils.yaml", "mars_jezero_array.yaml"]
)
def test_shipped_layouts_plan(registry, name):
    layout = load_layout(WORLDS_DIR / name)
    plan = plan_network(layout, registry)
    assert len(plan.goal) == len(layout.receivers)
    state = plan.initial
    for step in plan.steps:
        assert step.action.applicable(state), step.name
        state = step.action.apply(state)
    assert plan.goal <= state
    for placed in plan.receivers:
        receiver = next(r for r in layout.receivers if r.name == placed.name)
        for source in layout.sources:
            error = distance(placed.site, source.position) - distance(
                receiver.position, source.position
            )
            assert abs(error) <= layout.tolerances.distance_m


def test_mars_array_refills_at_the_lander(registry):
    plan = plan_network(load_layout(WORLDS_DIR / "mars_jezero_array.yaml"), registry)
    assert sum(step.template == "refill_rack" for step in plan.steps) == 4
    assert [leg.end for leg in plan.legs].count("lander") == 1


def test_lab_layout_has_a_soil_per_box():
    layout = load_layout(WORLDS_DIR / "lab_three_soils.yaml")
    assert [layout.soil_at(r.position).name for r in layout.receivers] == [
        "basalt_rocks",
        "clay_particles",
        "martian_simulant",
    ]


def _write(tmp_path: Path, data: dict, name: str = "layout.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _apollo() -> dict:
    return yaml.safe_load(APOLLO.read_text())


def test_a_site_on_a_steep_crater_wall_is_moved_within_tolerance(tmp_path, registry):
    data = _apollo()
    # A crater of 4 m radius, 1.2 m deep, centred 3 m north of G2: G2 sits on its wall.
    data["world"]["terrain"]["craters"] = [{"center": [49.0, 3.0], "radius_m": 4.0, "depth_m": 1.2}]
    layout = load_layout(_write(tmp_path, data))
    plan = plan_network(layout, registry)
    g2 = next(r for r in plan.receivers if r.name == "G2")
    assert g2.moved_m > 0.05 and "slope" in g2.reason
    error = distance(g2.site, (0.0, 0.0)) - 49.0
    assert abs(error) <= 0.1
    assert float(plan.terrain.slope_deg(*g2.site)) <= 15.0


def test_a_layout_that_cannot_meet_its_distances_exits_3(tmp_path, capsys):
    data = _apollo()
    data["sources"].append({"name": "thumper_north", "position": [49.0, 20.0]})
    data["world"]["terrain"]["size_m"] = [110, 60]
    data["world"]["terrain"]["rocks"] = [{"center": [49.0, 0.0], "radius_m": 0.4}]
    data["tolerances"]["distance_m"] = 0.02
    path = _write(tmp_path, data)
    assert main(["plan", str(path)]) == 3
    err = capsys.readouterr().err
    assert "receiver G2" in err and "rock" in err and "no feasible point" in err
    with pytest.raises(PlanningError):
        plan_network(load_layout(path), load_registry())


@pytest.mark.parametrize("given", list(itertools.product([False, True], repeat=4)))
def test_a_receiver_is_placed_by_a_position_or_by_from_distance_and_bearing_alone(tmp_path, given):
    """Of ``position``, ``from``, ``distance_m`` and ``bearing_deg``, a receiver gives the
    first alone or the other three: every other choice is refused with one message."""
    fields = {
        "position": [10.0, 0.0],
        "from": "thumper_start",
        "distance_m": 3.0,
        "bearing_deg": 90,
    }
    data = _apollo()
    data["receivers"][0] = {
        "name": "G1",
        **{k: fields[k] for k, g in zip(fields, given, strict=True) if g},
    }
    path = _write(tmp_path, data)
    if given in [(True, False, False, False), (False, True, True, True)]:
        load_layout(path)
        return
    with pytest.raises(InputError, match=r"receivers\[0\]: .* is not a position \[x, y\] or a"):
        load_layout(path)


BROKEN = [
    (lambda d: d.update(colour="red"), "colour", "unknown field"),
    (lambda d: d["receivers"][0].update(position=[1, 2]), "receivers[0]", "is not a position"),
    (lambda d: d["receivers"][1].update({"from": "nowhere"}), "receivers[1].from", "no source"),
    (lambda d: d["world"].update(soil="cheese"), "world.soil", "unknown soil"),
    (lambda d: d["receivers"][2].update(name="G1"), "receivers[2].name", "used twice"),
    (lambda d: d["receivers"][2].update(distance_m=400.0), "world.terrain.size_m", "span 400"),
    (
        lambda d: (
            d["world"]["terrain"].update(center=[47, 0]),
            d["receivers"][2].update(distance_m=103),
        ),
        "receivers[2]",
        "not on the terrain",
    ),
    (
        lambda d: d["tolerances"].update(distance_m=-1),
        "tolerances.distance_m",
        "less than or equal",
    ),
    (lambda d: d.update(body="venus"), "body", "is not one of"),
    # FDSN codes, checked before any planning: a station 1–5 characters A–Z 0–9.
    (lambda d: d["receivers"][0].update(name="GEO123"), "receivers[0].name", "FDSN station"),
    (lambda d: d["receivers"][0].update(code="g1"), "receivers[0].code", "FDSN station"),
    (lambda d: d["receivers"][1].update(code="G1"), "receivers[1].code", "used twice"),
    (lambda d: d.update(network_code="ABC"), "network_code", "FDSN network"),
    (lambda d: d.update(start_time="yesterday"), "start_time", "ISO 8601"),
    (lambda d: d["origin"].update(body="mars"), "origin.body", "not the layout's body"),
    (
        lambda d: (d.update(body="mars"), d["origin"].update(body="mars")),
        "survey",
        "no default for mars",
    ),
    (
        lambda d: d["survey"].update(regolith={"v1_m_s": 300, "v2_m_s": 100, "thickness_m": 5}),
        "survey.regolith",
        "v1_m_s must be below v2_m_s",
    ),
]


@pytest.mark.parametrize(("change", "field", "message"), BROKEN)
def test_broken_layouts_exit_2_with_file_line_field(tmp_path, capsys, change, field, message):
    data = _apollo()
    change(data)
    path = _write(tmp_path, data)
    with pytest.raises(InputError) as info:
        load_layout(path)
    assert info.value.field == field
    assert message in info.value.message
    assert main(["plan", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"{path}:{info.value.line}: {field}: ")
    assert len(err.splitlines()) == 1


def test_yaml_syntax_error_in_a_layout(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text(APOLLO.read_text().replace("receivers:", "receivers: [", 1))
    assert main(["plan", str(path)]) == 2
    assert ": yaml: syntax error" in capsys.readouterr().err


def test_plan_writes_pddl(tmp_path, capsys):
    assert main(["plan", str(APOLLO), "--out", str(tmp_path)]) == 0
    domain = (tmp_path / "domain.pddl").read_text()
    problem = (tmp_path / "problem.pddl").read_text()
    for text in (domain, problem):
        depth = 0
        for char in text:
            depth += {"(": 1, ")": -1}.get(char, 0)
            assert depth >= 0
        assert depth == 0
    for action in ("drive_to", "grasp_geophone", "imu_realign", "place", "insert"):
        assert f"(:action {action}" in domain
    assert "(station_met site_G3)" in problem
    out = capsys.readouterr().out
    assert "21 steps" in out  # 7 a station, localise among them
    layout = load_layout(APOLLO)
    plan = plan_network(layout, load_registry())
    g3 = next(r for r in plan.receivers if r.name == "G3")
    assert (
        f"G3 -> g3 at (94.00, 0.00) m, slope {float(plan.terrain.slope_deg(*g3.site)):.1f}°" in out
    )


def test_route_drives_around_a_crater(registry, tmp_path):
    data = _apollo()
    data["world"]["terrain"]["craters"] = [{"center": [26.0, 0.0], "radius_m": 6.0, "depth_m": 2.5}]
    data["world"]["terrain"]["rocks"] = 0
    plan = plan_network(load_layout(_write(tmp_path, data)), registry)
    leg = next(leg for leg in plan.legs if leg.end == "G2")
    assert leg.length_m > 46.0 + 1.0  # longer than straight across
    closest = min(math.dist(p, (26.0, 0.0)) for p in leg.path)
    assert closest > 4.0  # it skirts the steep inner wall


def test_the_planner_backtracks_over_base_poses_and_says_when_none_works(tmp_path, registry):
    data = _apollo()
    data["world"]["terrain"]["craters"] = 0
    # A rock where the base would stand when approaching G1 (3, 0) from the lander (west).
    data["world"]["terrain"]["rocks"] = [{"center": [2.45, 0.0], "radius_m": 0.2}]
    layout = load_layout(_write(tmp_path, data))
    plan = plan_network(layout, registry)
    drive = next(s for s in plan.steps if s.name == "drive_to(rover, lander, site_G1)")
    x, y, heading = drive.option.poses["base"]
    assert abs(math.remainder(heading, 2 * math.pi)) > math.radians(20)  # not straight on
    assert math.dist((x, y), (2.45, 0.0)) > 0.2 + 0.5  # the base stands clear of the rock
    # Rocks all round G1 at the reach distance: no base pose works.
    ring = [
        {"center": [3.0 + 0.55 * math.cos(a), 0.55 * math.sin(a)], "radius_m": 0.12}
        for a in [math.radians(15 * k) for k in range(24)]
    ]
    data["world"]["terrain"]["rocks"] = ring
    with pytest.raises(
        PlanningError, match=r"iiwa_rover, leg lander → G1: .*no base pose around site_G1"
    ):
        plan_network(load_layout(_write(tmp_path, data, "ring.yaml")), registry)


def test_station_codes_network_code_start_time_and_longitude(tmp_path):
    """A receiver's code stands in for a name that is no FDSN code; a Mars longitude east of
    180° is given in (−180°, 180°]; the start time is read as UTC."""
    data = _apollo()
    data["receivers"][0].update(name="geophone_one", code="GONE")
    data.update(network_code="XA", start_time="2027-03-01T06:00:00Z", body="mars")
    del data["survey"]  # no default regolith on Mars
    data["origin"].update(lon_deg=226.2, body="mars")
    layout = load_layout(_write(tmp_path, data))
    assert [r.code for r in layout.receivers] == ["GONE", "G2", "G3"]
    assert layout.network_code == "XA"
    assert layout.start_time.isoformat() == "2027-03-01T06:00:00+00:00"
    assert layout.origin["lon_deg"] == pytest.approx(226.2 - 360.0)
    assert load_layout(APOLLO).network_code == "XX"  # the default


def test_the_survey_section_reaches_the_survey(tmp_path):
    """The survey's fields arrive as given; on the Moon the regolith defaults to Apollo 14's."""
    data = _apollo()
    data["survey"] = {
        "shot_spacing_m": 7.5,
        "regolith": {"v1_m_s": 90, "v2_m_s": 250, "thickness_m": 6},
        "thumper": {"wavelet_hz": 30, "noise_m_s": 1e-6},
    }
    spec = load_layout(_write(tmp_path, data)).survey
    regolith, thumper = spec.regolith, spec.thumper
    assert (spec.shot_spacing_m, regolith.v1_m_s, regolith.v2_m_s, regolith.thickness_m) == (
        7.5,
        90,
        250,
        6,
    )
    assert (thumper.wavelet_hz, thumper.noise_m_s, thumper.amplitude_m_s) == (30, 1e-6, 1e-3)
    assert load_layout(APOLLO).survey.regolith.v1_m_s == 104.0
