"""Conventional sliding-mode control, eq 29 (printed consistently; no observer).

    s   = e_dot + psi3 e                                                     (rad/s)
    v   = qdd_d - psi3 e_dot - (kappa3 s + kappa4 sign(s))                   (rad/s^2)
    tau = V^-1 (v - H) = M_c v + C_c qd + G_c

(eq 29 writes ``tau = V^-1 (tau_eq + tau_r)`` with ``tau_eq = qdd_d - H - psi3 e_dot``.)
The paper gives no SMC gains; see config/controller.yaml for the chosen ones and why.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from fara_common.limits import GAIN_MAX
from fara_common.mathutil import FloatArray
from fara_common.parameters import check_fields, param
from fara_controller.laws.base import LawOutput


@dataclass(frozen=True)
class SmcGains:
    """psi3 (1/s), kappa3 (1/s), kappa4 (switching gain, rad/s^2)."""

    psi3: float = param(10.0, 'SMC surface slope psi3 of eq 29', unit='1/s', gt=0.0,
                        high=GAIN_MAX)
    kappa3: float = param(
        10.0, 'SMC proportional reaching gain kappa3 of eq 29', unit='1/s', gt=0.0,
        high=GAIN_MAX,
    )
    kappa4: float = param(
        10.0, 'SMC switching gain kappa4 of eq 29 (same as nftsmc.kappa6)',
        unit='rad/s^2', gt=0.0, high=GAIN_MAX,
    )

    def __post_init__(self) -> None:
        check_fields(self)


class SmcLaw:
    """Eq 29."""

    name: ClassVar[str] = 'smc'
    uses_observer: ClassVar[bool] = False

    def __init__(self, gains: SmcGains | None = None) -> None:
        self.gains = gains or SmcGains()

    def command(self, e: FloatArray, e_dot: FloatArray, qdd_ref: FloatArray) -> LawOutput:
        """Acceleration command (rad/s^2) of eq 29."""
        g = self.gains
        s = e_dot + g.psi3 * e
        v = qdd_ref - g.psi3 * e_dot - (g.kappa3 * s + g.kappa4 * np.sign(s))
        return LawOutput(v, s, np.zeros_like(s, dtype=bool))
