"""The simulated soil's truth, with a seeded mismatch, and the controller's own model of it.

The plant's law differs from the paper's numbers by a mismatch drawn once per run: with
``mismatch`` = 0.2 the constants are scaled by independent factors uniform in [0.8, 1.2]
(C1 and C2 of the empirical law; the weight and the other terms of the FEME; the whole
trace of the DEM). Controllers get their own model separately and never see these factors.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .dem import DemProfileModel, read_dem_trace
from .empirical import EmpiricalModel
from .feme import SPIKE_LENGTH_M, FemeModel
from .models import build_model
from .parameters import EmpiricalParameters, Soil
from .plant_truth import PlantTruth
from .tabulated import TabulatedForce

TRUTH_DEPTH_M = 1.2 * SPIKE_LENGTH_M


@dataclass(frozen=True)
class Mismatch:
    """The two scale factors a run's plant applies (dimensionless)."""

    first: float
    second: float

    @classmethod
    def draw(cls, spread: float, rng: np.random.Generator) -> Mismatch:
        """Draw both factors uniformly in [1 − spread, 1 + spread]."""
        if not 0.0 <= spread < 1.0:
            raise ValueError(f"mismatch must lie in [0, 1), got {spread}")
        low, high = 1.0 - spread, 1.0 + spread
        return cls(float(rng.uniform(low, high)), float(rng.uniform(low, high)))


def _empirical(soil: Soil, m: Mismatch) -> tuple[TabulatedForce, str, EmpiricalParameters]:
    if soil.empirical is None:
        raise InputError(soil.path or soil.name, None, "empirical", "no C1, C2 for the plant")
    constants = EmpiricalParameters(
        soil.empirical.c1_n_m2 * m.first, soil.empirical.c2_n_m * m.second
    )
    law = TabulatedForce.from_model(EmpiricalModel(constants), TRUTH_DEPTH_M)
    description = f"empirical C1 = {constants.c1_n_m2:.1f} N/m², C2 = {constants.c2_n_m:.2f} N/m"
    return law, description, constants


def _feme(soil: Soil, m: Mismatch) -> tuple[TabulatedForce, str, None]:
    weight = TabulatedForce.from_model(
        FemeModel(soil.with_gravity(soil.gravity_m_s2 * m.first)), TRUTH_DEPTH_M
    )
    law = TabulatedForce("feme", weight.depth_m, weight.force_n * m.second)
    return law, f"FEME with weight × {m.first:.3f}, all × {m.second:.3f}", None


def _dem(soil: Soil, m: Mismatch) -> tuple[TabulatedForce, str, None]:
    if soil.dem is None or soil.dem.profile is None or not soil.dem.profile.is_file():
        raise InputError(soil.path or soil.name, None, "dem.profile", "no DEM trace for the plant")
    model = DemProfileModel(read_dem_trace(soil.dem.profile))
    depth = np.linspace(0.0, TRUTH_DEPTH_M, 4001)
    force = model.raw_force(depth)
    last = force[np.isfinite(force)][-1]
    force = np.where(np.isfinite(force), force, last) * m.first
    law = TabulatedForce("dem", depth, np.clip(force, 0.0, None))
    deepest = model.trace.depth_m.max()
    return law, f"YADE trace × {m.first:.3f} (held at its last value past {deepest:.3f} m)", None


TruthBuilder = Callable[[Soil, Mismatch], tuple[TabulatedForce, str, EmpiricalParameters | None]]
TRUTH_BUILDERS: dict[str, TruthBuilder] = {
    "empirical": _empirical,
    "feme": _feme,
    "dem": _dem,
}


def default_truth(soil: Soil) -> str:
    """Return the truth a soil is simulated with: its DEM trace if preferred, else C1/C2."""
    if soil.preferred_model == "dem":
        return "dem"
    return "empirical" if soil.empirical is not None else "feme"


def plant_truth(soil: Soil, name: str, mismatch: Mismatch) -> PlantTruth:
    """Return the plant's truth law ``name`` (or ``default``) for ``soil``."""
    if name == "default":
        name = default_truth(soil)
    try:
        builder = TRUTH_BUILDERS[name]
    except KeyError:
        known = ", ".join(["default", *TRUTH_BUILDERS])
        raise InputError("--truth", None, "truth", f"unknown truth {name!r} ({known})") from None
    law, description, constants = builder(soil, mismatch)
    return PlantTruth(law, soil, description, constants)


def controller_model_name(soil: Soil) -> str:
    """Return the model a controller's feed-forward uses by default: the soil's measured
    C1, C2 (Table 1) where it has them, else its preferred model."""
    return "empirical" if soil.empirical is not None else soil.preferred_model


def controller_law(soil: Soil) -> TabulatedForce:
    """Return the feed-forward law a controller uses for ``soil`` by default (N against m)."""
    return TabulatedForce.from_model(build_model(controller_model_name(soil), soil))
