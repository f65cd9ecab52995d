"""Seismic refraction over a layered regolith: first-arrival times, and their inversion.

**Model.** A layer of thickness h (m) and P velocity v₁ (m/s) over a half-space at v₂ > v₁,
source and receiver on the surface x apart (m). The direct wave arrives at x / v₁; the
head wave, refracted along the top of the half-space, at x / v₂ + tᵢ with the intercept
tᵢ = 2 h √(1/v₁² − 1/v₂²), from the critical distance 2 h tan θc (sin θc = v₁/v₂) on; the
first arrival is the earlier. They cross at x_c = 2 h √((v₂ + v₁)/(v₂ − v₁)) (≈ 24 m for the
Apollo 14 values). Standard refraction seismology (e.g. Telford, Geldart and Sheriff,
Applied Geophysics, ch. 4); the default for the Moon is the Apollo 14 Active Seismic
Experiment's result (Watkins and Kovach, Science 175, 1244, 1972): 8.5 m of regolith at
104 m/s over 299 m/s.

**Inversion.** From first-arrival picks t_kr of shots k (known positions and origin times)
at receivers r, a weighted least-squares fit (SciPy) of the layer (v₁, v₂, h) and every
receiver's horizontal position, with the rover's estimate of each position as a prior of
its covariance — a line of shots cannot see across itself, and the prior holds what the
picks leave free. Uncertainties from the Jacobian at the solution: C = (JᵀWJ)⁻¹; each
receiver's distance to each source with its σ. The layer is bounded to physical values; one
the picks do not see (no head wave within the line) keeps a large σ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class TwoLayer:
    """A layer of ``thickness_m`` at ``v1_m_s`` over a half-space at ``v2_m_s``."""

    v1_m_s: float = 104.0
    v2_m_s: float = 299.0
    thickness_m: float = 8.5

    def __post_init__(self) -> None:
        if not 0 < self.v1_m_s < self.v2_m_s or self.thickness_m <= 0:
            raise ValueError("the layer needs 0 < v1 < v2 and a positive thickness")

    @property
    def intercept_s(self) -> float:
        """Return the head wave's intercept time tᵢ, s."""
        return 2 * self.thickness_m * math.sqrt(1 / self.v1_m_s**2 - 1 / self.v2_m_s**2)

    @property
    def critical_m(self) -> float:
        """Return the distance from which the head wave exists, m."""
        theta = math.asin(self.v1_m_s / self.v2_m_s)
        return 2 * self.thickness_m * math.tan(theta)

    @property
    def crossover_m(self) -> float:
        """Return the distance beyond which the head wave arrives first, m."""
        v1, v2 = self.v1_m_s, self.v2_m_s
        return 2 * self.thickness_m * math.sqrt((v2 + v1) / (v2 - v1))

    def direct_s(self, x_m: Vector | float) -> Vector:
        """Return the direct wave's travel time at distances ``x_m``, s."""
        return np.asarray(x_m, dtype=float) / self.v1_m_s

    def head_s(self, x_m: Vector | float) -> Vector:
        """Return the head wave's travel time (NaN short of the critical distance), s."""
        x = np.asarray(x_m, dtype=float)
        return np.where(x >= self.critical_m, x / self.v2_m_s + self.intercept_s, np.nan)

    def first_arrival_s(self, x_m: Vector | float) -> Vector:
        """Return the first arrival's travel time at distances ``x_m``, s."""
        return np.fmin(self.direct_s(x_m), self.head_s(x_m))


@dataclass(frozen=True)
class Pick:
    """A first arrival: shot (index), receiver (name), travel time (s) and its 1 σ (s)."""

    shot: int
    receiver: str
    time_s: float
    sigma_s: float


