"""The empirical soil model of Sec. 3.4: f = C1 d² + C2 d, fitted by least squares.

Eq. 6 writes the measured vertical force on the spike as a variable stiffness,
f_e,3 = K_e d with K_e = C1 d + C2, d = x_e,3 − x_3 the depth (m) below the surface
x_e,3; C1 is in N/m², C2 in N/m, f in N. Eq. 7 turns the same law into the feed-forward
force for a desired tip height x_d,3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .parameters import EmpiricalParameters


def uncertainty_text(standard_error: float) -> str:
    """Return '± s.e.' or, for a constant held at 0, say so."""
    if math.isnan(standard_error):
        return "held at its bound 0"
    return f"± {standard_error:.2g} (1 s.e.)"


@dataclass(frozen=True)
class EmpiricalFit:
    """Least-squares C1, C2 with their standard errors and the quality of the fit."""

    c1_n_m2: float
    c2_n_m: float
    se_c1_n_m2: float
    se_c2_n_m: float
    r_squared: float
    rms_n: float
    samples: int

    @property
    def parameters(self) -> EmpiricalParameters:
        """Return the fitted constants as soil-file parameters."""
        return EmpiricalParameters(self.c1_n_m2, self.c2_n_m)

    def yaml_block(self) -> str:
        """Return the ``empirical:`` block to paste into a soil file."""
        return (
            "empirical:\n"
            f"  c1_n_m2: {self.c1_n_m2:.4g}   # {uncertainty_text(self.se_c1_n_m2)}\n"
            f"  c2_n_m: {self.c2_n_m:.4g}   # {uncertainty_text(self.se_c2_n_m)}\n"
        )


def fit_c1_c2(
    depth_m: ArrayLike,
    force_n: ArrayLike,
    block_m: float | None = None,
    resamples: int = 200,
    seed: int = 0,
) -> EmpiricalFit:
    """Fit f = C1 d² + C2 d (no intercept) to the samples with d > 0, with C1, C2 ≥ 0.

    With ``block_m`` the standard errors come from a moving-block bootstrap instead
    (:func:`block_bootstrap_se`): samples taken at 1 kHz along a soil whose resistance
    rises and falls over a grain's size are not independent, and the textbook formula
    would then claim far more certainty than the data hold.

    The constants are non-negative by their physics (eq. 6: C1 = γ w N_γ cos(·),
    C2 = (q N_q + c N_c + c_a N_a) w cos(·)), so the fit is a non-negative least-squares
    problem; on smooth data it is the ordinary least-squares fit. On a discontinuous trace
    (gravel) the unconstrained fit can bend down (C1 < 0), which no soil does.
    R² is 1 − SS_res / SS_tot with SS_tot about the mean force; the standard errors come
    from σ² (XᵀX)⁻¹ over the constants off their bound, σ² = SS_res / (n − 2); a constant
    held at its bound 0 has a NaN standard error.
    """
    d = np.asarray(depth_m, dtype=float).ravel()
    f = np.asarray(force_n, dtype=float).ravel()
    if d.shape != f.shape:
        raise ValueError(f"{d.size} depths but {f.size} forces")
    inside = d > 0.0
    d, f = d[inside], f[inside]
    if d.size < 3 or np.unique(d).size < 2:
        raise ValueError(f"need at least 3 samples at 2 distinct depths d > 0, got {d.size}")
    from scipy.optimize import nnls  # SciPy's optimize: 0.2-0.4 s to import, only for a fit

    x = np.column_stack([d * d, d])
    coef, _ = nnls(x, f)
    residual = f - x @ coef
    ss_res = float(residual @ residual)
    ss_tot = float(((f - f.mean()) ** 2).sum())
    sigma2 = ss_res / (d.size - 2)
    free = coef > 0.0
    se = np.full(2, math.nan)
    if block_m is not None:
        se = block_bootstrap_se(d, f, coef, block_m, resamples, seed)
    elif free.any():
        xf = x[:, free]
        se[free] = np.sqrt(np.diag(sigma2 * np.linalg.inv(xf.T @ xf)))
    return EmpiricalFit(
        c1_n_m2=float(coef[0]),
        c2_n_m=float(coef[1]),
        se_c1_n_m2=float(se[0]),
        se_c2_n_m=float(se[1]),
        r_squared=1.0 - ss_res / ss_tot if ss_tot > 0 else math.nan,
        rms_n=math.sqrt(ss_res / d.size),
        samples=int(d.size),
    )


def block_bootstrap_se(
    depth_m: NDArray[np.float64],
    force_n: NDArray[np.float64],
    coef: NDArray[np.float64],
    block_m: float,
    resamples: int = 200,
    seed: int = 0,
) -> NDArray[np.float64]:
    """Return the standard errors of (C1, C2) by a moving-block residual bootstrap.

    The samples are ordered by depth; their residuals relative to the fitted force are cut
    into blocks of ``block_m`` of depth (Künsch 1989), drawn with replacement, laid end to
    end and put back onto the fitted curve as factors, and the fit is repeated
    ``resamples`` times; the standard error is the spread of the refitted constants. The
    blocks keep the correlation along a grain's length that the samples share; relative
    residuals keep a grainy soil's scatter growing with its force, so that a block from
    the deep end does not land, full size, at the shallow one. On a texture of known
    statistics (60 clay textures, tests/test_empirical.py) it gives 0.97 (C1) and 0.92 (C2) of
    the true spread, where the independent-sample formula gives a twentieth; over the eight
    YADE packings of a soil, 0.78 and 0.89 of the scatter from packing to packing in the clay
    granules, 1.9 and 1.2 in basalt (the same test file).
    """
    if block_m <= 0 or resamples < 2:
        raise ValueError("block_m must be positive and resamples at least 2")
    from scipy.optimize import nnls

    order = np.argsort(depth_m)
    d, f = depth_m[order], force_n[order]
    x = np.column_stack([d * d, d])
    fitted = x @ coef
    scale = np.maximum(fitted, 0.05 * max(float(fitted.max()), 1e-12))
    relative = (f - fitted) / scale
    n = d.size
    span = max(float(d[-1] - d[0]), 1e-12)
    length = int(min(n, max(1, round(n * block_m / span))))
    rng = np.random.default_rng(seed)
    starts = np.arange(n - length + 1)
    blocks = int(np.ceil(n / length))
    estimates = np.empty((resamples, 2))
    for k in range(resamples):
        chosen = rng.choice(starts, blocks)
        picked = np.concatenate([relative[s : s + length] for s in chosen])[:n]
        estimates[k], _ = nnls(x, fitted + scale * picked)
    return estimates.std(axis=0, ddof=1)


def stiffness_force(depth_m: ArrayLike, c1_n_m2: float, c2_n_m: float) -> NDArray[np.float64]:
    """Return f = (C1 d + C2) d in N for d > 0 and 0 above the surface (eq. 6)."""
    d = np.clip(np.asarray(depth_m, dtype=float), 0.0, None)
    return (c1_n_m2 * d + c2_n_m) * d


def feed_forward_force(
    x_desired_m: ArrayLike, x_surface_m: float, c1_n_m2: float, c2_n_m: float
) -> NDArray[np.float64]:
    """Return f_d,3 of eq. 7 in N for a desired tip height and the surface height (m)."""
    return stiffness_force(x_surface_m - np.asarray(x_desired_m, dtype=float), c1_n_m2, c2_n_m)


@dataclass(frozen=True)
class EmpiricalModel:
    """The vertical force f = C1 d² + C2 d of a soil's Table 1 constants, N against m."""

    parameters: EmpiricalParameters

    name = "empirical"

    def force(self, depth_m: ArrayLike) -> NDArray[np.float64]:
        """Return the vertical resisting force in N at each depth (m)."""
        d = np.atleast_1d(np.asarray(depth_m, dtype=float))
        return stiffness_force(d, self.parameters.c1_n_m2, self.parameters.c2_n_m)
