"""A force law sampled on a depth grid: fast to evaluate in a 1 kHz loop (N against m)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from .feme import SPIKE_LENGTH_M
from .models import ForceModel

Vector = NDArray[np.float64]


@numba.njit(cache=True, error_model="numpy")
def sampled_force(depth_m: float, depth_grid_m: Vector, force_n: Vector) -> float:
    """Return a sampled force law's value at one depth (N; 0 above the surface, linear
    between samples, constant past the last), compiled: the 1 kHz loop reads it."""
    if depth_m <= 0.0:
        return 0.0
    # np.interp's arithmetic for one point, written out (numba's np.interp compiles for
    # seconds: its array forms and messages).
    last = depth_grid_m.size - 1
    if math.isnan(depth_m) or depth_m < depth_grid_m[0]:
        return depth_m if math.isnan(depth_m) else force_n[0]
    if depth_m >= depth_grid_m[last]:
        return force_n[last]
    low, high = 0, last  # grid[low] ≤ depth < grid[high]
    while high - low > 1:
        middle = (low + high) // 2
        if depth_grid_m[middle] <= depth_m:
            low = middle
        else:
            high = middle
    if depth_grid_m[low] == depth_m:
        return force_n[low]
    slope = (force_n[high] - force_n[low]) / (depth_grid_m[high] - depth_grid_m[low])
    value = slope * (depth_m - depth_grid_m[low]) + force_n[low]
    if math.isnan(value):  # as np.interp: from the other end, then the flat value
        value = slope * (depth_m - depth_grid_m[high]) + force_n[high]
        if math.isnan(value) and force_n[low] == force_n[high]:
            value = force_n[low]
    return value


@dataclass(frozen=True)
class TabulatedForce:
    """A force law sampled on a depth grid and interpolated linearly (N against m)."""

    name: str
    depth_m: NDArray[np.float64]
    force_n: NDArray[np.float64]

    @classmethod
    def from_model(
        cls, model: ForceModel, depth_max_m: float = 1.2 * SPIKE_LENGTH_M, samples: int = 1201
    ) -> TabulatedForce:
        """Sample ``model`` from the surface to ``depth_max_m``; constant beyond the grid."""
        depth = np.linspace(0.0, depth_max_m, samples)
        force = np.nan_to_num(np.asarray(model.force(depth), dtype=float), nan=0.0)
        return cls(model.name, depth, force)

    def force(self, depth_m: float) -> float:
        """Return the force in N at one depth in m (0 above the surface)."""
        return sampled_force(depth_m, self.depth_m, self.force_n)

    def depth_at(self, force_n: float) -> float:
        """Return the shallowest depth (m) at which the force reaches ``force_n``."""
        reached = np.flatnonzero(self.force_n >= force_n)
        if not reached.size:
            return float(self.depth_m[-1])
        i = int(reached[0])
        if i == 0:
            return 0.0
        d0, d1 = self.depth_m[i - 1], self.depth_m[i]
        f0, f1 = self.force_n[i - 1], self.force_n[i]
        return float(d0 + (force_n - f0) / (f1 - f0) * (d1 - d0))
