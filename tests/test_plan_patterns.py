"""Legs alike but for their objects' names share one symbolic search, and plan as if each
had its own."""

from __future__ import annotations

import gc
from pathlib import Path

import numpy as np
import pytest

from action_templates.model.search import cheapest_plan
from action_templates.network.layout import Layout, Station, TerrainSpec, Tolerances
from action_templates.paths import SOILS_DIR
from action_templates.planning import planner
from action_templates.planning.planner import LegPatterns, leg_actions, plan_network
from action_templates.soil.parameters import load_soil
from action_templates.templates.registry import load_registry


@pytest.fixture(scope="module")
def registry():
    return load_registry()


def line(n: int) -> Layout:
    """Return ``n`` receivers 2 m apart on flat ground east of the lander, four a load, the
    rover to end at the lander (a goal of the last leg only)."""
    length = 2.0 * n + 4
    return Layout(
        name=f"line-{n}",
        body="moon",
        seed=1,
        terrain=TerrainSpec((length, 6.0), (length / 2 - 2, 0.0), 0.5, 0.0, 0, 0),
        soil=load_soil(SOILS_DIR / "lunar_regolith.yaml"),
        soil_regions=(),
        lander=(0.0, 0.0),
        rack_capacity=4,
        odometry_drift=0.0,
        sources=(Station("shot", (0.0, 1.0)),),
        receivers=tuple(Station(f"R{i}", (2.0 + 2.0 * i, 0.0)) for i in range(n)),
        tolerances=Tolerances(0.1, 7.0, 15.0),
        controller="impedance_ff",
        end_effector="docking",
        path=Path("line.yaml"),
        goals=("at_base(rover, lander)",),
    )


def searched_per_leg(self, state, goal, places, geophones):
    """The reference: ground the leg's own actions and search them, every leg."""
    actions = leg_actions(self.registry, dict(self.objects), places, geophones)
    return lambda banned: cheapest_plan(state, goal, [a for a in actions if a.name not in banned])


def test_a_network_plans_the_same_as_with_a_search_for_every_leg(registry, monkeypatch):
    layout = line(30)  # the third load is g9-g12, whose names sort g10, g11, g12, g9
    grounded = []
    monkeypatch.setattr(planner, "leg_actions", lambda *a: grounded.append(a) or leg_actions(*a))
    plan = plan_network(layout, registry)
    assert len(grounded) < len(plan.legs) / 3  # most legs reused a pattern's search
    monkeypatch.setattr(LegPatterns, "proposer", searched_per_leg)
    expected = plan_network(layout, registry)
    assert [s.name for s in plan.steps] == [s.name for s in expected.steps]
    assert [s.action for s in plan.steps] == [s.action for s in expected.steps]
    for step, same in zip(plan.steps, expected.steps, strict=True):
        assert step.option.key == same.option.key
        assert step.option.poses.keys() == same.option.poses.keys()
        for name, pose in step.option.poses.items():
            assert np.array_equal(pose, same.option.poses[name])
    assert expected.steps[-1].name == "drive_to(rover, site_R29, lander)"
    refills = [s.name for s in expected.steps if s.template == "refill_rack"]
    assert refills[4:8] == [f"refill_rack(rover, g{i}, lander)" for i in (10, 11, 12, 9)]


def test_planning_pauses_the_cycle_collector_and_leaves_no_cycles(registry, monkeypatch):
    """The collector is off while a network is planned and as it was after; the plan leaves
    nothing for it to collect (its pause costs no memory)."""
    plan_network(line(9), registry)  # the kernels loaded: what is left then is the plan's
    seen = []
    chain = planner.chain_templates
    monkeypatch.setattr(
        planner, "chain_templates", lambda *a: seen.append(gc.isenabled()) or chain(*a)
    )
    gc.collect()
    assert gc.isenabled()
    plan_network(line(9), registry)
    assert seen == [False] and gc.isenabled()
    try:
        gc.disable()
        plan_network(line(9), registry)
        assert not gc.isenabled()
        assert gc.collect() == 0
    finally:
        gc.enable()
