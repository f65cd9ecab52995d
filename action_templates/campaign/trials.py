"""One trial of an insertion campaign: a seeded draw, one insertion and release, its outcome."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from ..control import FEED_FORWARD_CONTROLLERS
from ..execution.network import deploy_network
from ..experiment.insertion import InsertionSettings, run_insertion
from ..network.layout import distance, load_layout
from ..planning.planner import plan_network
from ..soil.parameters import load_soil
from ..soil.truth import Mismatch, controller_law, plant_truth
from ..templates.registry import load_registry
from .draws import Variation, draw_values

#: A trial succeeds when the spike ends within this of full depth (mm) and stands within
#: the tilt limit (degrees): the paper's < 3 mm and the Apollo 7°.
DEPTH_TOLERANCE_MM = 3.0
TILT_LIMIT_DEG = 7.0


@dataclass(frozen=True)
class InsertionTrial:
    """Everything one trial needs; picklable, so it can travel to any worker."""

    soil_path: str
    controller: str
    trial: int
    seed: int
    variations: tuple[Variation, ...]
    hold_s: float = 0.5

    def run(self) -> dict[str, Any]:
        """Run this trial."""
        return run_insertion_trial(self)


@dataclass(frozen=True)
class NetworkTrial:
    """One whole deployment of a layout with its own seed and drawn odometry drift."""

    layout_path: str
    trial: int
    seed: int
    variations: tuple[Variation, ...]

    @property
    def controller(self) -> str:
        """Return the layout's controller (rows are grouped by it)."""
        return load_layout(self.layout_path).controller or "template's own"

    def run(self) -> dict[str, Any]:
        """Plan and deploy; return how many stations met their checks and the worst errors."""
        layout = load_layout(self.layout_path)
        values = draw_values(self.variations, self.seed, self.trial)
        layout = replace(
            layout, odometry_drift=layout.odometry_drift * values.get("odometry.drift", 1.0)
        )
        registry = load_registry()
        imu = registry.classes["geophone"].properties
        imu["imu_noise_deg"] = float(imu.get("imu_noise_deg", 0.05)) * values.get(
            "imu.noise_deg", 1.0
        )
        run = deploy_network(
            plan_network(layout, registry), registry, self.seed * 1000 + self.trial
        )
        stations = list(run.stations.values())
        errors = [
            abs(
                distance(s.as_built_xyz[:2], src.position)
                - distance(s.planned_xyz[:2], src.position)
            )
            for s in stations
            if s.as_built_xyz is not None
            for src in layout.sources
        ]
        true_errors = [
            abs(distance(s.true_xyz[:2], src.position) - distance(s.planned_xyz[:2], src.position))
            for s in stations
            if s.true_xyz is not None
            for src in layout.sources
        ]
        tilts = [s.tilt_deg for s in stations if s.tilt_deg is not None]
        return {
            "trial": self.trial,
            "controller": layout.controller or "template's own",
            "end_effector": layout.end_effector,
            **{key: round(value, 6) for key, value in values.items()},
            "stations_ok": sum(s.ok for s in stations),
            "stations": len(stations),
            "tilt_deg": round(max(tilts), 4) if tilts else float("nan"),
            "depth_error_mm": round(
                max((abs(90.0 - 1000 * (s.depth_m or 0.0)) for s in stations), default=0.0), 4
            ),
            "distance_error_m": round(max(errors, default=float("nan")), 5),
            "true_distance_error_m": round(max(true_errors, default=float("nan")), 5),
            "attempts": sum(s.attempts for s in stations),
            "ok": run.ok,
        }


def run_trial(spec: InsertionTrial | NetworkTrial) -> dict[str, Any]:
    """Run any trial (the function the executors map)."""
    return spec.run()


def run_insertion_trial(spec: InsertionTrial) -> dict[str, Any]:
    """Run one trial and return its row: the drawn values and the outcomes."""
    soil = load_soil(spec.soil_path)
    values = draw_values(spec.variations, spec.seed, spec.trial)
    varied = replace(
        soil,
        friction_angle_deg=soil.friction_angle_deg + values.get("soil.friction_angle_deg", 0.0),
        density_kg_m3=soil.density_kg_m3 * values.get("soil.density_kg_m3", 1.0),
    )
    mismatch = Mismatch(values.get("soil.c1", 1.0), values.get("soil.c2", 1.0))
    truth = plant_truth(varied, "default", mismatch)
    settings = InsertionSettings(
        hold_s=spec.hold_s,
        release=True,
        release_impulse_nms=(values.get("release.impulse_nms", 0.0), 0.0),
        seed=spec.seed * 100_003 + spec.trial,
    )
    result = run_insertion(
        spec.controller,
        truth,
        controller_law(soil) if spec.controller in FEED_FORWARD_CONTROLLERS else None,
        settings,
    )
    m = result.metrics
    depth_error = abs(90.0 - m.depth_reached_mm)
    return {
        "trial": spec.trial,
        "controller": spec.controller,
        **{key: round(value, 6) for key, value in values.items()},
        "steady_state_error_mm": round(m.steady_state_error_mm, 4),
        "depth_error_mm": round(depth_error, 4),
        "peak_force_n": round(m.peak_force_n, 4),
        "tilt_deg": round(result.final_tilt_deg, 4),
        "ok": depth_error <= DEPTH_TOLERANCE_MM and result.final_tilt_deg <= TILT_LIMIT_DEG,
    }
