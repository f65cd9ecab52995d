"""Seismic refraction over a layered regolith: first-arrival times, and their inversion.

**Model.** A layer of thickness h (m) and P velocity v₁ (m/s) over a half-space at v₂ > v₁,
source and receiver on the surface x apart (m). The direct wave arrives at x / v₁; the
head wave, refracted along the top of the half-space, at x / v₂ + tᵢ with the intercept
tᵢ = 2 h √(1/v₁² − 1/v₂²), from the critical distance 2 h tan θc (sin θc = v₁/v₂) on; the
first arrival is the earlier. They cross at x_c = 2 h √((v₂ + v₁)/(v₂ − v₁)) (≈ 24 m for the
Apollo 14 values). Standard refraction seismology (e.g. Telford, Geldart and Sheriff,
Applied Geophysics, ch. 4); the default for the Moon is the Apollo 14 Active Seismic
Experiment's result (Watkins and Kovach, Science 175, 1244, 1972): 8.5 m of regolith at
104 m/s over 299 m/s.

**Inversion** (:func:`invert`; it is given the picks, the shot positions and the rover's
estimate of each receiver's position with its covariance — nothing of the simulator's
truth). A pick is the onset the picker saw, which beyond the crossover is the head wave
only where the head wave rises above the noise (it decays far faster than the direct wave,
:mod:`.waveforms`); farther out the direct wave is picked. So each pick belongs to a
*branch* of the travel-time curve, t = x s₁ (direct, through the origin, s₁ = 1/v₁) or
t = x s₂ + tᵢ (head, s₂ = 1/v₂), and the inversion finds the branches first:

1. *Start, from the picks alone*: the direct slope s₁ is the one, among the picks' own
   t/x, that the most picks fit within 3 σ (a global search over every candidate), refined
   by weighted least squares over those; the picks more than 3 σ before that line are the
   head-wave candidates, and every pair of them at offsets a metre or more apart gives a
   line whose inliers are counted (again a search over all candidates, with 0 < s₂ < s₁,
   tᵢ > 0), the best refined by least squares. A pick on neither branch is set aside.
2. *Fit*: a weighted least-squares fit (SciPy) of s₁, s₂, tᵢ and every receiver's
   horizontal position, with the rover's estimate as a prior of its covariance (a line of
   shots cannot see across itself; the prior holds what the picks leave free). The picks
   are re-assigned to the branch they fit best (the head branch only beyond the fitted
   crossover, where it comes first), set aside beyond 4 σ of both, and the fit repeated
   until the assignment stops changing. v₁ = 1/s₁, v₂ = 1/s₂ and
   h = tᵢ / (2 √(s₁² − s₂²)), their σ from C = (JᵀWJ)⁻¹ through the derivatives.

**Resolution.** A quantity is *unresolved* — reported with the reason, never as a number —
when the picks cannot determine it: without a head-wave branch (fewer than
:data:`MIN_BRANCH` picks at two offsets before the direct line) v₂ and h are unresolved
("no head-wave arrival: ..."), without a direct branch v₁ and h, without either all three
("no travel-time branch: ..."); a parameter along a
near-zero eigenvalue of JᵀWJ (below 10⁻¹⁰ of the largest), or one whose σ exceeds half its
value (the linearised σ means little there), is unresolved too. A pseudo-inverse would give
such a parameter zero variance, the opposite of the truth.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:  # SciPy's optimize costs a command 0.4-0.9 s to import: where it fits
    from scipy.optimize import OptimizeResult

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class TwoLayer:
    """A layer of ``thickness_m`` at ``v1_m_s`` over a half-space at ``v2_m_s``."""

    v1_m_s: float = 104.0
    v2_m_s: float = 299.0
    thickness_m: float = 8.5

    def __post_init__(self) -> None:
        if not 0 < self.v1_m_s < self.v2_m_s or self.thickness_m <= 0:
            raise ValueError("the layer needs 0 < v1 < v2 and a positive thickness")

    @property
    def intercept_s(self) -> float:
        """Return the head wave's intercept time tᵢ, s."""
        return 2 * self.thickness_m * math.sqrt(1 / self.v1_m_s**2 - 1 / self.v2_m_s**2)

    @property
    def critical_m(self) -> float:
        """Return the distance from which the head wave exists, m."""
        theta = math.asin(self.v1_m_s / self.v2_m_s)
        return 2 * self.thickness_m * math.tan(theta)

    @property
    def crossover_m(self) -> float:
        """Return the distance beyond which the head wave arrives first, m."""
        v1, v2 = self.v1_m_s, self.v2_m_s
        return 2 * self.thickness_m * math.sqrt((v2 + v1) / (v2 - v1))

    def direct_s(self, x_m: Vector | float) -> Vector:
        """Return the direct wave's travel time at distances ``x_m``, s."""
        return np.asarray(x_m, dtype=float) / self.v1_m_s

    def head_s(self, x_m: Vector | float) -> Vector:
        """Return the head wave's travel time (NaN short of the critical distance), s."""
        x = np.asarray(x_m, dtype=float)
        return np.where(x >= self.critical_m, x / self.v2_m_s + self.intercept_s, np.nan)

    def first_arrival_s(self, x_m: Vector | float) -> Vector:
        """Return the first arrival's travel time at distances ``x_m``, s."""
        return np.fmin(self.direct_s(x_m), self.head_s(x_m))


