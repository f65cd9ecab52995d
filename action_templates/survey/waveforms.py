"""Synthetic seismograms of the self-survey's shots, and their first-arrival picks.

**Synthesis** (this project's model; every figure an assumption unless said). Each shot is
a thumper blow at a known position and time. At a receiver x m away the ground velocity is
the sum of two arrivals of the layered model (:mod:`.refraction`), each a causal wavelet
w(τ) = sin(2π f τ) e^(−2 f τ) (f the thumper's dominant frequency) starting at its arrival
time, times the geophone's coupling, plus white noise of ``noise_m_s`` RMS:

- the direct wave at x / v₁, of amplitude a₀ r₀ / x (a₀ at r₀ = 1 m);
- the head wave at x / v₂ + tᵢ, from its critical distance x_crit on, of amplitude
  a₀ r₀ Γ / (k₁ x^½ L^(3/2)): it decays as x^(−1/2) L^(−3/2), L = x − x_crit the distance
  travelled along the refractor, and as 1/k₁ = v₁ / (2π f) (a head wave is a first-order
  term of the ray series, one power of frequency below the direct wave) — Červený and
  Ravindra, *Theory of Seismic Head Waves* (University of Toronto Press, 1971), ch. 3. The
  coefficient Γ = 2n / (1 − n²), n = v₁/v₂, is the acoustic (fluid–fluid) one for equal
  densities, an assumption: the elastic coefficient depends on the densities and S
  velocities, which the two-layer model does not carry. Ray theory is singular at x_crit
  (where the head wave merges with the wide-angle reflection, not modelled); L is held at
  least one wavelength v₁ / f there (an assumption). At the Apollo 14 values the head wave
  at 30 m is about a fortieth of the direct wave's 1/x, and under the default noise its
  peak is under 7 times the noise RMS from the crossover (24 m) on, so that it is all but
  never picked (``docs/survey.md``) — Gangi and Yen (Moon and the Planets 20, 1979) could
  not measure Apollo 14 and 16 thumper arrivals beyond about 32 m.

Coupling: c = (d / L)² cos θ, the spike's depth d over its length L and the tilt θ (a
spike half in couples a quarter as well; an assumption). The ground velocity goes through
the geophone and digitiser response of StationXML (:class:`~.sensor.GeophoneSensor`, as a
causal digital filter, :func:`respond`) to integer counts, as a real recorder writes them.

**Picking** uses ObsPy's recursive STA/LTA trigger (20 ms over 150 ms, on at
:data:`TRIGGER_ON`; :func:`sta_lta` and :func:`trigger_spans`, ObsPy's arithmetic over all
records at once, without importing ``obspy.signal`` and the SciPy and Matplotlib modules it
loads) to find arrivals after the shot, and the AIC picker (Maeda 1985;
:func:`akaike`, ObsPy's ``aic_simple`` with a variance floor) on the 30 ms before to 10 ms
after a point of the trigger's span to split the record where its variance changes (a
window that ends soon after, so that a strong later arrival — the direct wave behind a weak
head wave — stays out). The point steps 10 ms at a time through each span until an onset
qualifies: its split lies inside the window (one the AIC still puts at the window's edge
has the onset outside it, and would be early by up to the window's tail), and the arrival
rises within a quarter period to :data:`MIN_SNR` times the background σₙ. σₙ is the larger
of the pre-shot record's RMS and the record's over the period before the split (a weak
earlier arrival, a head wave's coda ahead of the direct wave, is background to the later
one), each with the digitiser's rounding (1/√12 count) added in quadrature.
Two corrections follow from how that split works:

- *the half sample*: the split sample k is the last of the quiet part, so the onset lies
  in (t_k, t_k + Δ], Δ the sample interval; the pick is t_k + Δ/2, with the quantisation
  σ Δ/√12 (a uniform error over one sample). Uncorrected, the picks are Δ/2 = 1 ms early at
  high signal-to-noise (the bias, −1.0 ms measured at 3 m, the issue's "about 0.7 ms
  early" an average over offsets);
- *the emergence*: an arrival rising from its onset as s(τ) = ṡ τ is hidden in noise of
  RMS σₙ at first, and the split falls late. Moving the split m samples into the arrival
  changes the AIC, k log σ₁² + (N − k) log σ₂², by Σⱼ sⱼ²/σₙ² − m (ln(V₂/σₙ²) − 1) to
  first order (V₂ the variance after the split, here the arrival's over one thumper
  period, the AIC's own window being cut short), least where s = σₙ √(ln(V₂/σₙ²) − 1):
  the split lies τₑ = (σₙ/ṡ) √(ln(V₂/σₙ²) − 1) after the onset, and the pick is moved that
  much earlier, ṡ being the steepest rise between consecutive samples in the first
  quarter period after the split; τₑ is carried into σ as well, the expansion being
  first-order (the corrected picks' mean error, measured, is in ``docs/survey.md``).

The pick's σ is √(Δ²/12 + τₑ²) (onset sharpness over signal-to-noise, from the record
alone); its amplitude the largest |counts| within one period of the thumper after the onset.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .refraction import TwoLayer
from .sensor import GeophoneSensor

Vector = NDArray[np.float64]
#: The STA/LTA trigger: short and long windows (s) and the ratio that triggers a pick. A
#: recursive STA/LTA of a short arrival tops out near LTA/STA = 7.5, so the trigger is set
#: at half of it; what a noise burst triggers fails :data:`MIN_SNR`.
STA_S, LTA_S, TRIGGER_ON = 0.02, 0.15, 3.5
#: A pick is kept only where the onset's first quarter period rises to this many times the
#: background RMS (a choice: the emergence correction is first order in σₙ/ṡ, and it is on
#: the weakest onsets that it fails).
MIN_SNR = 10.0
#: The variance of the digitiser's rounding to whole counts, count² (uniform over a count).
ROUNDING_VARIANCE = 1.0 / 12.0


@dataclass(frozen=True)
class ShotSettings:
    """The thumper and the ground: dominant frequency (Hz), direct-wave velocity amplitude
    at 1 m (m/s), noise (m/s RMS), record length and the time recorded before the shot
    (s)."""

    wavelet_hz: float = 25.0
    amplitude_m_s: float = 1.0e-3
    noise_m_s: float = 2.0e-7
    record_s: float = 1.0
    pre_s: float = 0.3

    def __post_init__(self) -> None:
        if min(self.wavelet_hz, self.amplitude_m_s, self.record_s, self.pre_s) <= 0:
            raise ValueError("wavelet, amplitude, record and pre-shot times must be positive")
        if self.noise_m_s < 0:
            raise ValueError("the noise must not be negative")


def coupling(depth_m: float, spike_length_m: float, tilt_deg: float) -> float:
    """Return how well a geophone couples to the ground, 0–1 (module doc)."""
    embedded = min(max(depth_m / spike_length_m, 0.0), 1.0)
    return embedded**2 * max(math.cos(math.radians(tilt_deg)), 0.0)


def wavelet(tau_s: Vector, frequency_hz: float) -> Vector:
    """Return the causal wavelet sin(2π f τ) e^(−2 f τ), zero before τ = 0."""
    tau = np.asarray(tau_s, dtype=float)
    shape = np.sin(2 * np.pi * frequency_hz * tau) * np.exp(-2.0 * frequency_hz * tau)
    return np.where(tau >= 0.0, shape, 0.0)


def direct_amplitude(distance_m: float, settings: ShotSettings) -> float:
    """Return the direct wave's velocity amplitude a₀ r₀ / x, m/s (module doc)."""
    return settings.amplitude_m_s / max(distance_m, 0.5)


