"""The proposed law (HTCA): FxSTSS (eq 13) + FxPRRL + observer term (eq 17).

As implemented, per joint, with ``e = q - q_d``, ``e_dot = qd - qd_d``:

    Y      = psi1 sig(e)^mu1 + e_dot                                         (rad/s)
    s      = e + kappa1^(-1/rho1) sig(Y)^(1/rho1)                            (eq 13, rad)
    v      = qdd_d - psi1 mu1 |e|^(mu1-1) e_dot                              (tau_eq, part 1)
                   - rho1 kappa1^(1/rho1) max(|Y|, eps)^(1-1/rho1) e_dot     (tau_eq, part 2)
                   - kappa2 (1 + psi2^2 |s|^(2(1-rho2))) sig(s)^rho2         (tau_r, FxPRRL)
    tau    = M_c v + C_c qd + G_c + psi_hat                                  (eq 17, V^+ = M_c)

where ``psi_hat = -M_c y3_hat`` (N m) is the observer's estimate, so that the last term is
eq 17's ``tau_ob = -V^+ y3_hat`` (added in :mod:`fara_controller.laws.tracking`).

On ``s = 0``: ``sig(Y)^(1/rho1) = -kappa1^(1/rho1) e``, so ``Y = -kappa1 sig(e)^rho1`` and
``e_dot = -psi1 sig(e)^mu1 - kappa1 sig(e)^rho1``, which is eq 14 with signed powers (fixed-time
by Lemma 2, ``T < 1/(psi1 (mu1-1)) + 1/(kappa1 (1-rho1))``).

Deviations from the printed paper, and why:

1. Eq 13 prints ``1/kappa1^rho1``; eq 15-17 use ``kappa1^(1/rho1)``. Only ``kappa1^(-1/rho1)``
   makes s = 0 equivalent to eq 14, so that is used.
2. Eq 13-14 write ``|e|^mu1`` and ``|e|^rho1``. Unsigned powers make eq 14 drive negative errors
   away from zero; signed powers ``sig(.)`` are used where the sign matters.
3. Eq 16-17 write ``[e]^(mu1-1)``. The time derivative of ``sig(e)^mu1`` is
   ``mu1 |e|^(mu1-1) e_dot`` (unsigned), which is used.
4. Singularity guard. The factor ``|Y|^(1-1/rho1) e_dot`` of tau_eq is singular when ``Y -> 0``
   with ``e_dot != 0`` (Remark 1 covers only ``e = 0``). ``|Y|`` is replaced by
   ``max(|Y|, epsilon)``; each step where that changes the value is counted (``guard_active``).
   At 1 kHz this factor is a velocity gain ``rho1 kappa1^(1/rho1) eps^(1-1/rho1)`` on e_dot, and
   explicit sampling is stable only while that gain is below about ``2/h``: epsilon is a
   parameter and its default sits on the stable side (K h ~ 1.09, see 5).
5. FxPRRL scaling. With ``F(Y) = |Y|^(1/rho1-1) / (rho1 kappa1^(1/rho1)) >= 0`` and the
   command above, eq 16 gives (continuous time, observer error y3_tilde)

       s_dot = (1 - (|Y| / max(|Y|, eps))^(1/rho1-1)) e_dot
               - F(Y) (kappa2 (1 + psi2^2 |s|^(2(1-rho2))) sig(s)^rho2 + y3_tilde),

   not eq 18: the printed tau_r lacks the factor 1/F(Y). Multiplying tau_r by 1/F(Y) (to make
   eq 18 exact) makes the gain unbounded as ``Y -> 0`` and diverges within milliseconds at
   1 kHz, so the printed tau_r is kept, and eq 27's reaching-time bound does not follow.
   While the guard is inactive the first term vanishes and ``s s_dot <= 0`` (up to the
   observer error). While it is active (``|Y| < eps``) the first term is a fraction of e_dot
   with no sign relation to s, so ``s s_dot <= 0`` does NOT hold, and sampling adds to that.
   Measured (``fara study settling``, docs/paper.md): after the reaching phase the guard is
   active on every step of the RMSE window and |s| grows from one step to the next on about
   half of them. What acts in steady state is the guarded term, a fixed velocity gain
   ``K = rho1 kappa1^(1/rho1) eps^(1-1/rho1)`` (~1.09e3 1/s for Table 2 and eps = 2e-4, i.e.
   ``K h ~ 1.09`` at 1 kHz: a near-deadbeat discrete velocity loop); the accuracy is set by
   epsilon and h, neither of them a paper parameter (``fara study epsilon``).
6. ``V^+ = M_c`` (the nominal inertia matrix), as V is square and invertible.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import copysign
from typing import ClassVar, NamedTuple

import numpy as np

from fara_common.limits import GAIN_MAX
from fara_common.mathutil import FloatArray, sig
from fara_common.parameters import check_fields, param
from fara_controller.laws.base import LawOutput


class ProposedTerms(NamedTuple):
    """Per joint: Y (rad/s), s (rad), the guard flag and the three terms of the command
    (rad/s^2): ``a`` = psi1 mu1 |e|^(mu1-1) e_dot, ``b`` = the guarded
    rho1 kappa1^(1/rho1) max(|Y|, eps)^(1-1/rho1) e_dot, ``r`` = the FxPRRL."""

    y: FloatArray
    s: FloatArray
    guard: FloatArray
    a: FloatArray
    b: FloatArray
    r: FloatArray


@dataclass(frozen=True)
class ProposedGains:
    """Gains of the FxSTSS (psi1, kappa1, mu1, rho1), the FxPRRL (psi2, kappa2, rho2) and the
    singularity guard epsilon (rad/s). Defaults: Table 2."""

    psi1: float = param(
        0.2, 'FxSTSS gain psi1 of eq 13', unit='rad^(1-mu1)/s', gt=0.0, high=GAIN_MAX
    )
    kappa1: float = param(
        3.0, 'FxSTSS gain kappa1 of eq 13', unit='rad^(1-rho1)/s', gt=0.0, high=GAIN_MAX
    )
    mu1: float = param(1.4, 'FxSTSS exponent mu1 of eq 13', gt=1.0, high=3.0)
    rho1: float = param(0.6, 'FxSTSS exponent rho1 of eq 13', gt=0.5, lt=1.0)
    psi2: float = param(10.0, 'FxPRRL gain psi2 of eq 17', unit='rad^(rho2-1)', gt=0.0,
                        high=GAIN_MAX)
    kappa2: float = param(
        40.0, 'FxPRRL gain kappa2 of eq 17', unit='rad^(1-rho2)/s^2', gt=0.0, high=GAIN_MAX
    )
    rho2: float = param(0.6, 'FxPRRL exponent rho2 of eq 17', gt=0.0, lt=1.0)
    epsilon: float = param(
        2e-4,
        'singularity guard of tau_eq: |Y| is replaced by max(|Y|, epsilon)',
        unit='rad/s',
        low=1e-9,
        high=1.0,
    )

    def __post_init__(self) -> None:
        check_fields(self)


class ProposedLaw:
    """The proposed fixed-time law of eq 17 (uses the observer)."""

    name: ClassVar[str] = 'proposed'
    uses_observer: ClassVar[bool] = True

    def __init__(self, gains: ProposedGains | None = None) -> None:
        self.gains = g = gains or ProposedGains()
        # Constants of the step, computed once (the step runs at 1 kHz).
        self._k1_pow = g.kappa1 ** (1.0 / g.rho1)
        self._k1_inv_pow = g.kappa1 ** (-1.0 / g.rho1)
        self._inv_rho1 = 1.0 / g.rho1
        self._c_a = g.psi1 * g.mu1
        self._c_b = g.rho1 * self._k1_pow
        self._exp_b = 1.0 - 1.0 / g.rho1
        self._psi2_sq = g.psi2**2
        self._exp_r = 2.0 * (1.0 - g.rho2)

    def surface(self, e: FloatArray, e_dot: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``(Y, s)`` of eq 13 (rad/s, rad)."""
        g = self.gains
        y = g.psi1 * sig(e, g.mu1) + e_dot
        return y, e + self._k1_inv_pow * sig(y, self._inv_rho1)

    def terms(self, e: FloatArray, e_dot: FloatArray) -> ProposedTerms:
        """The surface and the three terms of eq 17's acceleration command, separately; the
        command is ``qdd_d - a - b - r``. The studies use it to say which term acts."""
        g = self.gains
        y, s = self.surface(e, e_dot)
        abs_y = np.abs(y)
        guard = abs_y < g.epsilon
        a = self._c_a * np.abs(e) ** (g.mu1 - 1.0) * e_dot
        b = self._c_b * np.maximum(abs_y, g.epsilon) ** self._exp_b * e_dot
        abs_s = np.abs(s)
        r = g.kappa2 * (1.0 + self._psi2_sq * abs_s**self._exp_r) * np.copysign(abs_s**g.rho2, s)
        return ProposedTerms(y, s, guard, a, b, r)

    def command(self, e: FloatArray, e_dot: FloatArray, qdd_ref: FloatArray) -> LawOutput:
        """Acceleration command (rad/s^2) of eq 17; see the module docstring.

        The same expressions as :meth:`terms`, evaluated joint by joint on Python floats: at
        1 kHz a NumPy call on a 3-vector costs 0.3-1.2 us (a fractional power the most), a
        float operation ~0.05 us, so this is ~4x cheaper. Arrays of another shape, and values
        whose powers overflow a float, go through :meth:`terms`; a test keeps both equal.
        """
        if np.shape(e) != (3,):
            return self._vector_command(e, e_dot, qdd_ref)
        g = self.gains
        psi1, mu1, eps, k1_inv = g.psi1, g.mu1, g.epsilon, self._k1_inv_pow
        inv_rho1, mu1m1, c_a, c_b, exp_b = (self._inv_rho1, g.mu1 - 1.0, self._c_a, self._c_b,
                                            self._exp_b)
        kappa2, psi2_sq, exp_r, rho2 = g.kappa2, self._psi2_sq, self._exp_r, g.rho2
        v, s_out, guard = [], [], []
        try:
            for ej, edj, qdd in zip(e.tolist(), e_dot.tolist(), qdd_ref.tolist()):
                ae = abs(ej)
                y = psi1 * copysign(ae**mu1, ej) + edj
                ay = abs(y)
                sj = ej + k1_inv * copysign(ay**inv_rho1, y)
                a = c_a * ae**mu1m1 * edj
                b = c_b * (ay if ay >= eps else eps) ** exp_b * edj
                asj = abs(sj)
                r = kappa2 * (1.0 + psi2_sq * asj**exp_r) * copysign(asj**rho2, sj)
                v.append(qdd - a - b - r)
                s_out.append(sj)
                guard.append(ay < eps)
        except (OverflowError, ValueError):
            return self._vector_command(e, e_dot, qdd_ref)
        return LawOutput(np.array(v), np.array(s_out), np.array(guard))

    def _vector_command(self, e: FloatArray, e_dot: FloatArray, qdd_ref: FloatArray
                        ) -> LawOutput:
        with np.errstate(over='ignore', invalid='ignore'):
            t = self.terms(e, e_dot)
            return LawOutput(qdd_ref - t.a - t.b - t.r, t.s, t.guard)
