"""Joint-space reference trajectory of eq 28, with analytic derivatives.

    q_d,i(t) = A_i (cos(w_i t) - 1)                 [rad]
    A = (0.5, 0.3, 0.2) rad,  w = (0.5, 1, 1) rad/s

so q_d(0) = 0 and, analytically, qd_d = -A w sin(w t), qdd_d = -A w^2 cos(w t).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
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
    _neg_aw: FloatArray = field(init=False, repr=False, compare=False)
    _neg_aw2: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        a = as_vector(self.amplitude_rad, 3, 'amplitude_rad')
        w = as_vector(self.omega_rad_s, 3, 'omega_rad_s')
        object.__setattr__(self, '_a', a)
        object.__setattr__(self, '_w', w)
        object.__setattr__(self, '_neg_aw', -a * w)
        object.__setattr__(self, '_neg_aw2', -a * w**2)

    def sample(self, t: float) -> ReferenceSample:
        """Reference at time ``t`` (s)."""
        wt = self._w * t
        c = np.cos(wt)
        return ReferenceSample(self._a * (c - 1.0), self._neg_aw * np.sin(wt), self._neg_aw2 * c)

    def sample_many(self, t: FloatArray) -> ReferenceSample:
        """Reference at each time of ``t`` (s); arrays of shape ``(len(t), 3)``."""
        wt = np.outer(np.asarray(t, dtype=float), self._w)
        c, s = np.cos(wt), np.sin(wt)
        return ReferenceSample(
            self._a * (c - 1.0), -self._a * self._w * s, -self._a * self._w**2 * c
        )
