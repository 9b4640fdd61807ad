"""Conventional sliding-mode control, eq 29 (printed consistently; no observer).

    s   = e_dot + psi3 e                                                     (rad/s)
    v   = qdd_d - psi3 e_dot - (kappa3 s + kappa4 sign(s))                   (rad/s^2)
    tau = V^-1 (v - H) = M_c v + C_c qd + G_c

(eq 29 writes ``tau = V^-1 (tau_eq + tau_r)`` with ``tau_eq = qdd_d - H - psi3 e_dot``.)
The paper gives no SMC gains; see config/controller.yaml for the chosen ones and why.
"""

from __future__ import annotations

from dataclasses import dataclass

from fara_common.compiled import kernel
from fara_common.kernel_math import sign
from fara_common.limits import GAIN_MAX
from fara_common.parameters import check_fields, param
from fara_controller.laws.law_kernel import LAW_SIGNATURE, LawSpec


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


PSI3, KAPPA3, KAPPA4 = range(3)
"""Positions of the gains in the kernel's ``gains`` array (the fields of SmcGains)."""


@kernel(signature=LAW_SIGNATURE)
def command(g, e, e_dot, qdd_ref, v, s) -> int:
    """Eq 29: ``s = e_dot + psi3 e``, ``v = qdd_d - psi3 e_dot - (kappa3 s + kappa4 sign(s))``;
    no guard (returns 0)."""
    psi3, kappa3, kappa4 = g[PSI3], g[KAPPA3], g[KAPPA4]
    for j in range(e.shape[0]):
        s_j = e_dot[j] + psi3 * e[j]
        v[j] = qdd_ref[j] - psi3 * e_dot[j] - (kappa3 * s_j + kappa4 * sign(s_j))
        s[j] = s_j
    return 0


LAW = LawSpec(
    name='smc', label='SMC',
    summary='conventional sliding-mode control, eq 29, without the observer',
    uses_observer=False, gains=SmcGains, command=command,
    gains_source='the paper gives none, see docs/paper.md "Baseline gains"',
    colour='tab:red', linestyle='-', marker='s', order=1,
    paper_rmse_rad=(6e-4, 1.8e-3, 4.5e-3),
)
"""Eq 29 (no observer)."""
