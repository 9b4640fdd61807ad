"""Computed-torque PD with the observer term: the baseline the proposed law is measured against.

Not in the paper. An audit asked what the proposed law's accuracy owes to its observer: this
law gives a plain computed-torque PD the same observer term (tau_ob = -V^+ y3_hat = psi_hat),

    v   = qdd_d - kd e_dot - kp e                                            (rad/s^2)
    tau = V^+ (v - H) + psi_hat = M_c v + C_c qd + G_c + psi_hat              (N m)

so that, with y3_hat = y3, the error obeys ``e'' + kd e' + kp e = 0`` on every joint.

Default gains: kp = 900 1/s^2, kd = 60 1/s, a critically damped double pole at -30 rad/s
(bandwidth well below the 1 kHz sampling rate, ``kd h = 0.06``); chosen once from that rule,
not tuned to the comparison. The ``ablation`` study of ``fara study`` also runs it stiffer.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from fara_common.limits import GAIN_MAX, POSITION_GAIN_MAX
from fara_common.mathutil import FloatArray
from fara_common.parameters import check_fields, param
from fara_controller.laws.base import LawOutput


@dataclass(frozen=True)
class CtcGains:
    """kp (1/s^2) and kd (1/s) of the PD; defaults: double pole at -30 rad/s."""

    kp: float = param(
        900.0, 'CTC position gain kp', unit='1/s^2', gt=0.0, high=POSITION_GAIN_MAX
    )
    kd: float = param(60.0, 'CTC velocity gain kd', unit='1/s', gt=0.0, high=GAIN_MAX)

    def __post_init__(self) -> None:
        check_fields(self)


class CtcLaw:
    """Computed-torque PD (uses the observer)."""

    name: ClassVar[str] = 'ctc'
    uses_observer: ClassVar[bool] = True

    def __init__(self, gains: CtcGains | None = None) -> None:
        self.gains = gains or CtcGains()

    def command(self, e: FloatArray, e_dot: FloatArray, qdd_ref: FloatArray) -> LawOutput:
        """Acceleration command (rad/s^2); ``s`` reports the PD's ``e_dot + (kp/kd) e``
        (rad/s), the sliding variable of the same pole pair, for the studies' reaching figures."""
        g = self.gains
        v = qdd_ref - g.kd * e_dot - g.kp * e
        s = e_dot + (g.kp / g.kd) * e
        return LawOutput(v, s, np.zeros_like(e, dtype=bool))
