"""The self-survey of a deployed network: shots, records, picks, inversion, coupling.

After the deployment the layout's sources fire — and, with ``survey.shot_spacing_m``, more
shots along the line from the first source to the farthest receiver — one a minute. Two
halves, kept apart so that the second cannot read the simulator's truth:

- :func:`shoot`, the simulator: every deployed geophone records each shot
  (:mod:`.waveforms`, from the true layer and the receiver's true position, depth and tilt);
- :func:`analyse`, the survey: given only the records, the shot positions, the rover's
  estimate of each receiver's position with its covariance, the sensor's response and the
  thumper's nominal settings (never its noise), it picks the first arrivals with ObsPy's
  pickers and inverts them (:mod:`.refraction`) for the layer and the receivers' positions.
  A station's coupling is estimated from its amplitudes: the median ratio of its picked
  peaks to those of a noise-free record, for a perfectly coupled geophone (the same forward
  model and response), of the branch the pick lies on at the surveyed distance — the
  direct wave's a₀/x, or the head wave's when the whole layer is resolved; below
  ``POOR_COUPLING`` it is flagged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .refraction import DIRECT, HEAD, Pick, SurveyFit, TwoLayer, invert
from .sensor import GeophoneSensor
from .waveforms import (
    ShotSettings,
    coupling,
    direct_amplitude,
    ground_velocity,
    head_amplitude,
    peak_after,
    pick_records,
    record,
    respond,
    wavelet,
)

#: A station whose amplitudes are below this fraction of the model's is poorly coupled.
POOR_COUPLING = 0.5
Vector = NDArray[np.float64]
#: Time between shots, s.
SHOT_INTERVAL_S = 60.0


@dataclass(frozen=True)
class SurveyPlan:
    """What the survey does: the layer the world truly has, the shot positions (m) and
    the thumper and recording settings."""

    truth: TwoLayer
    shots: tuple[tuple[float, float], ...]
    settings: ShotSettings = field(default_factory=ShotSettings)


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
    station's estimated coupling and whether it is poorly coupled; ``record_start_s`` is
    each shot's first sample's time after the shot (s, about −``pre_s``)."""

    plan: SurveyPlan
    records: list[dict[str, NDArray[np.int32]]]
    picks: list[Pick]
    fit: SurveyFit | None
    coupling: dict[str, float]
    true_coupling: dict[str, float]
    missed: int = 0  # records nothing was picked in
    record_start_s: tuple[float, ...] = ()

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
    shots = [(float(s[0]), float(s[1])) for s in sources]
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


def time_axis(settings: ShotSettings, sensor: GeophoneSensor, start_s: float) -> Vector:
    """Return a record's sample times after the shot, s, its first sample at ``start_s``."""
    fs = sensor.sample_rate_hz
    return start_s + np.arange(round((settings.pre_s + settings.record_s) * fs)) / fs


def shoot(
    plan: SurveyPlan, receivers: list[Receiver], sensor: GeophoneSensor, rng: np.random.Generator
) -> tuple[list[dict[str, NDArray[np.int32]]], tuple[float, ...]]:
    """Return every shot's records (counts, by station) from the true layer and positions,
    and each shot's first sample's time after it (s). The recorder's sample clock runs
    free of the thumper: a shot falls anywhere within a sample, its first sample
    ``pre_s`` to ``pre_s`` − Δ before it (the shot's time-stamp says where)."""
    settings = plan.settings
    velocities, starts = [], []
    for shot in plan.shots:
        start_s = -settings.pre_s + rng.uniform(0.0, 1.0 / sensor.sample_rate_hz)
        t = time_axis(settings, sensor, start_s)
        clean = np.array(
            [
                ground_velocity(
                    math.dist(r.true_xy, shot),
                    plan.truth,
                    settings,
                    coupling(r.depth_m, r.spike_length_m, r.tilt_deg),
                    t,
                )
                for r in receivers
            ]
        )
        velocities.append(clean + rng.normal(0.0, settings.noise_m_s, clean.shape))
        starts.append(float(start_s))
    counts = record(np.array(velocities), sensor)  # every shot's records at once
    records = [
        {r.name: trace for r, trace in zip(receivers, shot_counts, strict=True)}
        for shot_counts in counts
    ]
    return records, tuple(starts)


@dataclass
class Analysis:
    """What the survey makes of its records: the picks, how many records had none, the
    fit, and each station's estimated coupling."""

    picks: list[Pick]
    missed: int
    fit: SurveyFit | None
    coupling: dict[str, float]


