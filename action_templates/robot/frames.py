"""The robot's fixed frames and postures: plain numbers, importable without a simulator."""

from __future__ import annotations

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


#: The docking face to the spike's tip, m.
DOCK_TO_TIP_M = GeophoneGeometry().dock_to_tip_m


class HeldGeophone:
    """What the robot knows of the geophone it holds: its spike axis in the flange frame."""

    def __init__(self, name: str, spike_in_flange: Vector | None = None) -> None:
        self.name = name
        self.spike_in_flange = (
            np.array([0.0, 0.0, 1.0]) if spike_in_flange is None else spike_in_flange
        )

    @property
    def spike_in_flange(self) -> Vector:
        """Return the spike's estimated direction in link 7's frame (unit, face to tip)."""
        return self._spike_in_flange

    @spike_in_flange.setter
    def spike_in_flange(self, direction: Vector) -> None:
        self._spike_in_flange = np.asarray(direction, dtype=float)
        self._tip = FACE + DOCK_TO_TIP_M * self._spike_in_flange
        self._tip.flags.writeable = False

    def tip_in_flange(self) -> Vector:
        """Return the estimated spike tip in link 7's frame (m): face + length × direction."""
        return self._tip


#: The tool point of a geophone held as designed (spike along the flange axis), link 7 frame.
NOMINAL_TIP = HeldGeophone("nominal").tip_in_flange()
