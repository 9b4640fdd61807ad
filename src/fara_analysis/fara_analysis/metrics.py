"""Run metrics as plain NumPy functions; shared by the offline loop and the bag analysis.

Every array is shaped ``(K, 3)`` (samples x joints) with times ``t`` in s, shape ``(K,)``.
"""

from __future__ import annotations

import numpy as np

from fara_common.errors import DomainError
from fara_common.mathutil import FloatArray
from fara_controller.laws import LAWS

PAPER_TABLE3_RMSE_RAD: dict[str, tuple[float, float, float]] = {
    name: spec.paper_rmse_rad for name, spec in LAWS.items() if spec.paper_rmse_rad}
"""Table 3 of the paper: RMSE (rad) per joint over t in [2 s, 30 s], of each law that declares
its row."""


TABLE3_WINDOW_S: tuple[float, float | None] = (2.0, None)
"""RMSE window of eq 31 / Table 3: [2 s, end of the run]."""


def window_mask(t: FloatArray, t0: float, t1: float | None = None) -> FloatArray:
    """Boolean mask of the samples with ``t0 <= t <= t1`` (``t1 = None``: to the end)."""
    t = np.asarray(t, dtype=float)
    mask = t >= t0 - 1e-12
    if t1 is not None:
        mask &= t <= t1 + 1e-12
    if not mask.any():
        end = 'end' if t1 is None else f'{t1:g} s'
        raise DomainError(f'no samples in the window [{t0:g} s, {end}]')
    return mask


def window_bounds(t: FloatArray, t0: float, t1: float | None = None) -> list[float]:
    """``[t0, time of the last sample in the window]`` (s): the window as reported by both
    ``fara offline`` and ``fara analyze`` (same samples, same numbers)."""
    t = np.asarray(t, dtype=float)
    return [float(t0), float(t[window_mask(t, t0, t1)][-1])]


def window_text(bounds: tuple[float, float] | list[float]) -> str:
    """A window as every printout and report names it: ``[2 s, 30 s]``."""
    a, b = bounds
    return f'[{a:g} s, {b:g} s]'


PAPER_WINDOW_TEXT = window_text((2.0, 30.0))
"""The window of the paper's Table 3 (eq 31 over t in [2 s, 30 s])."""


def rmse(t: FloatArray, err: FloatArray, t0: float = 2.0, t1: float | None = None) -> FloatArray:
    """Eq 31: ``E_j = sqrt(1/K sum_i e_ij^2)`` over the K samples with t in [t0, t1]."""
    e = np.asarray(err, dtype=float)[window_mask(t, t0, t1)]
    return np.sqrt(np.mean(e**2, axis=0))


def max_abs_after(
    t: FloatArray, err: FloatArray, t0: float = 2.0, t1: float | None = None
) -> FloatArray:
    """Largest ``|e|`` per joint over t in [t0, t1]."""
    return np.max(np.abs(np.asarray(err, dtype=float)[window_mask(t, t0, t1)]), axis=0)


def settling_time(t: FloatArray, err: FloatArray, tol: float) -> FloatArray:
    """First time (s) after which ``|e| <= tol`` for good, per joint; NaN if never."""
    t = np.asarray(t, dtype=float)
    outside = np.abs(np.asarray(err, dtype=float)) > tol
    out = np.full(outside.shape[1], np.nan)
    for j in range(outside.shape[1]):
        idx = np.flatnonzero(outside[:, j])
        if idx.size == 0:
            out[j] = t[0]
        elif idx[-1] + 1 < t.size:
            out[j] = t[idx[-1] + 1]
    return out


def mean_abs_dtau(tau: FloatArray) -> FloatArray:
    """Chattering measure: mean ``|tau_k - tau_(k-1)|`` per joint (N m per step)."""
    tau = np.asarray(tau, dtype=float)
    if tau.shape[0] < 2:
        raise DomainError('need at least two torque samples')
    return np.mean(np.abs(np.diff(tau, axis=0)), axis=0)


def max_abs(x: FloatArray) -> FloatArray:
    """Largest ``|x|`` per joint."""
    return np.max(np.abs(np.asarray(x, dtype=float)), axis=0)


def moving_average(x: FloatArray, n: int) -> FloatArray:
    """Trailing moving average over ``n`` samples (the first ``n-1`` use what exists)."""
    x = np.asarray(x, dtype=float)
    c = np.cumsum(np.vstack([np.zeros((1, x.shape[1])), x]), axis=0)
    k = np.arange(1, x.shape[0] + 1)
    lo = np.maximum(k - n, 0)
    return (c[k] - c[lo]) / (k - lo)[:, None]


def rms_error(
    t: FloatArray, estimate: FloatArray, truth: FloatArray, t0: float = 1.0, smooth_n: int = 1
) -> FloatArray:
    """RMS of ``estimate - truth`` per joint over t >= t0; ``smooth_n > 1`` first averages the
    estimate over that many samples (the observer's sign term chatters by ~xi2 h / 2)."""
    est = np.asarray(estimate, dtype=float)
    if smooth_n > 1:
        est = moving_average(est, smooth_n)
    m = window_mask(t, t0)
    return np.sqrt(np.mean((est[m] - np.asarray(truth, dtype=float)[m]) ** 2, axis=0))


# --- sample timing (bags) -------------------------------------------------------------------
def sample_rate_hz(t: FloatArray) -> float:
    """Mean sample rate (Hz) of the increasing times ``t`` (s): ``(K - 1) / (t_K - t_1)``."""
    t = np.asarray(t, dtype=float)
    if t.size < 2 or t[-1] <= t[0]:
        raise DomainError('need at least two samples at distinct times')
    return float((t.size - 1) / (t[-1] - t[0]))


def max_gap(t: FloatArray) -> float:
    """Largest interval between consecutive samples (s); ``t`` sorted."""
    t = np.asarray(t, dtype=float)
    if t.size < 2:
        raise DomainError('need at least two samples')
    return float(np.max(np.diff(t)))


def missing_samples(t: FloatArray, period: float | None = None) -> int:
    """Samples missing from a stream of nominal ``period`` (s; default the median interval):
    the sum over the intervals of ``round(dt / period) - 1``."""
    d = np.diff(np.asarray(t, dtype=float))
    if d.size == 0:
        return 0
    p = float(np.median(d)) if period is None else period
    if p <= 0:
        raise DomainError('the sample period must be > 0')
    return int(np.sum(np.maximum(np.rint(d / p) - 1, 0)))