def analyse(
    records: list[dict[str, NDArray[np.int32]]],
    record_start_s: tuple[float, ...],
    shots: tuple[tuple[float, float], ...],
    prior: dict[str, tuple[tuple[float, float], NDArray[np.float64]]],
    sensor: GeophoneSensor,
    settings: ShotSettings,
) -> Analysis:
    """Pick, invert and estimate the coupling from the records alone (module doc).

    ``record_start_s`` gives each shot's first sample's time after it (s), ``prior`` maps
    each receiver to the rover's estimate of its position (m) and its covariance (m²);
    ``settings`` gives the record's timing and the thumper's nominal
    wavelet and amplitude."""
    picks, peaks, missed = [], [], 0
    keys = [(k, name) for k, shot_records in enumerate(records) for name in shot_records]
    traces: NDArray[np.int32] = np.array(
        [records[k][name] for k, name in keys] if keys else np.zeros((0, 1)), dtype=np.int32
    )
    for (k, name), found in zip(keys, pick_records(traces, sensor, settings), strict=True):
        if found is None:
            missed += 1
            continue
        late = record_start_s[k] + settings.pre_s  # the picker counts from −pre_s
        picks.append(Pick(k, name, found.time_s + late, found.sigma_s))
        peaks.append(found.amplitude_counts)
    fit = invert(picks, list(shots), prior) if picks else None
    couplings = _couplings(picks, peaks, fit, shots, record_start_s, sensor, settings)
    return Analysis(picks, missed, fit, couplings)


def _couplings(
    picks: list[Pick],
    peaks: list[float],
    fit: SurveyFit | None,
    shots: tuple[tuple[float, float], ...],
    record_start_s: tuple[float, ...],
    sensor: GeophoneSensor,
    settings: ShotSettings,
) -> dict[str, float]:
    """Return each station's coupling: the median of its picks' peaks over the model's
    for a perfectly coupled geophone (module doc); 0 for a station with none."""
    names = sorted({p.receiver for p in picks} | set(fit.positions if fit else ()))
    if fit is None:
        return dict.fromkeys(names, 0.0)
    fs = sensor.sample_rate_hz
    layer = fit.layer
    ratios: dict[str, list[float]] = {n: [] for n in names}
    models, onsets, used = [], [], []  # the noise-free records, filtered together below
    for p, peak, branch in zip(picks, peaks, fit.branches, strict=True):
        x = math.dist(fit.positions[p.receiver], shots[p.shot])
        if branch == DIRECT and fit.v1.value is not None:  # resolved
            arrival_s, amplitude = x / fit.v1.value, direct_amplitude(x, settings)
        elif branch == HEAD and layer is not None:
            arrival_s = float(layer.head_s(x))
            amplitude = head_amplitude(x, layer, settings)
        else:
            continue
        if not math.isfinite(arrival_s) or amplitude <= 0:
            continue
        start_s = record_start_s[p.shot]
        t = time_axis(settings, sensor, start_s)
        models.append(amplitude * wavelet(t - arrival_s, settings.wavelet_hz))
        onsets.append(round((arrival_s - start_s) * fs))
        used.append((p.receiver, peak))
    for counts, onset, (receiver, peak) in zip(
        respond(np.array(models), sensor) if models else [], onsets, used, strict=True
    ):
        expected = peak_after(counts, onset, sensor, settings)
        if expected > 0:
            ratios[receiver].append(peak / expected)
    return {n: float(np.median(r)) if r else 0.0 for n, r in ratios.items()}


def self_survey(
    plan: SurveyPlan,
    receivers: list[Receiver],
    sensor: GeophoneSensor,
    rng: np.random.Generator,
) -> SurveyResult:
    """Fire every shot and record (:func:`shoot`), then pick, invert and estimate the
    coupling from the records alone (:func:`analyse`)."""
    records, starts = shoot(plan, receivers, sensor, rng)
    prior = {r.name: (r.estimate_xy, np.asarray(r.covariance)) for r in receivers}
    analysis = analyse(records, starts, plan.shots, prior, sensor, plan.settings)
    couplings = {r.name: coupling(r.depth_m, r.spike_length_m, r.tilt_deg) for r in receivers}
    estimated = {r.name: analysis.coupling.get(r.name, 0.0) for r in receivers}
    return SurveyResult(
        plan, records, analysis.picks, analysis.fit, estimated, couplings, analysis.missed, starts
    )
