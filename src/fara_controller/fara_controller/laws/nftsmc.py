"""Nonsingular fast terminal sliding-mode control: the baseline of eq 30 (no observer).

Eq 30 is garbled in print: its surface ``e + psi4 (1 + e^2)^(q/p) arctan(e) e_dot^(q/p)`` and
its tau_eq (with ``e_dot^((2-q)/p)``) do not belong together, the surface makes s = 0 hold for
e = 0 whatever e_dot is, and ref [40] could not be found. This module implements the standard
nonsingular terminal sliding surface with the printed parameters (q, p odd, 1 < q/p < 2) and
the printed reaching law:

    s   = e + psi4 sig(e_dot)^(q/p)                                          (rad)
    v   = qdd_d - (p / (q psi4)) sig(e_dot)^(2 - q/p) - (kappa5 s + kappa6 sign(s))
    tau = V^-1 (v - H) = M_c v + C_c qd + G_c

Substituting: ``s_dot = psi4 (q/p) |e_dot|^(q/p - 1) (-(kappa5 s + kappa6 sign(s)) - y3_tilde)``;
``2 - q/p`` in (0, 1) keeps v finite at ``e_dot = 0`` (nonsingular), and on s = 0,
``e_dot = -sig(e / psi4)^(p/q)`` converges in finite time. The gains are not given in the
paper either; kappa6 equals SMC's kappa4 ("the same switching gain").
"""

from __future__ import annotations

from dataclasses import dataclass

from fara_common.compiled import kernel
from fara_common.errors import DomainError
from fara_common.kernel_math import sig, sign
from fara_common.limits import GAIN_MAX
from fara_common.parameters import check_fields, param
from fara_controller.laws.law_kernel import LAW_SIGNATURE, Deviation, LawSpec


@dataclass(frozen=True)
class NftsmcGains:
    """psi4 (s^(q/p) rad^(1-q/p)), kappa5 (1/s^2), kappa6 (switching gain, rad/s^2), odd q, p."""

    psi4: float = param(
        0.1, 'NFTSMC surface gain psi4 (1/psi4 enters the command)', unit='s^(q/p) rad^(1-q/p)',
        low=1e-6, high=GAIN_MAX,
    )
    kappa5: float = param(
        10.0, 'NFTSMC proportional reaching gain kappa5', unit='1/s^2', gt=0.0, high=GAIN_MAX
    )
    kappa6: float = param(
        10.0, 'NFTSMC switching gain kappa6 (same as smc.kappa4)', unit='rad/s^2', gt=0.0,
        high=GAIN_MAX,
    )
    q: int = param(5, 'NFTSMC exponent numerator q (odd, 1 < q/p < 2)', low=1, high=99)
    p: int = param(3, 'NFTSMC exponent denominator p (odd, 1 < q/p < 2)', low=1, high=99)

    def __post_init__(self) -> None:
        check_fields(self)
        q, p = self.q, self.p
        if q % 2 == 0 or p % 2 == 0:
            raise DomainError(f'q and p must be odd integers, got q={q}, p={p}')
        if not 1.0 < q / p < 2.0:
            raise DomainError(f'q/p must satisfy 1 < q/p < 2, got {q}/{p}')


PSI4, KAPPA5, KAPPA6, Q, P = range(5)
"""Positions of the gains in the kernel's ``gains`` array (the fields of NftsmcGains)."""


@kernel(signature=LAW_SIGNATURE)
def command(g, e, e_dot, qdd_ref, v, s) -> int:
    """The module docstring's reading of eq 30: ``s = e + psi4 sig(e_dot)^(q/p)``,
    ``v = qdd_d - (p / (q psi4)) sig(e_dot)^(2 - q/p) - (kappa5 s + kappa6 sign(s))``; no guard
    (returns 0)."""
    psi4, kappa5, kappa6 = g[PSI4], g[KAPPA5], g[KAPPA6]
    r = g[Q] / g[P]
    for j in range(e.shape[0]):
        s_j = e[j] + psi4 * sig(e_dot[j], r)
        v[j] = (qdd_ref[j] - sig(e_dot[j], 2.0 - r) / (psi4 * r)
                - (kappa5 * s_j + kappa6 * sign(s_j)))
        s[j] = s_j
    return 0


LAW = LawSpec(
    name='nftsmc', label='NFTSMC',
    summary='nonsingular fast terminal sliding-mode control, a reading of eq 30, without the '
    'observer',
    uses_observer=False, gains=NftsmcGains, command=command,
    gains_source='the paper gives none, see docs/paper.md "Baseline gains"',
    colour='tab:blue', linestyle='--', marker='^', order=2,
    paper_rmse_rad=(2.34e-5, 1.473e-4, 7.561e-4),
    deviations=(
        Deviation('eq 30, NFTSMC', 'garbled surface, ref [40] not found',
                  's = e + psi4 sig(e_dot)^(q/p)',
                  'standard nonsingular terminal surface with the printed parameters'),
    ),
)
"""The NFTSMC baseline (standard reading of eq 30; no observer)."""
