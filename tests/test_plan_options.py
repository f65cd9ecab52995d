"""Options checked only as far as the planner asks for them (process.base.Checked): the
candidates are checked lazily, and a network plans as if every option were checked first."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from action_templates.network.layout import Layout, Station, TerrainSpec, Tolerances
from action_templates.paths import SOILS_DIR
from action_templates.planning.planner import plan_network
from action_templates.process import base
from action_templates.process.base import Feasibility, Option
from action_templates.soil.parameters import load_soil
from action_templates.templates.registry import load_registry


def test_candidates_are_checked_only_as_far_as_asked():
    checked: list[int] = []
    candidates = [None, "the first failure", Option(key=2), "another", Option(key=4)]

    def results():
        for i, result in enumerate(candidates):
            checked.append(i)
            yield result

    feasibility = Feasibility.checked(results(), "none passes")
    assert checked == []
    assert feasibility.ok and checked == [0, 1, 2]
    assert next(iter(feasibility.options)).key == 2 and checked == [0, 1, 2]
    assert feasibility.options[1].key == 4 and checked == [0, 1, 2, 3, 4]
    assert [o.key for o in feasibility.options] == [2, 4] and len(feasibility.options) == 2
    assert checked == [0, 1, 2, 3, 4]  # each once


def test_the_reason_is_the_first_failure_or_otherwise_when_none_passes():
    assert Feasibility.checked(["why", Option(), "later"], "none").reason == "why"
    assert Feasibility.checked([None, Option()], "none").reason == ""
    refused = Feasibility.checked([None, None], "none")
    assert not refused.ok and refused.reason == "none" and refused.options[:] == []
    assert Feasibility.checked([], "none").reason == "none"
    assert Feasibility((Option(),), "given").reason == "given"  # a plain sequence: as given


def rough(seed: int) -> Layout:
    """Return receivers with rocks about them (some base poses are not clear) and craters
    (some surface points out of the arm's reach)."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-10, 10, (int(rng.integers(3, 10)), 2))
    rocks = []
    for x, y in xy:
        for _ in range(int(rng.integers(0, 4))):
            a, d = rng.uniform(0, 2 * np.pi), rng.uniform(0.7, 1.6)
            centre = [float(x + d * np.cos(a)), float(y + d * np.sin(a))]
            rocks.append({"center": centre, "radius_m": float(rng.uniform(0.05, 0.15))})
    craters = tuple(
        {
            "center": [float(x + rng.uniform(-3, 3)), float(y + rng.uniform(-3, 3))],
            "radius_m": float(rng.uniform(1.0, 4.0)),
            "depth_m": float(rng.uniform(0.1, 0.5)),
        }
        for x, y in xy[: int(rng.integers(0, len(xy) + 1))]
    )
    roughness = float(rng.uniform(0.0, 0.1))
    return Layout(
        name="rough",
        body="moon",
        seed=seed,
        terrain=TerrainSpec((30.0, 30.0), (0.0, 0.0), 0.25, roughness, craters, tuple(rocks)),
        soil=load_soil(SOILS_DIR / "lunar_regolith.yaml"),
        soil_regions=(),
        lander=(0.0, 0.0),
        rack_capacity=int(rng.integers(1, 5)),
        odometry_drift=0.0,
        sources=(Station("shot", (0.0, 1.0)),),
        receivers=tuple(Station(f"R{i}", (float(x), float(y))) for i, (x, y) in enumerate(xy)),
        tolerances=Tolerances(float(rng.uniform(0.05, 0.4)), 7.0, 15.0),
        controller="impedance_ff",
        end_effector="docking",
        path=Path("rough.yaml"),
    )


def every_option_first(cls, results, otherwise=""):
    """The reference: check every candidate before the planner sees any."""
    results = list(results)
    options = tuple(r for r in results if isinstance(r, Option))
    failure = next((r for r in results if isinstance(r, str) and r), "")
    return cls(options, failure or ("" if options else otherwise))


def plan_summary(layout: Layout) -> tuple:
    """Return the legs, steps (names, option keys and poses) and assignment of a plan."""
    plan = plan_network(layout, load_registry())
    steps = [
        (s.name, s.option.key, {k: np.asarray(v).tolist() for k, v in s.option.poses.items()})
        for s in plan.steps
    ]
    return [(leg.start, leg.end, leg.path) for leg in plan.legs], steps, plan.assignment


@pytest.mark.parametrize("seed", [12])  # drive headings and surface points fail, not all
def test_a_network_plans_as_if_every_option_were_checked_first(seed, monkeypatch):
    failed: list[str] = []

    def counted(cls, results, otherwise=""):
        def noted():
            for result in results:
                if not isinstance(result, Option):
                    failed.append("drive" if otherwise else "place")
                yield result

        return cls(base.Checked(noted(), otherwise))

    monkeypatch.setattr(Feasibility, "checked", classmethod(counted))
    lazily = plan_summary(rough(seed))
    assert {"drive", "place"} <= set(failed)
    monkeypatch.setattr(Feasibility, "checked", classmethod(every_option_first))
    assert plan_summary(rough(seed)) == lazily
