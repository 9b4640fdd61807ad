"""One control step, common to every law: error, acceleration command, torque, saturation.

    e = q - q_d,  e_dot = qd - qd_d                          (Section 3.3)
    v = law(e, e_dot, qdd_d)                                 (rad/s^2)
    tau_raw = M_c(q) v + C_c(q, qd) qd + G_c(q)              (RNEA on the nominal model)
              + psi_hat   if the law uses the observer       (tau_ob = -V^+ y3_hat, N m;
                                                           off only for ablation)
    tau = clip(tau_raw, -tau_max, tau_max)                   (actuator saturation, counted)

If the law produces a non-finite value (it should not; this is the last line of defence so that
no NaN ever reaches an actuator) the step returns the previous torque and counts it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from math import isfinite
from typing import NamedTuple

import numpy as np

from fara_common.mathutil import FloatArray, as_vector, clip_floats
from fara_common.model.robot import N_JOINTS, RobotModel
from fara_common.trajectory import ReferenceSample
from fara_controller.laws.base import ControlLaw


class ControlStep(NamedTuple):
    """Result of one control step (per joint). When no joint saturates, ``tau_nm`` and
    ``tau_raw_nm`` are the same array (no copy on the 1 kHz path): read them, do not write."""

    tau_nm: FloatArray
    """Torque command after saturation (N m)."""
    tau_raw_nm: FloatArray
    """Torque before saturation (N m)."""
    s: FloatArray
    """The law's sliding variable."""
    guard_active: FloatArray
    """Boolean: the law's singularity guard changed the value this step."""
    saturated: FloatArray
    """Boolean: the torque was clipped this step."""


@dataclass
class StepCounters:
    """How often each joint was guarded or saturated, over ``steps`` control steps."""

    steps: int = 0
    guard_active: FloatArray = field(default_factory=lambda: np.zeros(N_JOINTS, dtype=np.int64))
    saturated: FloatArray = field(default_factory=lambda: np.zeros(N_JOINTS, dtype=np.int64))
    non_finite: int = 0


class TrackingController:
    """Applies a :class:`ControlLaw` on the nominal model with torque saturation.

    The law can be replaced between two steps (``controller.law = other``); the torque stays
    within the limits whatever the law, so a swap never commands beyond them.
    """

    def __init__(
        self,
        model: RobotModel,
        law: ControlLaw,
        torque_limits_nm: FloatArray,
        use_observer: bool = True,
    ) -> None:
        self.model = model
        self.law = law
        self.use_observer = use_observer
        self.torque_limits_nm = as_vector(torque_limits_nm, N_JOINTS, 'torque_limits_nm')
        self._limits_list = self.torque_limits_nm.tolist()
        self.counters = StepCounters()
        self._last_tau = np.zeros(N_JOINTS)

    @property
    def reads_estimate(self) -> bool:
        """True if the step adds the observer's estimate (the law uses it and it is on)."""
        return self.law.uses_observer and self.use_observer

    def set_torque_limits(self, torque_limits_nm: FloatArray) -> None:
        """Saturate at ``torque_limits_nm`` (N m) from the next step on (live reconfiguration)."""
        self.torque_limits_nm = as_vector(torque_limits_nm, N_JOINTS, 'torque_limits_nm')
        self._limits_list = self.torque_limits_nm.tolist()

    def step(
        self, q: FloatArray, qd: FloatArray, ref: ReferenceSample, psi_hat_nm: FloatArray
    ) -> ControlStep:
        """Torque command (N m) for measured ``q`` (rad), ``qd`` (rad/s), reference ``ref`` and
        the observer's lumped-uncertainty estimate ``psi_hat_nm`` (N m; laws without observer
        ignore it)."""
        law = self.law
        out = law.command(q - ref.q, qd - ref.qd, ref.qdd)
        tau_raw = self.model.inverse_dynamics(q, qd, out.v)
        if self.reads_estimate:
            tau_raw = tau_raw + psi_hat_nm
        c = self.counters
        c.steps += 1
        raw = tau_raw.tolist()
        if not all(map(isfinite, raw)):
            c.non_finite += 1
            tau_raw = self._last_tau.copy()
            raw = tau_raw.tolist()
        # Saturation on floats (NumPy calls on 3-vectors cost more than the comparisons).
        lim = self._limits_list
        sat = [abs(x) > m for x, m in zip(raw, lim, strict=True)]
        if any(sat):
            tau = np.array(clip_floats(raw, lim))
            c.saturated += sat
        else:
            tau = tau_raw
        c.guard_active += out.guard_active
        saturated = np.array(sat)
        self._last_tau = tau
        return ControlStep(tau, tau_raw, out.s, out.guard_active, saturated)