@dataclass(frozen=True)
class Pick:
    """A first arrival: shot (index), receiver (name), travel time (s) and its 1 σ (s)."""

    shot: int
    receiver: str
    time_s: float
    sigma_s: float


#: The fewest picks, at two offsets or more, that make a branch of the travel-time curve.
MIN_BRANCH = 3
#: A pick within this many σ of a branch belongs to it when the branches are first found,
#: and one beyond ``SET_ASIDE_SIGMAS`` of both is set aside in the fit.
START_SIGMAS, SET_ASIDE_SIGMAS = 3.0, 4.0
#: An eigenvalue of the scaled JᵀWJ below this fraction of the largest is "near zero".
NULL_EIGENVALUE = 1e-10
#: A parameter whose σ exceeds this fraction of its value is unresolved.
LARGEST_RELATIVE_SIGMA = 0.5
DIRECT, HEAD, SET_ASIDE = "direct", "head", "set aside"


@dataclass(frozen=True)
class Estimate:
    """A fitted quantity and its 1 σ, or, unresolved, neither and the reason why."""

    value: float | None
    sigma: float | None
    reason: str = ""

    @property
    def resolved(self) -> bool:
        """Return whether the picks determine the quantity."""
        return self.value is not None

    @classmethod
    def unresolved(cls, reason: str) -> Estimate:
        """Return an estimate the picks cannot make, for ``reason``."""
        return cls(None, None, reason)


@dataclass(frozen=True)
class SurveyFit:
    """The inverted layer and receiver positions with their covariance.

    ``v1``, ``v2`` and ``thickness`` are :class:`Estimate` s (m/s, m/s, m); ``positions``
    maps each receiver to (x, y) in m, ``position_covariance`` to its 2 × 2 covariance (m²);
    ``branches`` names each pick's branch (``direct``, ``head`` or ``set aside``, in the
    order of the picks given); ``rms_s`` is the residual RMS of the picks used and
    ``chi2_dof`` their χ² per degree of freedom (near 1 when the picks' σ are right).
    """

    v1: Estimate
    v2: Estimate
    thickness: Estimate
    positions: dict[str, tuple[float, float]]
    position_covariance: dict[str, NDArray[np.float64]]
    rms_s: float
    chi2_dof: float
    picks: int
    branches: tuple[str, ...]

    @property
    def layer(self) -> TwoLayer | None:
        """Return the fitted layer, or None when a parameter of it is unresolved."""
        v1, v2, thickness = self.v1.value, self.v2.value, self.thickness.value
        if v1 is None or v2 is None or thickness is None:  # not resolved
            return None
        return TwoLayer(v1, v2, thickness)

    def offset(self, receiver: str, source: tuple[float, float]) -> tuple[float, float]:
        """Return the receiver's distance from ``source`` and its 1 σ, m."""
        p = np.array(self.positions[receiver])
        g = p - np.array(source)
        d = float(np.hypot(*g))
        g = g / max(d, 1e-9)
        return d, float(math.sqrt(max(g @ self.position_covariance[receiver] @ g, 0.0)))


@dataclass(frozen=True)
class _Branches:
    """Each pick's branch, and the slowness s₁ (s/m), head slowness s₂ (s/m) and intercept
    tᵢ (s) of the branches found (None for one not found)."""

    labels: NDArray[np.str_]
    s1: float | None
    head: tuple[float, float] | None


