"""``release_and_check_tilt``: let go, back off, let the geophone settle, read its tilt."""

from __future__ import annotations

from dataclasses import dataclass

from .base import Feasibility, Option, Outcome, Situation


class ReleaseAndCheckTilt:
    """Release (docking: cleanly; hand: with a kick), retreat, settle, read the IMU."""

    @dataclass(frozen=True)
    class Parameters:
        """Retreat height (m), settling time (s) and IMU samples averaged."""

        retreat_m: float = 0.05
        settle_s: float = 1.0
        samples: int = 200

        def __post_init__(self) -> None:
            if self.retreat_m <= 0 or self.settle_s < 0 or self.samples < 1:
                raise ValueError("retreat_m and samples must be positive, settle_s ≥ 0")

    MEASURES = ("tilt_deg", "true_tilt_deg")

    def __init__(self, parameters: Parameters) -> None:
        self.parameters = parameters

    def feasible(self, situation: Situation) -> Feasibility:
        """Releasing needs no pose of its own: the retreat is straight up from where it is."""
        return Feasibility((Option(),))

    def execute(self, situation: Situation, option: Option) -> Outcome:
        """Release and measure the tilt after settling."""
        robot, p = situation.robot, self.parameters
        name = robot.release_and_retreat(p.retreat_m, p.settle_s)
        tilt = robot.imu_tilt_deg(name, p.samples)
        truth = robot.scene.geophones[name].tilt_deg()
        return Outcome(
            {"tilt_deg": tilt, "true_tilt_deg": truth},
            f"released with {robot.scene.end_effector}; IMU tilt {tilt:.2f}° (true {truth:.2f}°)",
        )
