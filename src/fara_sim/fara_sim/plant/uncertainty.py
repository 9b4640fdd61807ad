"""Friction and external disturbance of Section 4.1 (the unknown part of eq 1): their
coefficients, validated. The torques themselves are computed by the plant's step
(:func:`fara_sim.plant.step.friction`, :func:`~fara_sim.plant.step.disturbance`):

    F_f,i(qd) = f_c sign(qd_i) + f_v qd_i          [N m]   (paper: f_c = 0.1, f_v = 2)
    delta_i(t) = a_i sin(w t)                       [N m]   (paper: a = (4, 5, 6), w = 1 rad/s)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fara_common.errors import DomainError
from fara_common.mathutil import as_vector


@dataclass(frozen=True)
class Friction:
    """Coulomb plus viscous joint friction, ``F_f(qd) = coulomb_nm sign(qd) + viscous_nms qd``.

    Attributes:
        coulomb_nm: Coulomb level per joint (N m), >= 0.
        viscous_nms: viscous coefficient per joint (N m s/rad), >= 0.
    """

    coulomb_nm: Sequence[float] = (0.1, 0.1, 0.1)
    viscous_nms: Sequence[float] = (2.0, 2.0, 2.0)

    def __post_init__(self) -> None:
        fc = as_vector(self.coulomb_nm, 3, 'coulomb_nm')
        fv = as_vector(self.viscous_nms, 3, 'viscous_nms')
        if np.any(fc < 0) or np.any(fv < 0):
            raise DomainError('friction coefficients must be >= 0')


@dataclass(frozen=True)
class Disturbance:
    """Sinusoidal external disturbance torque ``delta(t) = amplitude_nm sin(omega_rad_s t)``."""

    amplitude_nm: Sequence[float] = (4.0, 5.0, 6.0)
    omega_rad_s: float = 1.0

    def __post_init__(self) -> None:
        as_vector(self.amplitude_nm, 3, 'amplitude_nm')
        if not np.isfinite(self.omega_rad_s):
            raise DomainError('omega_rad_s must be finite')


NO_FRICTION = Friction((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
NO_DISTURBANCE = Disturbance((0.0, 0.0, 0.0))
