"""Metrics of one study run, from its :class:`RunRecord` (plain NumPy, no ROS import).

Every quantity is per joint. The tracking error is on the true state: ``e = q - q_d`` (rad),
``e_dot = qd - qd_d`` (rad/s). The window is the RMSE window of eq 31, ``[2 s, end]``.

- ``rmse_rad`` (eq 31), ``max_abs_error_rad``; ``chattering_nm``: mean ``|tau_k - tau_(k-1)|``
  over the window (N m per step); ``converged``: every step finite and ``max |e| <= 1e-3 rad``
  over the last second.
- ``settling_time_s[tol]``: the time after which ``|e| <= tol`` for good (null: not settled
  at least one second before the end).
- ``s``: the law's own sliding variable on the true error. ``reaching_time_s``: the first time
  ``|s| <= 1e-3 |s(0)|`` (the surface reached to a thousandth of the initial distance).
- For the proposed law: eq 27's reaching-time prediction from ``s(0)`` and its bound
  ``T_max = pi / (2 kappa2 psi2 (1 - rho2))``; eq 14's settling time from ``e(0)`` to each
  tolerance (the time the sliding motion alone needs) and the paper's fixed-time bound
  ``T_max = 1/(psi1 (mu1-1)) + 1/(kappa1 (1-rho1))``; in the window, how often the guard is
  active, how often ``|s|`` grows from one step to the next, and the mean magnitude of each term
  of the command (``a``: psi1 mu1 term, ``b``: guarded term, ``r``: FxPRRL).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from fara_analysis import metrics
from fara_common.mathutil import FloatArray
from fara_controller.laws import Law, proposed
from fara_controller.laws.proposed import ProposedGains
from fara_studies.closed_loop import RunRecord

WINDOW_START_S = 2.0
TOLERANCES_RAD = (1e-3, 1e-4, 1e-5)
CONVERGED_RAD = 1e-3
REACHED_FRACTION = 1e-3


def tol_key(tol: float) -> str:
    """``'0.001'``, ``'0.0001'``, ``'1e-05'``: the JSON keys of the tolerances."""
    return repr(tol)


def eq14_time_s(e0: float, tol: float, g: ProposedGains, n: int = 4001) -> float:
    """Time eq 14 (``e' = -psi1 sig(e)^mu1 - kappa1 sig(e)^rho1``) needs from ``|e0|`` down to
    ``tol``: ``int_tol^|e0| de / (psi1 e^mu1 + kappa1 e^rho1)`` (0 if ``|e0| <= tol``), by the
    trapezoid rule on a logarithmic grid (relative error < 1e-6)."""
    e0 = abs(e0)
    if e0 <= tol:
        return 0.0
    u = np.linspace(math.log(tol), math.log(e0), n)
    e = np.exp(u)
    f = e / (g.psi1 * e**g.mu1 + g.kappa1 * e**g.rho1)  # de = e du
    return float(np.trapezoid(f, u))


def eq27_time_s(s0: float, g: ProposedGains) -> float:
    """Eq 27: ``arctan(psi2 |s0|^(1-rho2)) / (kappa2 psi2 (1-rho2))`` (s)."""
    return math.atan(g.psi2 * abs(s0) ** (1 - g.rho2)) / (g.kappa2 * g.psi2 * (1 - g.rho2))


def paper_t_max_s(g: ProposedGains) -> tuple[float, float]:
    """(eq 14 / Lemma 2 bound, eq 27 bound) in s."""
    return (1 / (g.psi1 * (g.mu1 - 1)) + 1 / (g.kappa1 * (1 - g.rho1)),
            math.pi / (2 * g.kappa2 * g.psi2 * (1 - g.rho2)))


def _first_below(t: FloatArray, x: FloatArray, level: FloatArray) -> list[float | None]:
    out: list[float | None] = []
    for j in range(x.shape[1]):
        idx = np.flatnonzero(x[:, j] <= level[j])
        out.append(float(t[idx[0]]) if idx.size else None)
    return out


def _nan_to_none(values: FloatArray) -> list[float | None]:
    return [None if not math.isfinite(v) else float(v) for v in values]


def run_metrics(record: RunRecord, law: Law, dt_s: float) -> dict[str, Any]:
    """The metrics of the module docstring for one run of ``law``."""
    t = record.t_s
    err = record.q_rad - record.q_ref_rad
    err_dot = record.qd_rad_s - record.qd_ref_rad_s
    win = metrics.window_mask(t, WINDOW_START_S)
    finite = bool(np.isfinite(err).all() and np.isfinite(record.tau_nm).all())
    last = t >= t[-1] - 1.0
    dtau = np.abs(np.diff(record.tau_nm, axis=0))
    out: dict[str, Any] = {
        'rmse_rad': metrics.rmse(t, err, WINDOW_START_S).tolist(),
        'max_abs_error_rad': metrics.max_abs_after(t, err, WINDOW_START_S).tolist(),
        'chattering_nm': dtau[win[1:]].mean(axis=0).tolist(),
        'max_abs_tau_nm': metrics.max_abs(record.tau_nm).tolist(),
        'saturated_fraction': record.saturated.mean(axis=0).tolist(),
        'non_finite_steps': record.non_finite_steps,
        'converged': finite and bool(np.abs(err[last]).max() <= CONVERGED_RAD),
        'settling_time_s': {
            tol_key(tol): _nan_to_none(np.where(st > t[-1] - 1.0, np.nan, st))
            for tol, st in ((tol, metrics.settling_time(t, err, tol)) for tol in TOLERANCES_RAD)
        },
    }
    terms = None
    if law.spec is proposed.LAW:  # its terms hold s too: one pass over the run
        terms = np.empty(err.shape + (6,))
        proposed.terms_rows(law.gain_values, np.ascontiguousarray(err),
                            np.ascontiguousarray(err_dot), terms)
        s = terms[:, :, 1]
    else:
        s = np.asarray(law.command(err, err_dot, np.zeros_like(err)).s, dtype=float)
    s0 = np.abs(s[0])
    out['reaching_time_s'] = _first_below(t, np.abs(s), REACHED_FRACTION * s0)
    grows = np.abs(s[1:]) > np.abs(s[:-1])
    out['s_growth_fraction_window'] = grows[win[1:]].mean(axis=0).tolist()
    out['guard_active_fraction'] = record.guard_active.mean(axis=0).tolist()
    out['guard_active_fraction_window'] = record.guard_active[win].mean(axis=0).tolist()
    if terms is not None:
        g = law.gains
        mags = np.abs(np.moveaxis(terms[win][..., 3:], -1, 0))  # a, b, r: (3, K, joints)
        out['term_mean_abs_rad_s2'] = {
            name: mags[i].mean(axis=0).tolist() for i, name in enumerate(('a', 'b', 'r'))}
        out['guarded_term_largest_fraction'] = (mags.argmax(axis=0) == 1).mean(axis=0).tolist()
        t14, t27 = paper_t_max_s(g)
        out['eq27_reaching_time_s'] = [eq27_time_s(v, g) for v in s0]
        out['eq27_t_max_s'] = t27
        out['eq14_settling_time_s'] = {
            tol_key(tol): [eq14_time_s(e0, tol, g) for e0 in err[0]] for tol in TOLERANCES_RAD
        }
        out['paper_t_max_s'] = t14
        out['guard_velocity_gain_h'] = float(
            g.rho1 * g.kappa1 ** (1 / g.rho1) * g.epsilon ** (1 - 1 / g.rho1) * dt_s)
    return out
