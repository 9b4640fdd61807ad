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

from fara_common.compiled import kernel
from fara_common.limits import GAIN_MAX
from fara_common.parameters import check_fields, param
from fara_controller.laws.law_kernel import LAW_SIGNATURE, Deviation, LawSpec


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


PSI1, KAPPA1, MU1, RHO1, PSI2, KAPPA2, RHO2, EPSILON = range(8)
"""Positions of the gains in the kernel's ``gains`` array (the fields of ProposedGains)."""


@kernel
def joint_terms(g, e: float, e_dot: float) -> tuple[float, float, bool, float, float, float]:
    """One joint's ``(Y, s, guard, a, b, r)`` (module docstring): Y (rad/s), s (rad), whether
    the guard changed the value, and the three terms of the command (rad/s^2): ``a`` =
    psi1 mu1 |e|^(mu1-1) e_dot, ``b`` = the guarded rho1 kappa1^(1/rho1) max(|Y|, eps)^(1-1/rho1)
    e_dot, ``r`` = the FxPRRL; the command is ``qdd_d - a - b - r``."""
    psi1, kappa1, mu1, rho1 = g[PSI1], g[KAPPA1], g[MU1], g[RHO1]
    psi2, kappa2, rho2, eps = g[PSI2], g[KAPPA2], g[RHO2], g[EPSILON]
    ae = abs(e)
    y = psi1 * copysign(ae**mu1, e) + e_dot
    ay = abs(y)
    s = e + kappa1 ** (-1.0 / rho1) * copysign(ay ** (1.0 / rho1), y)
    guard = ay < eps
    a = psi1 * mu1 * ae ** (mu1 - 1.0) * e_dot
    b = rho1 * kappa1 ** (1.0 / rho1) * (ay if ay >= eps else eps) ** (1.0 - 1.0 / rho1) * e_dot
    a_s = abs(s)
    r = kappa2 * (1.0 + psi2 * psi2 * a_s ** (2.0 * (1.0 - rho2))) * copysign(a_s**rho2, s)
    return y, s, guard, a, b, r


@kernel(signature=LAW_SIGNATURE)
def command(g, e, e_dot, qdd_ref, v, s) -> int:
    """Eq 17's acceleration command ``v = qdd_d - a - b - r`` (rad/s^2) and the surface s of
    eq 13 per joint; returns the joints whose guard was active (bit mask)."""
    guard = 0
    for j in range(e.shape[0]):
        _, s_j, guarded, a, b, r = joint_terms(g, e[j], e_dot[j])
        v[j] = qdd_ref[j] - a - b - r
        s[j] = s_j
        if guarded:
            guard |= 1 << j
    return guard


@kernel
def terms_rows(g, e, e_dot, out) -> None:
    """:func:`joint_terms` of every row of ``(rows, joints)`` errors into ``out[rows, joints,
    6]`` (Y, s, guard as 0/1, a, b, r): which term acts, for the studies."""
    for k in range(e.shape[0]):
        for j in range(e.shape[1]):
            y, s, guard, a, b, r = joint_terms(g, e[k, j], e_dot[k, j])
            out[k, j, 0], out[k, j, 1], out[k, j, 2] = y, s, 1.0 if guard else 0.0
            out[k, j, 3], out[k, j, 4], out[k, j, 5] = a, b, r


LAW = LawSpec(
    name='proposed', label='proposed',
    summary="the paper's fixed-time law, eq 13 and 17, with the observer",
    uses_observer=True, gains=ProposedGains, command=command, guarded=True,
    gains_source='Table 2 (epsilon is our singularity guard)',
    colour='tab:green', linestyle='-', marker='o', order=0,
    paper_rmse_rad=(2.74e-6, 7.78e-6, 1.991e-5),
    deviations=(
        Deviation('eq 13, surface', '1/kappa1^rho1', 'kappa1^(-1/rho1)',
                  'only this makes s = 0 equivalent to eq 14'),
        Deviation('eq 13-14', '|e|^mu1, |e|^rho1', 'sig(e)^mu1, sig(e)^rho1',
                  'unsigned powers drive negative errors away from zero'),
        Deviation('eq 16-17', '[e]^(mu1-1)', '|e|^(mu1-1)', 'the derivative of sig(e)^mu1'),
        Deviation('eq 17, tau_eq', '|Y|^(1-1/rho1) e_dot', 'max(|Y|, epsilon)^(1-1/rho1) e_dot',
                  'singular as Y -> 0 with e_dot != 0; the guard is counted'),
        Deviation('eq 17, tau_r', 'FxPRRL as printed', 'kept as printed',
                  'eq 18 misses a factor >= 0; compensating it diverges at 1 kHz'),
    ),
)
"""The proposed fixed-time law of eq 17 (uses the observer)."""