def _weighted_line(x: Vector, t: Vector, sigma: Vector, through_origin: bool) -> Vector:
    """Return the weighted least-squares slope (and intercept) of t against x."""
    columns = [x] if through_origin else [x, np.ones_like(x)]
    a = np.stack(columns, axis=1) / sigma[:, None]
    return np.linalg.lstsq(a, t / sigma, rcond=None)[0]


def _spread(x: Vector) -> bool:
    """Return whether offsets ``x`` (m) are enough picks at two offsets a metre apart."""
    return x.size >= MIN_BRANCH and float(np.ptp(x)) >= 1.0


def _evenly(indices: NDArray[np.intp], x: Vector, most: int) -> NDArray[np.intp]:
    """Return at most ``most`` of ``indices``, evenly spread in offset."""
    if indices.size <= most:
        return indices
    ordered = indices[np.argsort(x[indices], kind="stable")]
    return ordered[np.linspace(0, ordered.size - 1, most).round().astype(int)]


def find_branches(x: Vector, t: Vector, sigma: Vector) -> _Branches:
    """Find the direct and head-wave branches among picks at offsets ``x`` (m), times
    ``t`` (s) and σ ``sigma`` (s), from the picks alone (module doc, step 1)."""
    labels = np.full(x.size, SET_ASIDE, dtype=object)
    s1 = None
    usable = np.flatnonzero(x >= 0.5)
    if usable.size:
        candidates = np.unique(np.quantile(t[usable] / x[usable], np.linspace(0, 1, 401)))
        misfit = np.abs(t[None, :] - candidates[:, None] * x[None, :]) / sigma[None, :]
        inside = misfit < START_SIGMAS
        score = inside.sum(axis=1) - np.where(inside, misfit**2, 0.0).sum(axis=1) / 1e6
        best = inside[int(np.argmax(score))]
        if _spread(x[best]):
            s1 = float(_weighted_line(x[best], t[best], sigma[best], True)[0])
            direct = np.abs(t - s1 * x) < START_SIGMAS * sigma
            if _spread(x[direct]):
                labels[direct] = DIRECT
            else:
                s1 = None
    early = np.flatnonzero(labels != DIRECT if s1 is None else t < s1 * x - START_SIGMAS * sigma)
    head = None
    pool = _evenly(early, x, 80)
    best_count, best_line = 0, None
    for a in range(pool.size):
        for b in range(a + 1, pool.size):
            i, j = pool[a], pool[b]
            if abs(x[j] - x[i]) < 1.0:
                continue
            s2 = (t[j] - t[i]) / (x[j] - x[i])
            ti = t[i] - s2 * x[i]
            if s2 <= 0 or ti <= 0 or (s1 is not None and s2 >= s1):
                continue
            count = int(
                (np.abs(t[early] - (s2 * x[early] + ti)) < START_SIGMAS * sigma[early]).sum()
            )
            if count > best_count:
                best_count, best_line = count, (s2, ti)
    if best_line is not None:
        s2, ti = best_line
        inliers = early[np.abs(t[early] - (s2 * x[early] + ti)) < START_SIGMAS * sigma[early]]
        if _spread(x[inliers]):
            s2, ti = (
                float(v) for v in _weighted_line(x[inliers], t[inliers], sigma[inliers], False)
            )
            if s2 > 0 and ti > 0 and (s1 is None or s2 < s1):
                head = (s2, ti)
                labels[inliers] = HEAD
    return _Branches(labels.astype(str), s1, head)


def _relabel(
    x: Vector, t: Vector, sigma: Vector, s1: float | None, head: tuple[float, float] | None
) -> NDArray[np.str_]:
    """Return each pick's branch under a fitted model: the one it fits best within
    ``SET_ASIDE_SIGMAS``, the head branch only beyond the crossover (module doc, step 2)."""
    misfit_d = np.abs(t - s1 * x) / sigma if s1 is not None else np.full(x.size, np.inf)
    misfit_h = np.full(x.size, np.inf)
    if head is not None:
        s2, ti = head
        first = (s2 * x + ti < s1 * x) if s1 is not None else np.ones(x.size, bool)
        misfit_h = np.where(first, np.abs(t - (s2 * x + ti)) / sigma, np.inf)
    labels = np.where(misfit_h < misfit_d, HEAD, DIRECT).astype(object)
    labels[np.minimum(misfit_d, misfit_h) > SET_ASIDE_SIGMAS] = SET_ASIDE
    return labels.astype(str)


