"""Choose a soil-force model by name: ``feme``, ``penetration``, ``dem`` or ``empirical``.

Every model has a ``name`` and ``force(depth_m) -> N``: the vertical force resisting a spike
pushed to each depth (m, positive below the surface), zero above the surface.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from .dem import DemProfileModel, read_dem_ensemble, read_dem_trace
from .empirical import EmpiricalModel
from .feme import FemeModel
from .parameters import Soil
from .penetration import PenetrationModel


class ForceModel(Protocol):
    """A law for the vertical soil force on the spike against depth."""

    name: str

    def force(self, depth_m: ArrayLike) -> NDArray[np.float64]:
        """Return the resisting force in N at each depth in m."""
        ...


def _empirical(soil: Soil) -> ForceModel:
    if soil.empirical is None:
        raise InputError(
            soil.path or soil.name,
            None,
            "empirical",
            "the soil has no C1, C2: fit them with 'action-templates soil fit DATA.csv'",
        )
    return EmpiricalModel(soil.empirical)


def _dem(soil: Soil) -> ForceModel:
    if soil.dem is not None and soil.dem.ensemble is not None:
        traces = read_dem_ensemble(soil.dem.ensemble)
        if traces:
            return DemProfileModel(traces[0], traces[1:])
    if soil.dem is None or soil.dem.profile is None:
        raise InputError(
            soil.path or soil.name,
            None,
            "dem.profile",
            "the soil has no DEM trace: make one with 'action-templates soil dem-profile'",
        )
    if not soil.dem.profile.is_file():
        raise InputError(
            soil.path or soil.name,
            None,
            "dem.profile",
            f"no such trace file {soil.dem.profile}: make one with 'action-templates soil "
            f"dem-profile --soil {soil.name} --out DIR' and move DIR/seed_1.csv there",
        )
    return DemProfileModel(read_dem_trace(soil.dem.profile))


MODEL_BUILDERS: dict[str, Callable[[Soil], ForceModel]] = {
    "feme": FemeModel,
    "penetration": PenetrationModel,
    "dem": _dem,
    "empirical": _empirical,
}


def build_model(name: str, soil: Soil) -> ForceModel:
    """Return the force model ``name`` for ``soil``; ``preferred`` takes the soil's own choice."""
    if name == "preferred":
        name = soil.preferred_model
    try:
        builder = MODEL_BUILDERS[name]
    except KeyError:
        known = ", ".join(MODEL_BUILDERS)
        raise InputError(
            soil.path or soil.name, None, "model", f"unknown model {name!r} ({known})"
        ) from None
    return builder(soil)
