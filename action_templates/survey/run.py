"""The self-survey of a deployed network: shots, records, picks, inversion, coupling.

After the deployment the layout's sources fire — and, with ``survey.shot_spacing_m``, more
shots along the line from the first source to the farthest receiver — one a minute. Every
deployed geophone records each shot (:mod:`.waveforms`, from its true position, depth and
tilt); the first arrivals are picked with ObsPy's pickers, and the picks inverted
(:mod:`.refraction`) for the layer and the receivers' positions, with the rover's estimates
as the prior. A station's coupling is estimated from its amplitudes: the median ratio of
its picked first-arrival peaks to those of a noise-free record of the fitted model at the
surveyed distance for a perfectly coupled geophone (the same forward model and response);
below ``POOR_COUPLING`` it is flagged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .refraction import Pick, SurveyFit, TwoLayer, invert
from .sensor import GeophoneSensor
from .waveforms import ShotSettings, coupling, ground_velocity, peak_after, pick, record

#: A station whose amplitudes are below this fraction of the model's is poorly coupled.
POOR_COUPLING = 0.5
#: Time between shots, s.
SHOT_INTERVAL_S = 60.0


@dataclass(frozen=True)
class SurveyPlan:
    """What the survey does: the layer the world truly has, the shot positions (m), the
    thumper and recording settings, and the layer the inversion starts from."""

    truth: TwoLayer
    shots: tuple[tuple[float, float], ...]
    settings: ShotSettings = field(default_factory=ShotSettings)
    start: TwoLayer | None = None  # None: start from the truth scaled by 0.9 and 1.1


@dataclass(frozen=True)
class Receiver:
    """A deployed geophone as the survey sees it: its true position (m), the rover's
    estimate with its covariance (m²), its depth (m) and tilt (°)."""

    name: str
    true_xy: tuple[float, float]
    estimate_xy: tuple[float, float]
    covariance: NDArray[np.float64]
    depth_m: float
    tilt_deg: float
    spike_length_m: float = 0.09


@dataclass
class SurveyResult:
    """Every record (counts, by shot then station), every pick, the fit, and each
    station's estimated coupling and whether it is poorly coupled."""

    plan: SurveyPlan
    records: list[dict[str, NDArray[np.int32]]]
    picks: list[Pick]
    fit: SurveyFit | None
    coupling: dict[str, float]
    true_coupling: dict[str, float]
    missed: int = 0  # records nothing was picked in

    @property
    def poorly_coupled(self) -> list[str]:
        """Return the stations whose estimated coupling is below :data:`POOR_COUPLING`."""
        return sorted(n for n, c in self.coupling.items() if c < POOR_COUPLING)


def shots_along_line(
    sources: list[tuple[float, float]], receivers: list[tuple[float, float]], spacing_m: float
) -> tuple[tuple[float, float], ...]:
    """Return the sources, then (with ``spacing_m`` > 0) points every ``spacing_m`` along
    the line from the first source to the farthest receiver, leaving out those within a
    metre of a source."""
    shots = [tuple(map(float, s)) for s in sources]
    if spacing_m <= 0 or not receivers:
        return tuple(shots)
    origin = np.array(sources[0], dtype=float)
    far = max(receivers, key=lambda r: math.dist(r, sources[0]))
    direction = np.array(far, dtype=float) - origin
    length = float(np.hypot(*direction))
    direction /= max(length, 1e-9)
    for step in np.arange(spacing_m, length + 1e-9, spacing_m):
        point = origin + step * direction
        if all(math.dist(point, s) > 1.0 for s in shots):
            shots.append((float(point[0]), float(point[1])))
    return tuple(shots)


def self_survey(
    plan: SurveyPlan,
    receivers: list[Receiver],
    sensor: GeophoneSensor,
    rng: np.random.Generator,
) -> SurveyResult:
    """Fire every shot, record, pick, invert and estimate the coupling (module doc)."""
    settings = plan.settings
    fs = sensor.sample_rate_hz
    t = np.arange(round((settings.pre_s + settings.record_s) * fs)) / fs - settings.pre_s
    couplings = {r.name: coupling(r.depth_m, r.spike_length_m, r.tilt_deg) for r in receivers}
    records, picks, amplitudes, missed = [], [], [], 0
    for k, shot in enumerate(plan.shots):
        shot_records = {}
        for r in receivers:
            distance = math.dist(r.true_xy, shot)
            velocity = ground_velocity(distance, plan.truth, settings, couplings[r.name], t)
            counts = record(velocity, sensor, settings.noise_m_s, rng)
            shot_records[r.name] = counts
            found = pick(counts, sensor, settings)
            if found is None:
                missed += 1
                continue
            picks.append(Pick(k, r.name, found.time_s, found.sigma_s))
            amplitudes.append((k, r.name, found.amplitude_counts))
        records.append(shot_records)
    prior = {r.name: (r.estimate_xy, np.asarray(r.covariance)) for r in receivers}
    start = plan.start or TwoLayer(
        0.9 * plan.truth.v1_m_s, 1.1 * plan.truth.v2_m_s, plan.truth.thickness_m
    )
    fit = invert(picks, list(plan.shots), prior, start) if picks else None
    estimated = {}
    for r in receivers:
        ratios = []
        for k, name, amplitude in amplitudes:
            if name != r.name or fit is None:
                continue
            x = math.dist(fit.positions[name], plan.shots[k])
            model = ground_velocity(x, fit.layer, settings, 1.0, t)
            counts = record(model, sensor, 0.0, rng).astype(float)
            onset = round((float(fit.layer.first_arrival_s(x)) + settings.pre_s) * fs)
            expected = peak_after(counts, onset, sensor, settings)
            if expected > 0:
                ratios.append(amplitude / expected)
        estimated[r.name] = float(np.median(ratios)) if ratios else 0.0
    return SurveyResult(plan, records, picks, fit, estimated, couplings, missed)
