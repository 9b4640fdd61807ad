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
from math import copysign
from typing import ClassVar

import numpy as np

from fara_common.errors import DomainError
from fara_common.limits import GAIN_MAX
from fara_common.mathutil import FloatArray, sig
from fara_common.parameters import check_fields, param
from fara_controller.laws.base import LawOutput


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


class NftsmcLaw:
    """The NFTSMC baseline (standard reading of eq 30)."""

    name: ClassVar[str] = 'nftsmc'
    uses_observer: ClassVar[bool] = False

    def __init__(self, gains: NftsmcGains | None = None) -> None:
        self.gains = g = gains or NftsmcGains()
        self._r = g.q / g.p

    def command(self, e: FloatArray, e_dot: FloatArray, qdd_ref: FloatArray) -> LawOutput:
        """Acceleration command (rad/s^2), joint by joint on floats for a 3-vector (the 1 kHz
        path; NumPy calls on 3-vectors cost more than the arithmetic). Other shapes, and
        powers that overflow a float, take :meth:`vector_command`: the same expressions, which
        a test keeps equal to rounding (NumPy's vectorised power may round the last bit
        differently; the 30 s Table 3 RMSEs agree to 15 digits)."""
        if np.shape(e) != (3,):
            return self.vector_command(e, e_dot, qdd_ref)
        g, r = self.gains, self._r
        psi4, kappa5, kappa6, r_eq, den = g.psi4, g.kappa5, g.kappa6, 2.0 - r, g.psi4 * r
        v, s_out = [], []
        try:
            for ej, edj, qdd in zip(e.tolist(), e_dot.tolist(), qdd_ref.tolist()):
                aed = abs(edj)
                sj = ej + psi4 * copysign(aed**r, edj)
                v.append(qdd - copysign(aed**r_eq, edj) / den
                         - (kappa5 * sj + kappa6 * ((sj > 0.0) - (sj < 0.0))))
                s_out.append(sj)
        except OverflowError:
            return self.vector_command(e, e_dot, qdd_ref)
        return LawOutput(np.array(v), np.array(s_out), np.zeros(3, dtype=bool))

    def vector_command(self, e: FloatArray, e_dot: FloatArray, qdd_ref: FloatArray
                       ) -> LawOutput:
        """The command of the module docstring on arrays of any shape."""
        g, r = self.gains, self._r
        with np.errstate(over='ignore', invalid='ignore'):
            s = e + g.psi4 * sig(e_dot, r)
            v = (qdd_ref - sig(e_dot, 2.0 - r) / (g.psi4 * r)
                 - (g.kappa5 * s + g.kappa6 * np.sign(s)))
        return LawOutput(v, s, np.zeros_like(s, dtype=bool))
