"""The geometry of the bodies: the rover's deck, the arm's flange and the geophone dummy.

Pure numbers (m), shared by the simulation, the robot runtime and the process models; the
URDF of the geophone (``worlds/geophone.urdf``) is built to these dimensions.
"""

from __future__ import annotations

from dataclasses import dataclass

#: Height of the arm's base above the ground on the rover's deck, m.
DECK_HEIGHT_M = 0.25
#: The rover's driving speed, m/s: Perseverance's top speed on flat, hard ground, 4.2 cm/s
#: (NASA, Mars 2020 Perseverance rover, "Mobility" fact sheet). A drive takes its length
#: over this in simulated time (the base moves kinematically, nothing is stepped).
ROVER_SPEED_M_S = 0.042
#: How far the rover's wheels stand from its centre, m (``worlds/rover.urdf``: 0.45 m ahead
#: or behind, 0.56 m aside): a turn on the spot rolls each wheel this far a radian.
ROVER_TURN_RADIUS_M = 0.72
#: The flange (tool mounting face), m along link 7's z axis from its frame.
FLANGE_OFFSET_M = 0.045


@dataclass(frozen=True)
class GeophoneGeometry:
    """Points of the geophone in its base (housing) frame, m; z up along the spike.

    The spike is the paper's: 90 mm long, 8 mm in diameter."""

    dock_face_z: float = 0.030
    spike_tip_z: float = -0.110
    spike_length_m: float = 0.090
    spike_diameter_m: float = 0.008

    @property
    def dock_to_tip_m(self) -> float:
        """Return the distance from the docking face to the spike tip."""
        return self.dock_face_z - self.spike_tip_z
