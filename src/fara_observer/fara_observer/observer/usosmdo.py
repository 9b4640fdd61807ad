"""USOSMDO, the uniform second-order sliding-mode disturbance observer (eq 9).

Model (eq 7-8), per joint, with the nominal model: ``y1 = q``, ``y2 = qd`` and

    y2' = V(y1) tau + H(y1, y2) + y3,   V = M_c^-1,  H = -M_c^-1 (C_c qd + G_c),
    y3 = -M_c^-1 psi   (rad/s^2; psi is the lumped uncertainty torque of eq 3, N m).

Observer, as implemented (``e = y2 - y2_hat``, rad/s):

    y2_hat' = V(y1) tau + H(y1, y2) + y3_hat + xi1 Psi1(e)
    y3_hat' = + xi2 Psi2(e)
    Psi1(e) = sig(e)^(1/2) + gamma sig(e)^(3/2)
    Psi2(e) = 1/2 sign(e) + 2 gamma e + 3/2 gamma^2 sig(e)^2

Deviation from the printed paper: eq 9 prints ``y3_hat' = -xi2 Psi2(e)``. With that sign the
error dynamics are ``e' = -xi1 Psi1(e) + (y3 - y3_hat)``, ``(y3 - y3_hat)' = +xi2 Psi2(e) + y3'``,
which is Lemma 3's system with the wrong sign on Pi2: the estimate diverges (a test shows it
within a fraction of a second). With ``+xi2`` and ``x0 = e``, ``x1 = y3 - y3_hat`` the error
obeys exactly eq 6 of Lemma 3 (``x0' = -xi1 Psi(x0) + x1``, ``x1' = -xi2 Psi_x1(x0) + y3'``),
so it converges in fixed time when (xi1, xi2) lie in Lemma 3's set for ``|y3'| <= d_max``.

Discretisation: explicit Euler over the sample interval ``dt`` (forward from sample k-1 to k)
using the torque actually applied over that interval, which the plant reports as
``JointState.effort`` at sample k. The ``sign(e)`` term makes ``y3_hat`` chatter by about
``xi2 dt / 2`` (rad/s^2) per step; average over a few ms to read its slow error.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from math import sqrt

import numpy as np

from fara_common.limits import OBSERVER_GAIN_MAX
from fara_common.mathutil import FloatArray, as_vector, require_positive, sig
from fara_common.model.robot import N_JOINTS, RobotModel
from fara_common.parameters import check_fields, param


@dataclass(frozen=True)
class ObserverGains:
    """Observer gains of eq 9 (Table 2 defaults)."""

    xi1: float = param(
        3.0, 'USOSMDO gain xi1 of eq 9', unit='(rad/s)^(1/2)/s', gt=0.0, high=OBSERVER_GAIN_MAX
    )
    xi2: float = param(
        40.0, 'USOSMDO gain xi2 of eq 9', unit='rad/s^3', gt=0.0, high=OBSERVER_GAIN_MAX
    )
    gamma: float = param(
        2.0 * math.sqrt(20.0), 'USOSMDO weight gamma of eq 9 (Table 2: 2 sqrt(20))',
        unit='(rad/s)^-1', gt=0.0, high=OBSERVER_GAIN_MAX,
    )

    def __post_init__(self) -> None:
        check_fields(self)


def psi1(e: FloatArray, gamma: float) -> FloatArray:
    """Psi1(e) = sig(e)^(1/2) + gamma sig(e)^(3/2) (eq 9)."""
    return sig(e, 0.5) + gamma * sig(e, 1.5)


def psi2(e: FloatArray, gamma: float) -> FloatArray:
    """Psi2(e) = 1/2 sign(e) + 2 gamma e + 3/2 gamma^2 sig(e)^2 (eq 9)."""
    return 0.5 * np.sign(e) + 2.0 * gamma * e + 1.5 * gamma**2 * sig(e, 2.0)


class Usosmdo:
    """Discrete-time USOSMDO on the nominal model.

    Args:
        model: the nominal model (V = M_c^-1, H of eq 7).
        gains: observer gains.
        y3_hat0: initial disturbance estimate (rad/s^2); zero by default.
        sign: +1 (the correct, Lemma 3 form) or -1 (the paper's printed form, kept only so a
            test can show that it diverges).
    """

    def __init__(
        self,
        model: RobotModel,
        gains: ObserverGains | None = None,
        y3_hat0: FloatArray | float = 0.0,
        sign: float = 1.0,
    ) -> None:
        self.model = model
        self.gains = gains or ObserverGains()
        self._y3_hat0 = as_vector(y3_hat0, N_JOINTS, 'y3_hat0')
        self._sign = float(sign)
        self._two_gamma = 2.0 * self.gains.gamma
        self._c_sq = 1.5 * self.gains.gamma**2
        self.reset()

    def set_gains(self, gains: ObserverGains) -> None:
        """Use ``gains`` from the next :meth:`update` on, keeping the estimate (live
        reconfiguration); refreshes the constants cached from gamma."""
        self.gains = gains
        self._two_gamma = 2.0 * gains.gamma
        self._c_sq = 1.5 * gains.gamma**2

    def reset(self) -> None:
        """Forget every sample; the next :meth:`update` initialises the estimate."""
        self.initialised = False
        self.y2_hat = np.zeros(N_JOINTS)
        self.y3_hat = self._y3_hat0.copy()
        self._q = np.zeros(N_JOINTS)
        self._qd = np.zeros(N_JOINTS)
        self._e = np.zeros(N_JOINTS)

    def update(self, q: FloatArray, qd: FloatArray, tau_prev: FloatArray, dt: float) -> FloatArray:
        """Take sample k and return ``y3_hat`` at sample k (rad/s^2).

        Args:
            q, qd: measured position (rad) and velocity (rad/s) at sample k.
            tau_prev: torque (N m) applied between sample k-1 and k (ignored on the first call).
            dt: time (s) from sample k-1 to k (ignored on the first call).
        """
        if not self.initialised:
            self.y2_hat = np.array(qd, dtype=float)
            self.initialised = True
        else:
            h = require_positive('dt', dt)
            g = self.gains
            # Psi1 and Psi2 of eq 9 joint by joint on floats (same values as psi1()/psi2()
            # above; a test checks they agree): NumPy calls on 3-vectors cost more than the
            # arithmetic at 1 kHz.
            gamma, two_gamma, c_sq = g.gamma, self._two_gamma, self._c_sq
            xi1, k2 = g.xi1, h * self._sign * g.xi2
            y2_dot = self.model.forward_dynamics(self._q, self._qd, tau_prev).tolist()
            y2_new, y3_new = [], []
            for ej, y2, y3, acc in zip(self._e.tolist(), self.y2_hat.tolist(),
                                       self.y3_hat.tolist(), y2_dot):
                abs_e = abs(ej)
                sign_e = (ej > 0.0) - (ej < 0.0)
                p1 = sign_e * sqrt(abs_e) * (1.0 + gamma * abs_e)
                p2 = 0.5 * sign_e + two_gamma * ej + c_sq * ej * abs_e
                y2_new.append(y2 + h * (acc + y3 + xi1 * p1))
                y3_new.append(y3 + k2 * p2)
            self.y2_hat = np.array(y2_new)
            self.y3_hat = np.array(y3_new)
        self._q = np.array(q, dtype=float)
        self._qd = np.array(qd, dtype=float)
        self._e = self._qd - self.y2_hat
        return self.y3_hat

    @property
    def sample(self) -> tuple[FloatArray, FloatArray]:
        """``(q, qd)`` of the last sample taken (rad, rad/s)."""
        return self._q, self._qd

    def disturbance_torque_nm(self) -> FloatArray:
        """Estimated lumped uncertainty torque ``psi_hat = -M_c(q) y3_hat`` (N m) at sample k."""
        m = self.model.mass_matrix_rows(self._q)
        y = self.y3_hat.tolist()
        return np.array([-(row[0] * y[0] + row[1] * y[1] + row[2] * y[2]) for row in m])
