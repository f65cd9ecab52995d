"""The layout's own checks before planning: receivers whose tolerance discs overlap."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from action_templates.errors import PlanningError
from action_templates.network.layout import Station, distance, load_layout
from action_templates.network.sites import check_layout
from action_templates.paths import WORLDS_DIR


def first_overlap(receivers, closest):
    """Return the first pair (in the layout's order) nearer than ``closest``, or None."""
    for i, a in enumerate(receivers):
        for b in receivers[i + 1 :]:
            if distance(a.position, b.position) < closest:
                return a, b
    return None


@pytest.mark.parametrize("seed", range(6))
def test_the_first_pair_of_receivers_too_close_is_named(seed):
    layout = load_layout(WORLDS_DIR / "apollo14_ase.yaml")
    rng = np.random.default_rng(seed)
    points = rng.uniform(5.0, 35.0, size=(200, 2))
    receivers = tuple(Station(f"R{i}", (float(x), float(y))) for i, (x, y) in enumerate(points))
    layout = dataclasses.replace(layout, receivers=receivers)
    pair = first_overlap(receivers, 2 * layout.tolerances.distance_m + 0.1)
    if pair is None:
        check_layout(layout)
        return
    a, b = pair
    with pytest.raises(PlanningError, match=rf"receivers {a.name} and {b.name} are "):
        check_layout(layout)


def test_receivers_just_clear_of_each_other_pass():
    layout = load_layout(WORLDS_DIR / "apollo14_ase.yaml")
    closest = 2 * layout.tolerances.distance_m + 0.1
    receivers = tuple(Station(f"R{i}", (5.0 + closest * 1.0001 * i, 3.0)) for i in range(500))
    check_layout(dataclasses.replace(layout, receivers=receivers))