def head_amplitude(distance_m: float, layer: TwoLayer, settings: ShotSettings) -> float:
    """Return the head wave's velocity amplitude a₀ r₀ Γ / (k₁ x^½ L^(3/2)), m/s, 0 short of
    its critical distance (module doc: Červený and Ravindra 1971)."""
    x = distance_m
    if x < layer.critical_m:
        return 0.0
    n = layer.v1_m_s / layer.v2_m_s
    wavelength = layer.v1_m_s / settings.wavelet_hz
    along = max(x - layer.critical_m, wavelength)
    gamma = 2.0 * n / (1.0 - n * n)
    k1 = 2.0 * math.pi / wavelength
    return settings.amplitude_m_s * gamma / (k1 * math.sqrt(x) * along**1.5)


def ground_velocity(
    distance_m: float, layer: TwoLayer, settings: ShotSettings, couple: float, t_s: Vector
) -> Vector:
    """Return the noise-free ground velocity at a receiver, m/s, at times after the shot."""
    x = max(distance_m, 0.5)
    f = settings.wavelet_hz
    velocity = direct_amplitude(x, settings) * wavelet(t_s - layer.direct_s(x), f)
    head = float(layer.head_s(x))
    if math.isfinite(head):
        velocity = velocity + head_amplitude(x, layer, settings) * wavelet(t_s - head, f)
    return couple * velocity