def invert(
    picks: list[Pick],
    shots: list[tuple[float, float]],
    prior: dict[str, tuple[tuple[float, float], NDArray[np.float64]]],
) -> SurveyFit:
    """Fit the layer and the receivers' positions to the picks (module doc).

    ``shots`` are the shot positions (m), ``prior`` each receiver's estimated position and
    its covariance (m²). Nothing else goes in: the start comes from the picks.
    """
    names = sorted(prior)
    index = {name: i for i, name in enumerate(names)}
    priors = np.array([prior[n][0] for n in names], dtype=float).reshape(-1, 2)
    roots = [np.linalg.cholesky(np.linalg.inv(prior[n][1] + 1e-12 * np.eye(2))) for n in names]
    shot_xy = np.array(shots, dtype=float).reshape(-1, 2)
    which = np.array([index[p.receiver] for p in picks], dtype=int)
    shot_of = np.array([p.shot for p in picks], dtype=int)
    times = np.array([p.time_s for p in picks], dtype=float)
    sigmas = np.array([p.sigma_s for p in picks], dtype=float)

    def offsets(positions: Vector) -> Vector:
        return np.hypot(*(positions[which] - shot_xy[shot_of]).T)

    found = find_branches(offsets(priors), times, sigmas)
    labels, s1, head = found.labels, found.s1, found.head
    for _ in range(6):
        solution, layer, used = _fit(labels, s1, head, priors, roots, offsets, times, sigmas)
        s1 = layer.get("s1")
        head = (layer["s2"], layer["ti"]) if "s2" in layer else None
        x = offsets(solution.x[len(layer) :].reshape(-1, 2))
        relabelled = _relabel(x, times, sigmas, s1, head)
        for branch in (DIRECT, HEAD):
            if not _spread(x[relabelled == branch]):
                relabelled[relabelled == branch] = SET_ASIDE
        if np.array_equal(relabelled, labels):
            break
        labels = relabelled
    else:
        solution, layer, used = _fit(labels, s1, head, priors, roots, offsets, times, sigmas)
    return _summary(solution, layer, used, labels, names, offsets, times, sigmas)


def _fit(
    labels: NDArray[np.str_],
    s1: float | None,
    head: tuple[float, float] | None,
    priors: Vector,
    roots: list[Vector],
    offsets: Callable[[Vector], Vector],
    times: Vector,
    sigmas: Vector,
) -> tuple[OptimizeResult, dict[str, float], NDArray[np.bool_]]:
    """Return the least-squares solution for the branches in ``labels`` (the start ``s1``
    and ``head``, the priors' positions and the Cholesky roots of their inverse covariances),
    the names of its layer parameters with their fitted values (``s1``, ``s2``, ``ti``),
    and which picks it used."""
    direct, headed = labels == DIRECT, labels == HEAD
    keys = (["s1"] if direct.any() and s1 is not None else []) + (
        ["s2", "ti"] if headed.any() and head is not None else []
    )
    start = {"s1": s1, "s2": head[0] if head else None, "ti": head[1] if head else None}
    theta0 = np.concatenate([[start[k] for k in keys], np.ravel(priors)])
    used = direct | headed if keys else np.zeros_like(direct)
    if "s1" not in keys:
        used &= ~direct
    if "s2" not in keys:
        used &= ~headed

    def residuals(theta: Vector) -> Vector:
        layer = dict(zip(keys, theta[: len(keys)], strict=True))
        positions = theta[len(keys) :].reshape(-1, 2)
        x = offsets(positions)
        predicted = np.zeros_like(x)
        if "s1" in layer:
            predicted = np.where(direct, x * layer["s1"], predicted)
        if "s2" in layer:
            predicted = np.where(headed, x * layer["s2"] + layer["ti"], predicted)
        pick_part = np.where(used, (predicted - times) / sigmas, 0.0)
        prior_part = [r.T @ (positions[i] - priors[i]) for i, r in enumerate(roots)]
        return np.concatenate([pick_part, np.ravel(prior_part)])

    from scipy.optimize import least_squares

    solution = least_squares(residuals, theta0, x_scale="jac")
    layer = dict(zip(keys, (float(v) for v in solution.x[: len(keys)]), strict=True))
    return solution, layer, used