@dataclass(frozen=True)
class SurveyFit:
    """The inverted layer and receiver positions with their covariance.

    ``positions`` maps each receiver to (x, y) in m, ``position_covariance`` to its 2 × 2
    covariance (m²), ``layer`` is the fitted model with ``layer_sigma`` (v₁, v₂, h σ), and
    ``rms_s`` the picks' residual RMS.
    """

    layer: TwoLayer
    layer_sigma: tuple[float, float, float]
    positions: dict[str, tuple[float, float]]
    position_covariance: dict[str, NDArray[np.float64]]
    rms_s: float
    picks: int

    def offset(self, receiver: str, source: tuple[float, float]) -> tuple[float, float]:
        """Return the receiver's distance from ``source`` and its 1 σ, m."""
        p = np.array(self.positions[receiver])
        g = p - np.array(source)
        d = float(np.hypot(*g))
        g = g / max(d, 1e-9)
        return d, float(math.sqrt(max(g @ self.position_covariance[receiver] @ g, 0.0)))


def invert(
    picks: list[Pick],
    shots: list[tuple[float, float]],
    prior: dict[str, tuple[tuple[float, float], NDArray[np.float64]]],
    start: TwoLayer,
) -> SurveyFit:
    """Fit the layer and the receivers' positions to the picks (module doc).

    ``shots`` are the shot positions (m), ``prior`` each receiver's estimated position and
    its covariance (m²), ``start`` the layer to begin from.
    """
    names = sorted(prior)
    index = {name: i for i, name in enumerate(names)}
    priors = [np.array(prior[n][0], dtype=float) for n in names]
    roots = [np.linalg.cholesky(np.linalg.inv(prior[n][1] + 1e-12 * np.eye(2))) for n in names]
    shot_xy = np.array(shots, dtype=float)
    which = np.array([index[p.receiver] for p in picks])
    shot_of = np.array([p.shot for p in picks])
    times = np.array([p.time_s for p in picks])
    sigmas = np.array([p.sigma_s for p in picks])

    def unpack(theta: Vector) -> tuple[TwoLayer | None, Vector]:
        v1, dv, h = np.exp(theta[:3])
        positions = theta[3:].reshape(-1, 2)
        return TwoLayer(v1, v1 + dv, h), positions

    def residuals(theta: Vector) -> Vector:
        layer, positions = unpack(theta)
        x = np.hypot(*(positions[which] - shot_xy[shot_of]).T)
        predicted = layer.first_arrival_s(x)
        pick_part = (predicted - times) / sigmas
        prior_part = [r.T @ (positions[i] - priors[i]) for i, r in enumerate(roots)]
        return np.concatenate([pick_part, np.ravel(prior_part)])

    dv0 = start.v2_m_s - start.v1_m_s
    theta0 = np.concatenate([np.log([start.v1_m_s, dv0, start.thickness_m]), np.ravel(priors)])
    # Bounds keep a layer the picks do not constrain (no head wave seen) finite: v₁ and
    # v₂ − v₁ within 1–10 000 m/s, h within 1 cm–1 km.
    low = np.concatenate([np.log([1.0, 1.0, 0.01]), np.full(theta0.size - 3, -np.inf)])
    high = np.concatenate([np.log([1e4, 1e4, 1e3]), np.full(theta0.size - 3, np.inf)])
    solution = least_squares(
        residuals, np.clip(theta0, low + 1e-9, high - 1e-9), bounds=(low, high), x_scale="jac"
    )
    layer, positions = unpack(solution.x)
    jac = solution.jac
    covariance = np.linalg.pinv(jac.T @ jac)
    # The layer's σ through the log parameters: dv = d(log v) · v.
    v1, dv, h = np.exp(solution.x[:3])
    sigma_log = np.sqrt(np.clip(np.diag(covariance)[:3], 0.0, None))
    sigma_v2 = math.sqrt(
        max(
            covariance[0, 0] * v1**2 + covariance[1, 1] * dv**2 + 2 * covariance[0, 1] * v1 * dv,
            0.0,
        )
    )
    pick_residuals = solution.fun[: len(picks)] * sigmas
    return SurveyFit(
        layer=layer,
        layer_sigma=(float(sigma_log[0] * v1), sigma_v2, float(sigma_log[2] * h)),
        positions={n: (float(positions[i][0]), float(positions[i][1])) for n, i in index.items()},
        position_covariance={
            n: covariance[3 + 2 * i : 5 + 2 * i, 3 + 2 * i : 5 + 2 * i] for n, i in index.items()
        },
        rms_s=float(np.sqrt(np.mean(pick_residuals**2))) if len(picks) else float("nan"),
        picks=len(picks),
    )
