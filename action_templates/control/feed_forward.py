"""The feed-forward force of paper eq. 7, from any soil-force model, and its adaptive form.

f_d,3 = −F(x_e,3 − x_d,3) for a desired tip height x_d,3 below the surface x_e,3 and 0
above it, where F is the model's resisting force (N) at that depth; the minus sign because
the robot pushes down (world z up). With the empirical model F = (C1 d + C2) d this is
exactly eq. 7.

**Adaptive feed-forward** (``impedance_aff``, beyond the paper): f_d,3 = −θ̂ F(x_e,3 − x_d,3)
with a scale θ̂ estimated online by recursive least squares with exponential forgetting
from the vertical force the docking interface senses, y = f_sensed ≈ θ F(d) with
d = x_e,3 − x_3 the measured depth:

    k = P φ / (λ + φ P φ),  θ̂ ← clip(θ̂ + k (y − φ θ̂), θ_min, θ_max),  P ← min((P − k φ P)/λ, P_max)

with φ = F(d). It adapts only while the spike advances (ḋ > ``min_speed_m_s``) between
``min_depth_m`` and ``max_depth_m``: then the soil is yielding and the sensed force is its
resistance; at rest the sensed force is whatever the arm pushes with, which would feed the
arm's own force back. Stability: the impedance (K, D unchanged) is a passive, input-to-state
stable system for a bounded external force; the feed-forward stays a bounded input
(|f_d| ≤ θ_max F) and, as the estimate only moves while the soil yields and the forgetting
λ averages it over 1/(1 − λ) samples, it is a slowly varying one; it is never a feedback of
the force at rest. So the loop stays bounded whatever θ̂ does inside its bounds, and θ̂
converges to the ratio of the true to the modelled resistance over the last few
millimetres — the one the end of the insertion needs.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..soil.tabulated import TabulatedForce
from .state import RobotState


@dataclass(frozen=True)
class SoilFeedForward:
    """Eq. 7: the vertical force the robot adds to push through the predicted soil."""

    law: TabulatedForce
    surface_z: float
    controller_name = "impedance_ff"

    def force_z(self, desired_tip_z: float, state: RobotState | None = None) -> float:
        """Return f_d,3 in N (negative: downward) for a desired tip height in m."""
        del state
        return -self.law.force(self.surface_z - desired_tip_z)

    def reset(self) -> None:
        """Nothing to reset: the law is fixed."""


@dataclass
class AdaptiveFeedForward:
    """Eq. 7 scaled by an online estimate θ̂ of the true over the modelled soil force.

    ``forgetting`` λ per 1 kHz sample (0.998: a memory of about 0.5 s, ≈ 19 mm at 38 mm/s),
    ``initial_covariance`` P₀ and ``max_covariance`` in 1/N², bounds of θ̂ dimensionless,
    speeds in m/s, depths in m.
    """

    law: TabulatedForce
    surface_z: float
    forgetting: float = 0.998
    initial_covariance: float = 1.0
    max_covariance: float = 10.0
    scale_bounds: tuple[float, float] = (0.25, 4.0)
    min_speed_m_s: float = 0.005
    min_depth_m: float = 0.003
    max_depth_m: float = 0.087
    scale: float = field(default=1.0, init=False)
    _covariance: float = field(default=1.0, init=False, repr=False)
    controller_name = "impedance_aff"

    def __post_init__(self) -> None:
        if not 0.9 < self.forgetting <= 1.0:
            raise ValueError(f"forgetting must lie in (0.9, 1], got {self.forgetting}")
        low, high = self.scale_bounds
        if not 0 < low <= 1.0 <= high:
            raise ValueError(f"scale bounds must hold 1 and be positive, got {self.scale_bounds}")
        self.reset()

    def reset(self) -> None:
        """Start again from the model (θ̂ = 1)."""
        self.scale = 1.0
        self._covariance = self.initial_covariance

    def update(self, state: RobotState) -> None:
        """Take one sensed force into the estimate (only while the spike advances)."""
        depth = self.surface_z - float(state.position[2])
        sinking = -float(state.twist[2])
        if not (self.min_depth_m < depth < self.max_depth_m and sinking > self.min_speed_m_s):
            return
        phi = self.law.force(depth)
        if phi <= 0.0:
            return
        p, lam = self._covariance, self.forgetting
        gain = p * phi / (lam + phi * p * phi)
        low, high = self.scale_bounds
        self.scale = min(
            high, max(low, self.scale + gain * (state.tool_force_z - phi * self.scale))
        )
        self._covariance = min((p - gain * phi * p) / lam, self.max_covariance)

    def force_z(self, desired_tip_z: float, state: RobotState | None = None) -> float:
        """Return f_d,3 in N for a desired tip height, after taking in ``state``'s force."""
        if state is not None:
            self.update(state)
        return -self.scale * self.law.force(self.surface_z - desired_tip_z)
