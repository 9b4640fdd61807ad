"""What a study changes in a run beyond the declared parameters (no ROS import).

- :class:`WithObserver`: a law that ignores the observer, given the observer term anyway
  (tau_ob = psi_hat added to its torque), for the ablation study.
- :class:`NoisyEncoder`: the plant's position sensor with seeded Gaussian noise before the
  encoder quantisation, velocity by backward difference (the sensing study).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from fara_common.mathutil import FloatArray
from fara_controller.laws import ControlLaw, LawOutput
from fara_sim.plant.sensor import Encoder


class WithObserver:
    """``law`` with ``uses_observer = True``: the same acceleration command, plus psi_hat."""

    uses_observer: ClassVar[bool] = True

    def __init__(self, law: ControlLaw) -> None:
        self.law = law
        self.name = law.name  # the record's controller stays the law's name

    def command(self, e: FloatArray, e_dot: FloatArray, qdd_ref: FloatArray) -> LawOutput:
        return self.law.command(e, e_dot, qdd_ref)


class NoisyEncoder(Encoder):
    """``q_m = Q(q + n)``, ``n ~ N(0, noise_rad^2)`` per joint and sample (seeded), ``Q`` the
    encoder quantisation (identity for ``bits = 0``); ``qd_m`` the backward difference of q_m
    over one period (rad/s), ``qd_m,0 = qd_0``."""

    def __init__(self, bits: int, dt_s: float, noise_rad: float, seed: int) -> None:
        super().__init__(bits, dt_s)
        self.noise_rad = float(noise_rad)
        self._rng = np.random.default_rng(seed)
        self._prev: FloatArray | None = None

    def _sample(self, q: FloatArray) -> FloatArray:
        noisy = q + self.noise_rad * self._rng.standard_normal(q.shape)
        return self._quantise(noisy) if self.bits else noisy

    def reset(self, q: FloatArray, qd: FloatArray) -> tuple[FloatArray, FloatArray]:
        self._prev = self._sample(np.asarray(q, dtype=float))
        return self._prev, np.array(qd, dtype=float)

    def measure(self, q: FloatArray, qd: FloatArray) -> tuple[FloatArray, FloatArray]:
        q_m = self._sample(np.asarray(q, dtype=float))
        qd_m = (q_m - self._prev) / self.dt_s
        self._prev = q_m
        return q_m, qd_m
