"""The robot's fixed frames and postures: plain numbers, importable without a simulator."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..bodies import FLANGE_OFFSET_M, GeophoneGeometry

Vector = NDArray[np.float64]
#: Flange pointing down (x, y, z, w): link 7's z axis along −z of the rover.
DOWN = np.array([1.0, 0.0, 0.0, 0.0])
#: A folded posture for driving, rad.
STOW_POSTURE = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.0, 0.0])
#: The docking face in link 7's frame, m.
FACE = np.array([0.0, 0.0, FLANGE_OFFSET_M])


@dataclass
class HeldGeophone:
    """What the robot knows of the geophone it holds: its spike axis in the flange frame."""

    name: str
    spike_in_flange: Vector = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))

    def tip_in_flange(self) -> Vector:
        """Return the estimated spike tip in link 7's frame (m): face + length × direction."""
        return FACE + GeophoneGeometry().dock_to_tip_m * self.spike_in_flange


#: The tool point of a geophone held as designed (spike along the flange axis), link 7 frame.
NOMINAL_TIP = HeldGeophone("nominal").tip_in_flange()
