"""Intervals over seeds and held-out samples: a crossed bootstrap of the tuning study's best
held-out RMSE and of ratios of two variants' (plain NumPy, no ROS import).

The data of one variant in one condition (:class:`Candidates`): K seeds (K independent
searches), per seed P candidate points (its re-evaluated front points and its configured
gains; padding where a seed has fewer), each run on the same J held-out samples: worst-joint
RMSE ``rmse[k, p, j]`` and chattering ``chattering[k, p, j]``, and ``eligible[k, p]``: the
point converged on every one of the J samples (fixed from the full data: a point that diverged
on a held-out model is not made eligible by a resample that leaves that model out).

Statistic, at a chattering level (:class:`~.levels.Level`, :data:`Cap`): per seed, the best
held-out RMSE ``best[k] = min over eligible p whose mean chattering over the samples is within
the level of the mean RMSE over the samples`` (inf if no point is within it), and over seeds
their median, :func:`estimate`. A level measured on the held-out samples themselves (the
proposed law's configured chattering) is given per sample and is redrawn with them.

Bootstrap (:func:`replicates`): each of B replicates draws K seed indices and J sample indices
with replacement, independently of each other: the "pigeonhole" bootstrap for data with two
crossed random factors (Owen, Ann. Appl. Stat. 1(2), 2007), whose variance is conservative
(it counts the interaction twice). The selection is redone in every replicate (the means over
the drawn samples decide which point is best and which are within the level), so the interval
carries the selection's spread. The same draws (:class:`Draws`) serve every variant of a
condition: seed k of every variant belongs to the same study seed, and held-out sample j is the
same model for all, so a ratio of two variants is resampled jointly (:func:`ratio_replicates`).

Interval (:func:`interval`): the (1 - confidence)/2 and (1 + confidence)/2 quantiles of the
replicates, percentile method on the inverted empirical CDF (no interpolation, so an infinite
replicate stays a value). Two limits, stated with every interval: with K seeds the interval over
seeds is about the range of the K values (for 2 <= K <= 5 the median of K resampled values
is the smallest of them with probability above 2.5 %, 5.8 % at K = 5), and that range covers
the median of the seeds' distribution with probability 1 - 2^(1-K) (94 % at K = 5;
:func:`seed_coverage`); with one seed it covers the held-out samples only.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from fara_common.mathutil import FloatArray

CONFIDENCE = 0.95
BOOTSTRAP_REPLICATES = 2000
CHUNK = 250
"""Bootstrap replicates evaluated at once (memory ~ K x P x CHUNK floats)."""


@dataclass(frozen=True)
class Candidates:
    """One variant's held-out values in one condition (module docstring)."""

    rmse: FloatArray
    """(K, P, J) worst-joint RMSE (rad); anything where not eligible."""
    chattering: FloatArray
    """(K, P, J) worst-joint chattering (N m per step)."""
    eligible: np.ndarray
    """(K, P) bool."""

    def __post_init__(self) -> None:
        if self.rmse.ndim != 3 or self.rmse.shape != self.chattering.shape \
                or self.eligible.shape != self.rmse.shape[:2]:
            raise ValueError(f'shapes {self.rmse.shape}, {self.chattering.shape}, '
                             f'{self.eligible.shape}: expected (K, P, J) twice and (K, P)')
        ok = np.broadcast_to(self.eligible[..., None], self.rmse.shape)
        if not (np.all(np.isfinite(self.rmse[ok])) and np.all(np.isfinite(self.chattering[ok]))):
            raise ValueError('an eligible point has a non-finite held-out value')

    @property
    def seeds(self) -> int:
        return self.rmse.shape[0]

    @property
    def samples(self) -> int:
        return self.rmse.shape[2]


@dataclass(frozen=True)
class Draws:
    """The bootstrap's draws: ``seeds`` (B, K) and ``samples`` (B, J) indices."""

    seeds: np.ndarray
    samples: np.ndarray

    @classmethod
    def of(cls, n_seeds: int, n_samples: int, rng: np.random.Generator,
           n: int = BOOTSTRAP_REPLICATES) -> Draws:
        return cls(rng.integers(0, n_seeds, (n, n_seeds)),
                   rng.integers(0, n_samples, (n, n_samples)))

    @property
    def n(self) -> int:
        return self.seeds.shape[0]


Cap = float | FloatArray | None
"""A chattering level: a bound (N m per step), or per held-out sample (J,) the values whose
mean over the drawn samples is the bound (a level measured on the same held-out samples, the
proposed law's configured chattering, is resampled with them), or None (no bound)."""
TOLERANCE = 1e-9
"""Relative slack of ``within the level`` (a point whose chattering is the level itself stays
within it whatever the order of the sums)."""


