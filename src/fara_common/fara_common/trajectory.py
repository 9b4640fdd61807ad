"""Joint-space reference trajectory of eq 28, with analytic derivatives.

    q_d,i(t) = A_i (cos(w_i t) - 1)                 [rad]
    A = (0.5, 0.3, 0.2) rad,  w = (0.5, 1, 1) rad/s

so q_d(0) = 0 and, analytically, qd_d = -A w sin(w t), qdd_d = -A w^2 cos(w t).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from math import cos, sin
from typing import NamedTuple

import numpy as np

from fara_common.mathutil import FloatArray, as_vector


class ReferenceSample(NamedTuple):
    """Desired position (rad), velocity (rad/s) and acceleration (rad/s^2) at one instant."""

    q: FloatArray
    qd: FloatArray
    qdd: FloatArray


@dataclass(frozen=True)
class CosineReference:
    """The reference of eq 28 (defaults) or any ``A (cos(w t) - 1)`` per joint."""

    amplitude_rad: Sequence[float] = (0.5, 0.3, 0.2)
    omega_rad_s: Sequence[float] = (0.5, 1.0, 1.0)
    _a: FloatArray = field(init=False, repr=False, compare=False)
    _w: FloatArray = field(init=False, repr=False, compare=False)
    _per_joint: tuple[tuple[float, float, float, float], ...] = field(
        init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        a = as_vector(self.amplitude_rad, 3, 'amplitude_rad')
        w = as_vector(self.omega_rad_s, 3, 'omega_rad_s')
        object.__setattr__(self, '_a', a)
        object.__setattr__(self, '_w', w)
        object.__setattr__(self, '_per_joint', tuple(zip(
            a.tolist(), w.tolist(), (-a * w).tolist(), (-a * w**2).tolist())))

    def sample(self, t: float) -> ReferenceSample:
        """Reference at time ``t`` (s).

        Joint by joint on floats (the controller samples it at 1 kHz; NumPy calls on
        3-vectors cost more than the arithmetic): the same operations as :meth:`sample_many`,
        which a test keeps equal to the bit.
        """
        q, qd, qdd = [], [], []
        for a, w, naw, naw2 in self._per_joint:
            wt = w * t
            c = cos(wt)
            q.append(a * (c - 1.0))
            qd.append(naw * sin(wt))
            qdd.append(naw2 * c)
        return ReferenceSample(np.array(q), np.array(qd), np.array(qdd))

    def sample_many(self, t: FloatArray) -> ReferenceSample:
        """Reference at each time of ``t`` (s); arrays of shape ``(len(t), 3)``."""
        wt = np.outer(np.asarray(t, dtype=float), self._w)
        c, s = np.cos(wt), np.sin(wt)
        return ReferenceSample(
            self._a * (c - 1.0), -self._a * self._w * s, -self._a * self._w**2 * c
        )
