"""The geophone as a sensor: its response from ground velocity to counts, and its SEED code.

A geophone is a velocity transducer, H(s) = S s² / (s² + 2 h ω₀ s + ω₀²): two zeros at 0,
poles −h ω₀ ± i ω₀ √(1 − h²), S its sensitivity in V/(m/s), ω₀ = 2π f₀; here normalised at
twice the natural frequency, and followed by a digitiser's gain (counts/V). The SEED
channel code is the band code of the sample rate for a short-period sensor, instrument
``P`` (geophone) and orientation ``Z`` (SEED Reference Manual, Appendix A). The values come
from the geophone class's ``sensor_*`` properties.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError

#: SEED band codes of short-period sensors (corner period < 10 s), by the lowest sample
#: rate (Hz) each covers.
BAND_CODES = ((5000.0, "J"), (1000.0, "G"), (250.0, "D"), (80.0, "E"), (10.0, "S"), (1.0, "M"))


@dataclass(frozen=True)
class GeophoneSensor:
    """A geophone's response and its digitiser: natural frequency (Hz), damping ratio,
    sensitivity (V/(m/s)), sample rate (Hz), digitiser gain (counts/V), model name."""

    natural_frequency_hz: float
    damping_ratio: float
    sensitivity_v_m_s: float
    sample_rate_hz: float
    digitizer_counts_per_v: float
    model: str = "geophone"
    source: str = field(default="geophone object class", compare=False)  # for errors

    def __post_init__(self) -> None:
        positive = ("natural_frequency_hz", "sensitivity_v_m_s", "digitizer_counts_per_v")
        for name in positive:
            if getattr(self, name) <= 0:
                raise InputError(self.source, None, f"properties.sensor_{name}", "must be > 0")
        if not 0.0 < self.damping_ratio < 1.0:
            raise InputError(
                "geophone object class",
                None,
                "properties.sensor_damping_ratio",
                "must lie in (0, 1)",
            )
        if self.sample_rate_hz < BAND_CODES[-1][0]:
            raise InputError(
                self.source,
                None,
                "properties.sensor_sample_rate_hz",
                f"{self.sample_rate_hz:g} Hz is below the short-period bands (≥ 1 Hz)",
            )

    @classmethod
    def from_properties(
        cls, properties: Mapping[str, Any], source: str = "geophone object class"
    ) -> GeophoneSensor:
        """Read the sensor from an object class's ``properties`` (``sensor_*`` keys)."""
        try:
            return cls(
                float(properties["sensor_natural_frequency_hz"]),
                float(properties["sensor_damping_ratio"]),
                float(properties["sensor_sensitivity_v_m_s"]),
                float(properties["sensor_sample_rate_hz"]),
                float(properties["sensor_digitizer_counts_per_v"]),
                str(properties.get("sensor_model", "geophone")),
                source,
            )
        except KeyError as exc:
            raise InputError(
                source, None, f"properties.{exc.args[0]}", "needed for StationXML"
            ) from None

    @property
    def poles(self) -> list[complex]:
        """Return the two poles of the velocity transducer, rad/s."""
        w0, h = 2.0 * math.pi * self.natural_frequency_hz, self.damping_ratio
        root = w0 * math.sqrt(max(0.0, 1.0 - h * h))
        return [complex(-h * w0, root), complex(-h * w0, -root)]

    @property
    def normalization_frequency_hz(self) -> float:
        """Return where the response is normalised: twice the natural frequency, Hz."""
        return 2.0 * self.natural_frequency_hz

    def normalization_factor(self) -> float:
        """Return A0, so that |A0 s² / ((s − p₁)(s − p₂))| = 1 at the normalisation frequency."""
        s = complex(0.0, 2.0 * math.pi * self.normalization_frequency_hz)
        p1, p2 = self.poles
        return 1.0 / abs(s * s / ((s - p1) * (s - p2)))

    @property
    def channel_code(self) -> str:
        """Return the SEED channel code: band by sample rate, ``P`` geophone, ``Z``."""
        band = next(code for lowest, code in BAND_CODES if self.sample_rate_hz >= lowest)
        return f"{band}PZ"

    def counts_per_m_s(self, frequency_hz: NDArray[np.float64]) -> NDArray[np.complex128]:
        """Return the whole response, counts per (m/s), at each frequency (Hz)."""
        s = 2j * np.pi * np.asarray(frequency_hz, dtype=float)
        p1, p2 = self.poles
        shape = self.normalization_factor() * s * s / ((s - p1) * (s - p2))
        return self.sensitivity_v_m_s * self.digitizer_counts_per_v * shape
