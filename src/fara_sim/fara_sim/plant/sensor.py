"""Joint sensing: ideal, or an absolute encoder with velocity by backward difference.

The paper assumes ideal sensing (q and qd measured exactly), which is the default. With an
encoder of ``bits`` bits per revolution the measured position is the true one rounded to the
quantum ``2 pi / 2^bits`` (rad), and the measured velocity is its backward difference over one
control period (rad/s):

    q_m,k  = quantum * round(q_k / quantum)
    qd_m,k = (q_m,k - q_m,(k-1)) / h          (qd_m,0 = qd_0)

The reading itself is the plant's step (:func:`fara_sim.plant.step.measure`). Deterministic: no
random noise unless a study asks for it, so a lockstep run is still reproducible to the last bit.
"""

from __future__ import annotations

import math

from fara_common.errors import DomainError


class Encoder:
    """The encoder's resolution, validated: ``bits`` per revolution, 0 for ideal sensing."""

    def __init__(self, bits: int, dt_s: float) -> None:
        if int(bits) != bits or not (bits == 0 or 8 <= bits <= 32):
            raise DomainError(f'encoder_bits must be 0 (ideal) or 8..32, got {bits}')
        self.bits = int(bits)
        self.dt_s = dt_s
        self.quantum_rad = 2.0 * math.pi / 2**self.bits if self.bits else 0.0
        """Position quantum (rad); 0 for ideal sensing."""