def response_section(sensor: GeophoneSensor) -> tuple[Vector, Vector]:
    """Return the digital filter of the sensor and digitiser, its numerator b and
    denominator a (a₀ = 1), one second-order section: the response's two zeros at 0 and two
    poles mapped by the bilinear transform, as SciPy's ``bilinear_zpk`` and ``zpk2sos`` map
    them (the same arithmetic, so the same coefficients to the bit; tested)."""
    gain = sensor.sensitivity_v_m_s * sensor.digitizer_counts_per_v * sensor.normalization_factor()
    fs2 = 2.0 * float(sensor.sample_rate_hz)
    poles = np.array(sensor.poles, dtype=complex)
    k = gain * float(np.real(np.prod(fs2 - np.zeros(2)) / np.prod(fs2 - poles)))
    pole = ((fs2 + poles) / (fs2 - poles))[0]
    a = np.array([1.0, -2.0 * pole.real, pole.real * pole.real + pole.imag * pole.imag])
    return np.array([k, -2.0 * k, k]), a


def respond(velocity_m_s: Vector, sensor: GeophoneSensor) -> Vector:
    """Return the counts (not rounded) the sensor and digitiser make of a ground velocity
    (the last axis time: one record, or many at once).

    The response's poles and zeros (:class:`~.sensor.GeophoneSensor`) are mapped to a
    digital filter by the bilinear transform (:func:`response_section`) and run forward in
    time, so that nothing precedes an arrival (a product of spectra would be circular, and
    the response's step at t = 0 would ring ahead of every onset); the transform's frequency
    warping, tan(πf/fₛ)/(πf/fₛ) − 1, is 0.8 % at 25 Hz and 500 samples/s. The filter runs
    in SciPy's ``sosfilt`` form (transposed direct form II, its operations in its order: the
    same counts to the bit; tested), over all records a sample at a time."""
    (b0, b1, b2), (_, a1, a2) = response_section(sensor)
    x = np.asarray(velocity_m_s, dtype=float)
    if x.size == 0:  # no records, or records of no samples
        return np.zeros_like(x)
    columns = np.ascontiguousarray(x.reshape(-1, x.shape[-1]).T)  # one row a sample
    out = np.empty_like(columns)
    z0 = np.zeros(columns.shape[1])
    z1 = np.zeros(columns.shape[1])
    for n, now in enumerate(columns):
        y = b0 * now + z0
        z0 = b1 * now - a1 * y + z1
        z1 = b2 * now - a2 * y
        out[n] = y
    return out.T.reshape(x.shape)


def record(velocity_m_s: Vector, sensor: GeophoneSensor) -> NDArray[np.int32]:
    """Return the counts a recorder writes for a ground velocity, its noise in it (the last
    axis time: one record, or many at once)."""
    return np.round(respond(velocity_m_s, sensor)).astype(np.int32)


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
    """Pick the first arrival in a record that starts ``pre_s`` before the shot
    (:func:`pick_records` of that one record)."""
    return pick_records(np.asarray(counts)[np.newaxis], sensor, settings)[0]


def pick_records(
    counts: NDArray[np.int32], sensor: GeophoneSensor, settings: ShotSettings
) -> list[FirstArrival | None]:
    """Pick the first arrival in each record (a row of ``counts``, each starting ``pre_s``
    before its shot) by ObsPy's STA/LTA and AIC pickers (module doc): the first onset that
    qualifies, stepping 10 ms at a time through each trigger's span; None for a record
    where none does."""
    fs = sensor.sample_rate_hz
    shot = int(settings.pre_s * fs)
    data = counts.astype(float) - np.mean(counts[:, :shot], axis=1, keepdims=True)
    ratios = sta_lta(data, max(3, int(STA_S * fs)), max(10, int(LTA_S * fs)))
    ratios[:, :shot] = 0.0  # nothing arrives before the shot; the LTA is still filling there
    step = max(1, int(0.01 * fs))
    found: list[FirstArrival | None] = []
    for trace, ratio in zip(data, ratios, strict=True):
        noise = math.sqrt(float(np.var(trace[:shot])) + ROUNDING_VARIANCE)
        found.append(_first_onset(trace, ratio, noise, step, sensor, settings))
    return found


def _first_onset(
    data: Vector,
    ratio: Vector,
    noise: float,
    step: int,
    sensor: GeophoneSensor,
    settings: ShotSettings,
) -> FirstArrival | None:
    """Return the first onset (:func:`_onset`) that qualifies, stepping ``step`` samples at
    a time through each span of the STA/LTA ``ratio``'s triggers; None when none does."""
    for on, off in trigger_spans(ratio, TRIGGER_ON, 1.0):
        for trigger in range(on, off + 1, step):  # on through the trigger's span
            found = _onset(data, trigger, noise, sensor, settings)
            if found is not None:
                return found
    return None


