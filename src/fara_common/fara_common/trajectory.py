"""Joint-space reference trajectory of eq 28, with analytic derivatives, compiled.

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

from fara_common.compiled import kernel
from fara_common.mathutil import FloatArray, as_vector


@kernel
def reference_at(amplitude, omega, t: float, q, qd, qdd) -> None:
    """Eq 28 at time ``t`` (s): ``q = A (cos(w t) - 1)`` (rad), ``qd = -A w sin(w t)`` (rad/s),
    ``qdd = -A w^2 cos(w t)`` (rad/s^2), per joint, into ``q``, ``qd``, ``qdd``."""
    for j in range(amplitude.shape[0]):
        a, w = amplitude[j], omega[j]
        wt = w * t
        c = cos(wt)
        q[j] = a * (c - 1.0)
        qd[j] = -a * w * sin(wt)
        qdd[j] = -a * w * w * c


@kernel
def reference_rows(amplitude, omega, t, q, qd, qdd) -> None:
    """:func:`reference_at` at each time of ``t`` (s), into ``(len(t), joints)`` arrays."""
    for k in range(t.shape[0]):
        reference_at(amplitude, omega, t[k], q[k], qd[k], qdd[k])


class ReferenceSample(NamedTuple):
    """Desired position (rad), velocity (rad/s) and acceleration (rad/s^2) at one instant, or
    at each of several instants (arrays of rows)."""

    q: FloatArray
    qd: FloatArray
    qdd: FloatArray


@dataclass(frozen=True)
class CosineReference:
    """The reference of eq 28 (defaults) or any ``A (cos(w t) - 1)`` per joint."""

    amplitude_rad: Sequence[float] = (0.5, 0.3, 0.2)
    omega_rad_s: Sequence[float] = (0.5, 1.0, 1.0)
    amplitude: FloatArray = field(init=False, repr=False, compare=False)
    """``amplitude_rad`` as the kernels take it."""
    omega: FloatArray = field(init=False, repr=False, compare=False)
    """``omega_rad_s`` as the kernels take it."""

    def __post_init__(self) -> None:
        object.__setattr__(self, 'amplitude', as_vector(self.amplitude_rad, 3, 'amplitude_rad'))
        object.__setattr__(self, 'omega', as_vector(self.omega_rad_s, 3, 'omega_rad_s'))

    def sample(self, t: float) -> ReferenceSample:
        """Reference at time ``t`` (s)."""
        out = ReferenceSample(np.empty(3), np.empty(3), np.empty(3))
        reference_at(self.amplitude, self.omega, float(t), *out)
        return out

    def sample_many(self, t: FloatArray) -> ReferenceSample:
        """Reference at each time of ``t`` (s); arrays of shape ``(len(t), 3)``."""
        t = np.ascontiguousarray(t, dtype=np.float64)
        out = ReferenceSample(*(np.empty((t.shape[0], 3)) for _ in range(3)))
        reference_rows(self.amplitude, self.omega, t, *out)
        return out
