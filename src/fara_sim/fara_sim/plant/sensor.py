"""Joint sensing: ideal, or an absolute encoder with velocity by backward difference.

The paper assumes ideal sensing (q and qd measured exactly), which is the default. With an
encoder of ``bits`` bits per revolution the measured position is the true one rounded to the
quantum ``2 pi / 2^bits`` (rad), and the measured velocity is its backward difference over one
control period (rad/s):

    q_m,k  = quantum * round(q_k / quantum)
    qd_m,k = (q_m,k - q_m,(k-1)) / h          (qd_m,0 = qd_0)

Deterministic: no random noise, so a lockstep run is still reproducible to the last bit.
"""

from __future__ import annotations

import math

import numpy as np

from fara_common.errors import DomainError
from fara_common.mathutil import FloatArray


class Encoder:
    """Quantised position and differenced velocity (see module docstring); ``bits = 0`` is
    ideal sensing."""

    def __init__(self, bits: int, dt_s: float) -> None:
        if int(bits) != bits or not (bits == 0 or 8 <= bits <= 32):
            raise DomainError(f'encoder_bits must be 0 (ideal) or 8..32, got {bits}')
        self.bits = int(bits)
        self.dt_s = dt_s
        self.quantum_rad = 2.0 * math.pi / 2**self.bits if self.bits else 0.0
        self._q_prev: FloatArray | None = None

    def reset(self, q: FloatArray, qd: FloatArray) -> tuple[FloatArray, FloatArray]:
        """First measurement: quantised ``q`` and the known initial velocity ``qd``."""
        if not self.bits:
            return q, qd
        self._q_prev = self._quantise(q)
        return self._q_prev, np.array(qd, dtype=float)

    def measure(self, q: FloatArray, qd: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Measurement one period after the previous one."""
        if not self.bits:
            return q, qd
        q_m = self._quantise(q)
        qd_m = (q_m - self._q_prev) / self.dt_s
        self._q_prev = q_m
        return q_m, qd_m

    def _quantise(self, q: FloatArray) -> FloatArray:
        return self.quantum_rad * np.round(q / self.quantum_rad)