def _summary(
    solution: OptimizeResult,
    layer: dict[str, float],
    used: NDArray[np.bool_],
    labels: NDArray[np.str_],
    names: list[str],
    offsets: Callable[[Vector], Vector],
    times: Vector,
    sigmas: Vector,
) -> SurveyFit:
    """Return the fit's estimates with their σ, or why each is unresolved (module doc)."""
    keys = list(layer)
    positions = solution.x[len(keys) :].reshape(-1, 2)
    x = offsets(positions)
    jac = solution.jac
    information = jac.T @ jac
    scale = 1.0 / np.sqrt(np.maximum(np.diag(information), 1e-300))
    values, vectors = np.linalg.eigh(information * np.outer(scale, scale))
    null = vectors[:, values < NULL_EIGENVALUE * values.max()] if values.size else vectors
    blind = (null**2).sum(axis=1) > 0.01 if null.size else np.zeros(len(solution.x), bool)
    covariance = np.linalg.pinv(information * np.outer(scale, scale)) * np.outer(scale, scale)
    dof = int(used.sum()) + 2 * len(names) - len(solution.x)
    chi2 = float(np.sum(solution.fun**2))
    longest, shortest = (float(x.max()), float(x.min())) if x.size else (0.0, 0.0)
    no_head = (
        f"no head-wave arrival: no picks come before the direct wave out to the longest "
        f"offset, {longest:.1f} m, so the crossover lies beyond it (or the head wave there "
        "is lost in the noise)"
    )
    no_direct = (
        f"no direct-wave arrival: the head wave comes first from the shortest offset, "
        f"{shortest:.1f} m, on"
    )
    if not layer:  # neither branch: neither reason above holds
        no_head = no_direct = (
            f"no travel-time branch: fewer than {MIN_BRANCH} of the {times.size} picks, at "
            f"offsets a metre apart or more, line up within {START_SIGMAS:g} σ"
        )

    def estimate(value: float, gradient: dict[str, float], name: str) -> Estimate:
        g = np.array([gradient.get(k, 0.0) for k in keys])
        rows = [keys.index(k) for k in gradient]
        if any(blind[r] for r in rows):
            return Estimate.unresolved(
                f"near-zero eigenvalue of JᵀJ: the picks do not constrain {name}"
            )
        sigma = math.sqrt(max(float(g @ covariance[: len(keys), : len(keys)] @ g), 0.0))
        if not math.isfinite(value) or sigma > LARGEST_RELATIVE_SIGMA * abs(value):
            return Estimate.unresolved(
                f"the picks constrain {name} only to ± {100 * sigma / abs(value):.0f} %"
            )
        return Estimate(value, sigma)

    v1 = v2 = thickness = None
    if "s1" in layer:
        s1 = layer["s1"]
        v1 = estimate(1 / s1, {"s1": -1 / s1**2}, "v1") if s1 > 0 else None
    if "s2" in layer:
        s2, ti = layer["s2"], layer["ti"]
        v2 = estimate(1 / s2, {"s2": -1 / s2**2}, "v2")
        if "s1" in layer and layer["s1"] > s2:
            s1 = layer["s1"]
            q = math.sqrt(s1**2 - s2**2)
            gradient = {"s1": -ti * s1 / (2 * q**3), "s2": ti * s2 / (2 * q**3), "ti": 1 / (2 * q)}
            thickness = estimate(ti / (2 * q), gradient, "the thickness")
        elif "s1" in layer:
            thickness = Estimate.unresolved(
                "the head-wave branch is no faster than the direct wave's"
            )
    v1 = v1 or Estimate.unresolved(no_direct)
    v2 = v2 or Estimate.unresolved(no_head)
    thickness = thickness or Estimate.unresolved(no_head if "s2" not in layer else no_direct)
    residuals = solution.fun[: times.size][used] * sigmas[used]
    block = len(keys)
    return SurveyFit(
        v1=v1,
        v2=v2,
        thickness=thickness,
        positions={
            n: (float(positions[i][0]), float(positions[i][1])) for i, n in enumerate(names)
        },
        position_covariance={
            n: covariance[block + 2 * i : block + 2 + 2 * i, block + 2 * i : block + 2 + 2 * i]
            for i, n in enumerate(names)
        },
        rms_s=float(np.sqrt(np.mean(residuals**2))) if residuals.size else float("nan"),
        chi2_dof=chi2 / dof if dof > 0 else float("nan"),
        picks=int(used.sum()),
        branches=tuple(str(b) for b in labels),
    )