def sta_lta(data: Vector, nsta: int, nlta: int) -> Vector:
    """Return the recursive STA/LTA of each row of ``data`` over ``nsta`` and ``nlta``
    samples, zero over the first ``nlta`` (Withers et al. 1998): ObsPy's
    ``recursive_sta_lta``, in its C code's operations and order (the same ratios to the bit;
    tested), over all rows a sample at a time."""
    csta, clta = 1.0 / nsta, 1.0 / nlta
    columns = np.ascontiguousarray(data.T)  # one row a sample
    ratio = np.empty_like(columns)
    sta = np.zeros(columns.shape[1])
    lta = np.zeros(columns.shape[1])
    with np.errstate(invalid="ignore", divide="ignore"):  # 0/0 while the LTA is empty
        for i in range(1, columns.shape[0]):
            square = columns[i] * columns[i]
            sta = csta * square + (1 - csta) * sta
            lta = clta * square + (1 - clta) * lta
            ratio[i] = sta / lta
    if nlta < columns.shape[0]:
        ratio[:nlta] = 0.0
    return ratio.T


def trigger_spans(ratio: Vector, on: float, off: float) -> list[tuple[int, int]]:
    """Return the trigger's spans over a characteristic function ``ratio``, as ObsPy's
    ``trigger_onset`` finds them (tested): each run of samples at or above ``off`` that
    reaches ``on`` gives (its first sample at or above ``on``, its last sample)."""
    above = np.flatnonzero(ratio >= off)
    if not np.any(ratio >= on):
        return []
    breaks = np.flatnonzero(np.diff(above) > 1)
    firsts = np.concatenate(([0], breaks + 1))
    lasts = np.concatenate((breaks, [above.size - 1]))
    spans = []
    for first, last in zip(above[firsts], above[lasts], strict=True):
        triggered = np.flatnonzero(ratio[first : last + 1] >= on)
        if triggered.size:
            spans.append((int(first + triggered[0]), int(last)))
    return spans


def akaike(segment: Vector) -> Vector:
    """Return the AIC picker's criterion k log σ²(x₁…x_k) + (N − k − 1) log σ²(x_(k+1)…x_N)
    at every split k (Maeda 1985; ObsPy's ``aic_simple``), each variance floored at the
    digitiser's rounding (:data:`ROUNDING_VARIANCE`): a record quieter than one count is
    all zeros, whose log-variance would be −∞ and put the split anywhere in it."""
    n = segment.size
    k = np.arange(1, n + 1, dtype=float)
    mean = np.cumsum(segment) / k
    before = np.cumsum(segment * segment) / k - mean * mean
    back = segment[::-1]
    mean_back = np.cumsum(back) / k
    after = (np.cumsum(back * back) / k - mean_back * mean_back)[::-1]
    floor = ROUNDING_VARIANCE
    aic = np.empty(n)
    aic[:-1] = k[:-1] * np.log(np.maximum(before[:-1], floor)) + (n - k[:-1] - 1) * np.log(
        np.maximum(after[1:], floor)
    )
    aic[-1] = aic[-2]
    return aic


def _onset(
    data: Vector, trigger: int, noise: float, sensor: GeophoneSensor, settings: ShotSettings
) -> FirstArrival | None:
    """Return the AIC onset near ``trigger`` (a sample) with its σ (module doc), or None
    when its split lies at the window's edge or it does not rise to :data:`MIN_SNR` times
    the background (``noise``, the pre-shot RMS in counts, or the period before the split's
    when larger)."""
    fs = sensor.sample_rate_hz
    start = max(0, trigger - int(0.03 * fs))
    stop = min(data.size, trigger + int(0.01 * fs))
    edge = 5  # the AIC of a handful of samples is no estimate
    if stop - start <= 2 * edge + 1:
        return None
    aic = akaike(data[start:stop])
    inner = int(np.argmin(aic[edge:-edge]))
    if inner in (0, aic.size - 2 * edge - 1):
        return None  # the AIC still falls at the window's edge: the onset is not inside it
    split = start + edge + inner
    period = max(2, round(fs / settings.wavelet_hz))
    before = data[max(0, split - period) : split + 1]
    noise = max(noise, math.sqrt(float(np.var(before)) + ROUNDING_VARIANCE))
    quarter = max(2, round(fs / (4.0 * settings.wavelet_hz)))
    rising = data[split : split + quarter + 1]
    snr = float(np.abs(rising).max()) / noise if rising.size > 1 else 0.0
    if snr < MIN_SNR:
        return None
    rise = float(np.abs(np.diff(rising)).max()) * fs
    after = float(np.var(data[split + 1 : split + 1 + period]))
    contrast = math.log(max(after, 1e-30) / noise**2) - 1.0
    emergence = noise / max(rise, 1e-30) * math.sqrt(max(contrast, 0.0))
    onset_s = (split + 0.5) / fs - emergence
    peak = peak_after(data, split, sensor, settings)
    sigma = math.sqrt(1.0 / (12.0 * fs * fs) + emergence**2)
    return FirstArrival(onset_s - settings.pre_s, sigma, peak, snr)
