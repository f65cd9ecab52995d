"""Synthetic seismograms of the self-survey's shots, their first-arrival picks, and miniSEED.

**Synthesis** (this project's model; every figure an assumption unless said). Each shot is
a thumper blow at a known position and time. At a receiver x m away the ground velocity is
the sum of two arrivals of the layered model (:mod:`.refraction`), the direct wave at x / v₁
with amplitude a₀ / x and the head wave (from its critical distance on) with
``head_ratio`` · a₀ / x, each a causal wavelet w(τ) = sin(2π f τ) e^(−2 f τ) (f the
thumper's dominant frequency) starting at its arrival, times the geophone's coupling, plus
white noise of ``noise_m_s`` RMS. Coupling: c = (d / L)² cos θ, the spike's depth d over
its length L and the tilt θ (a spike half in couples a quarter as well; an assumption).
The ground velocity goes through the geophone and digitiser response of StationXML
(:class:`~.sensor.GeophoneSensor`, in the frequency domain) to
integer counts, as a real recorder writes them.

**Picking** uses ObsPy's pickers: a recursive STA/LTA trigger (20 ms over 150 ms, on at 5)
finds the arrival after the shot, and the AIC picker (Maeda 1985,
``obspy.signal.trigger.aic_simple``) on the 30 ms before to 10 ms after the trigger puts the
onset on a sample. Its 1 σ is one sample, grown with the noise over the arrival's
amplitude: the largest |counts| within one period of the thumper after the onset.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .refraction import TwoLayer
from .sensor import GeophoneSensor

Vector = NDArray[np.float64]
#: The STA/LTA trigger: short and long windows (s) and the ratio that triggers a pick.
STA_S, LTA_S, TRIGGER_ON = 0.02, 0.15, 5.0


@dataclass(frozen=True)
class ShotSettings:
    """The thumper and the ground: dominant frequency (Hz), direct-wave velocity amplitude
    at 1 m (m/s), head-wave amplitude over the direct's, noise (m/s RMS), record length
    and the time recorded before the shot (s)."""

    wavelet_hz: float = 25.0
    amplitude_m_s: float = 1.0e-3
    head_ratio: float = 0.5
    noise_m_s: float = 2.0e-7
    record_s: float = 1.0
    pre_s: float = 0.3

    def __post_init__(self) -> None:
        if min(self.wavelet_hz, self.amplitude_m_s, self.record_s, self.pre_s) <= 0:
            raise ValueError("wavelet, amplitude, record and pre-shot times must be positive")
        if self.noise_m_s < 0 or self.head_ratio < 0:
            raise ValueError("noise and head_ratio must not be negative")


def coupling(depth_m: float, spike_length_m: float, tilt_deg: float) -> float:
    """Return how well a geophone couples to the ground, 0–1 (module doc)."""
    embedded = min(max(depth_m / spike_length_m, 0.0), 1.0)
    return embedded**2 * max(math.cos(math.radians(tilt_deg)), 0.0)


def wavelet(tau_s: Vector, frequency_hz: float) -> Vector:
    """Return the causal wavelet sin(2π f τ) e^(−2 f τ), zero before τ = 0."""
    tau = np.asarray(tau_s, dtype=float)
    shape = np.sin(2 * np.pi * frequency_hz * tau) * np.exp(-2.0 * frequency_hz * tau)
    return np.where(tau >= 0.0, shape, 0.0)


def ground_velocity(
    distance_m: float, layer: TwoLayer, settings: ShotSettings, couple: float, t_s: Vector
) -> Vector:
    """Return the noise-free ground velocity at a receiver, m/s, at times after the shot."""
    x = max(distance_m, 0.5)
    direct = settings.amplitude_m_s / x * wavelet(t_s - layer.direct_s(x), settings.wavelet_hz)
    velocity = direct
    head = float(layer.head_s(x))
    if math.isfinite(head):
        amplitude = settings.head_ratio * settings.amplitude_m_s / x
        velocity = velocity + amplitude * wavelet(t_s - head, settings.wavelet_hz)
    return couple * velocity


def record(
    velocity_m_s: Vector, sensor: GeophoneSensor, noise_m_s: float, rng: np.random.Generator
) -> NDArray[np.int32]:
    """Return the counts a recorder writes for a ground velocity with noise added."""
    noisy = velocity_m_s + rng.normal(0.0, noise_m_s, velocity_m_s.size)
    spectrum = np.fft.rfft(noisy)
    frequency = np.fft.rfftfreq(noisy.size, 1.0 / sensor.sample_rate_hz)
    counts = np.fft.irfft(spectrum * sensor.counts_per_m_s(frequency), noisy.size)
    return np.round(counts).astype(np.int32)


@dataclass(frozen=True)
class FirstArrival:
    """A pick: the onset after the shot (s), its 1 σ (s), the arrival's peak (counts) and
    the signal-to-noise ratio."""

    time_s: float
    sigma_s: float
    amplitude_counts: float
    snr: float


def peak_after(data: Vector, onset: int, sensor: GeophoneSensor, settings: ShotSettings) -> float:
    """Return the largest |counts| within one period of the thumper after sample ``onset``."""
    period = max(1, int(sensor.sample_rate_hz / settings.wavelet_hz))
    return float(np.abs(data[onset : onset + period]).max())


def pick(
    counts: NDArray[np.int32], sensor: GeophoneSensor, settings: ShotSettings
) -> FirstArrival | None:
    """Pick the first arrival in a record that starts ``pre_s`` before the shot (ObsPy's
    STA/LTA and AIC pickers); None when nothing triggers."""
    from obspy.signal.trigger import aic_simple, recursive_sta_lta, trigger_onset

    fs = sensor.sample_rate_hz
    data = counts.astype(float) - float(np.mean(counts[: int(settings.pre_s * fs)]))
    shot = int(settings.pre_s * fs)
    ratio = recursive_sta_lta(data, max(3, int(STA_S * fs)), max(10, int(LTA_S * fs)))
    ratio[:shot] = 0.0  # nothing arrives before the shot; the LTA is still filling there
    onsets = trigger_onset(ratio, TRIGGER_ON, 1.0)
    if len(onsets) == 0:
        return None
    trigger = int(onsets[0][0])
    start = max(0, trigger - int(0.03 * fs))
    stop = min(data.size, trigger + int(0.01 * fs))
    aic = aic_simple(data[start:stop])
    edge = 5  # the AIC of a handful of samples is no estimate
    onset = start + edge + int(np.argmin(aic[edge:-edge]))
    peak = peak_after(data, onset, sensor, settings)
    noise = float(np.std(data[:shot]))
    snr = peak / max(noise, 1e-30)
    sigma = (1.0 + 10.0 / max(snr, 1e-9)) / fs
    return FirstArrival(onset / fs - settings.pre_s, sigma, peak, snr)
