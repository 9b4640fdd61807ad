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

from fara_common.compiled import kernel
from fara_common.limits import GAIN_MAX, POSITION_GAIN_MAX
from fara_common.parameters import check_fields, param
from fara_controller.laws.law_kernel import LAW_SIGNATURE, LawSpec


@dataclass(frozen=True)
class CtcGains:
    """kp (1/s^2) and kd (1/s) of the PD; defaults: double pole at -30 rad/s."""

    kp: float = param(
        900.0, 'CTC position gain kp', unit='1/s^2', gt=0.0, high=POSITION_GAIN_MAX
    )
    kd: float = param(60.0, 'CTC velocity gain kd', unit='1/s', gt=0.0, high=GAIN_MAX)

    def __post_init__(self) -> None:
        check_fields(self)


KP, KD = range(2)
"""Positions of the gains in the kernel's ``gains`` array (the fields of CtcGains)."""


@kernel(signature=LAW_SIGNATURE)
def command(g, e, e_dot, qdd_ref, v, s) -> int:
    """``v = qdd_d - kd e_dot - kp e``; ``s`` reports the PD's ``e_dot + (kp/kd) e`` (rad/s),
    the sliding variable of the same pole pair, for the studies' reaching figures; no guard."""
    kp, kd = g[KP], g[KD]
    for j in range(e.shape[0]):
        v[j] = qdd_ref[j] - kd * e_dot[j] - kp * e[j]
        s[j] = e_dot[j] + (kp / kd) * e[j]
    return 0


LAW = LawSpec(
    name='ctc', label='PD',
    summary='computed-torque PD with the observer term, not in the paper: what the observer '
    'alone gives',
    uses_observer=True, gains=CtcGains, command=command,
    gains_source='not in the paper: the computed-torque PD baseline (laws/ctc.py)',
    colour='tab:purple', linestyle='-.', marker='v', order=3,
    ablation={'stiff': {'kp': 2.5e5, 'kd': 1e3}},
)
"""Computed-torque PD (uses the observer)."""