def _means(c: Candidates, cap_nm: Cap, weights: FloatArray) -> FloatArray:
    """(K, P, n) mean RMSE of every point under sample weights (n, J) (each row sums to 1),
    inf where the point is not eligible or not within the level."""
    rmse = np.where(c.eligible[..., None], c.rmse, 0.0)
    chat = np.where(c.eligible[..., None], c.chattering, 0.0)
    mean_rmse = np.tensordot(rmse, weights, axes=([2], [1]))
    ok = np.broadcast_to(c.eligible[..., None], mean_rmse.shape)
    if cap_nm is not None:
        cap = np.asarray(cap_nm, dtype=float)
        bound = weights @ cap if cap.ndim == 1 else np.full(weights.shape[0], float(cap))
        ok = ok & (np.tensordot(chat, weights, axes=([2], [1]))
                   <= bound * (1.0 + TOLERANCE))
    return np.where(ok, mean_rmse, np.inf)


def _best(c: Candidates, cap_nm: Cap, weights: FloatArray) -> FloatArray:
    """(K, n) best RMSE per seed under sample weights (n, J)."""
    return _means(c, cap_nm, weights).min(axis=1, initial=np.inf)


def _all(c: Candidates) -> FloatArray:
    return np.full((1, c.samples), 1.0 / c.samples)


def best_per_seed(c: Candidates, cap_nm: Cap) -> FloatArray:
    """(K,) each seed's best held-out RMSE on all J samples (inf: no point within the level)."""
    return _best(c, cap_nm, _all(c))[:, 0]


def best_points(c: Candidates, cap_nm: Cap) -> np.ndarray:
    """(K,) the position p of each seed's best point on all J samples (-1: none)."""
    means = _means(c, cap_nm, _all(c))[:, :, 0]
    if means.shape[1] == 0:
        return np.full(c.seeds, -1)
    return np.where(np.isfinite(means.min(axis=1)), means.argmin(axis=1), -1)


def estimate(c: Candidates, cap_nm: Cap) -> float:
    """The median over seeds of :func:`best_per_seed` (inf if most seeds have no point)."""
    return float(np.median(best_per_seed(c, cap_nm)))


def replicates(c: Candidates, cap_nm: Cap, draws: Draws) -> FloatArray:
    """(B,) the statistic of :func:`estimate` on each bootstrap replicate."""
    if draws.seeds.shape[1] != c.seeds or draws.samples.shape[1] != c.samples:
        raise ValueError(f'draws of {draws.seeds.shape[1]} seeds x {draws.samples.shape[1]} '
                         f'samples for data of {c.seeds} x {c.samples}')
    out = np.empty(draws.n)
    for start in range(0, draws.n, CHUNK):
        rows = slice(start, min(start + CHUNK, draws.n))
        picked = draws.samples[rows]
        weights = np.zeros((picked.shape[0], c.samples))
        np.add.at(weights, (np.arange(picked.shape[0])[:, None], picked), 1.0 / c.samples)
        best = _best(c, cap_nm, weights)  # (K, n)
        seeds = draws.seeds[rows]  # (n, K)
        out[rows] = np.median(best[seeds, np.arange(seeds.shape[0])[:, None]], axis=1)
    return out


def _divide(a: FloatArray | float, b: FloatArray | float) -> FloatArray:
    """a / b of positive values that may be inf: inf / inf is NaN (no ratio), x / inf is 0."""
    with np.errstate(divide='ignore', invalid='ignore'):
        return np.asarray(np.divide(a, b), dtype=float)


def ratio_replicates(a: FloatArray, b: FloatArray) -> FloatArray:
    """Replicates of a ratio from the two variants' replicates on the same draws."""
    return _divide(a, b)


@dataclass(frozen=True)
class Interval:
    """A value and its interval; inf where a variant had no point within a level, NaN where
    neither had one (no ratio)."""

    value: float
    low: float
    high: float
    confidence: float = CONFIDENCE

    @property
    def defined(self) -> bool:
        return not (math.isnan(self.value) or math.isnan(self.low) or math.isnan(self.high))


def interval(value: float, reps: FloatArray, confidence: float = CONFIDENCE) -> Interval:
    """``value`` with the percentile interval of ``reps`` (module docstring); NaN bounds if
    any replicate is NaN (a ratio undefined on part of the replicates is not bounded)."""
    reps = np.asarray(reps, dtype=float)
    if reps.size == 0 or np.any(np.isnan(reps)):
        return Interval(float(value), math.nan, math.nan, confidence)
    lo, hi = np.quantile(reps, [(1 - confidence) / 2, (1 + confidence) / 2],
                         method='inverted_cdf')
    return Interval(float(value), float(lo), float(hi), confidence)


def ratio(a: Candidates, b: Candidates, cap_nm: Cap, draws: Draws,
          confidence: float = CONFIDENCE) -> Interval:
    """The ratio of ``a``'s statistic to ``b``'s at one level, with its interval."""
    value = float(_divide(estimate(a, cap_nm), estimate(b, cap_nm)))
    reps = ratio_replicates(replicates(a, cap_nm, draws), replicates(b, cap_nm, draws))
    return interval(value, reps, confidence)


def seed_coverage(n_seeds: int) -> float:
    """Probability that the range of ``n_seeds`` independent values covers the median of their
    distribution: 1 - 2^(1-K) (module docstring; 0 for one seed)."""
    return 1.0 - 2.0 ** (1 - n_seeds)
