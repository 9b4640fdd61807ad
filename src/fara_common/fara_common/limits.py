"""Documented ceilings of the declared parameters (the maxima in every parameter's range).

Each bound keeps every accepted value physically meaningful and every quantity derived from it
finite; none is a tuning limit. docs/parameters.md shows each parameter's range.

* ``TORQUE_MAX_NM``: torque limits. The URDF's effort limits are 300, 300, 150 N m; 1e4 N m
  is over 30 times that. Through the smallest eigenvalue of the nominal inertia matrix (0.63 kg m^2
  over 2000 random configurations) it is at most 1.6e4 rad/s^2.
* ``DISTURBANCE_MAX_NM``: the external disturbance amplitude (the paper's: 4, 5, 6 N m), below
  the smallest URDF effort limit so the actuators can always oppose it. Measured offline (the
  same amplitude on every joint, 5 s, ``bench/param_ceilings.py``): at 100 N m the arm stays
  within 0.9 rad; at 300 N m joint 3 spins (|q| up to 76 rad, |qd| up to 102 rad/s), at
  1000 N m up to 521 rad and 486 rad/s.
* ``GAIN_MAX``: every controller gain (in its own unit); Table 2's largest is 40. Squares and
  the powers ``kappa1^(1/rho1) < kappa1^2`` of the laws stay below 1e8; each gain alone at
  1e4 keeps a 1 s offline run finite (the torque saturates).
* ``POSITION_GAIN_MAX``: the computed-torque baseline's kp, the square of its pole (1e6 1/s^2
  for a pole at -1000 rad/s; the ablation study's stiff CTC uses 2.5e5).
* ``OBSERVER_GAIN_MAX``: xi1, xi2 and gamma of eq 9 (Table 2: 3, 40, 8.94). The observer is
  discretised with explicit Euler, so large gains diverge: at h = 1 ms, one gain at a time,
  1 s offline (``bench/param_ceilings.py``), the estimate diverges (max |psi_hat| reaches the
  1000 N m bound at which the observer re-initialises) at xi1 = 1000, xi2 = 1000,
  gamma = 3000 and stays below 9 N m at 300, 300, 1000 (and at 100 for all three at once).
* ``FREQUENCY_MAX_RAD_S``: the disturbance and reference frequencies; below the Nyquist
  frequency pi / h = 3142 rad/s of the 1 ms control period.
* ``DAMPING_MAX_NMS``: viscous friction and the safe torque's damping. With the smallest
  nominal inertia eigenvalue, ``D h / M`` stays below 1.6 at h = 1 ms, inside RK4's stability
  interval (2.78) and the explicit hold's (2).
* ``FRICTION_MAX_NM``: Coulomb friction level, below the smallest URDF effort limit.
"""

from __future__ import annotations

import math

TORQUE_MAX_NM = 1e4
"""Ceiling of the torque limits (N m)."""
GAIN_MAX = 1e4
"""Ceiling of every controller gain (in its unit)."""
POSITION_GAIN_MAX = 1e6
"""Ceiling of a computed-torque position gain kp (1/s^2): ``kp = p^2`` for a double pole at
``-p``, ``p`` up to 1000 rad/s (``kd h = 2``, the explicit-sampling limit at 1 kHz)."""
OBSERVER_GAIN_MAX = 100.0
"""Ceiling of the observer gains xi1, xi2, gamma (in their units)."""
DISTURBANCE_MAX_NM = 100.0
"""Ceiling of the external disturbance amplitude (N m)."""
FREQUENCY_MAX_RAD_S = 1e3
"""Ceiling of the disturbance and reference frequencies (rad/s)."""
DAMPING_MAX_NMS = 1e3
"""Ceiling of viscous friction and the safe torque's damping (N m s/rad)."""
FRICTION_MAX_NM = 100.0
"""Ceiling of the Coulomb friction level (N m)."""
POSITION_MAX_RAD = math.pi
"""Joint position bound (rad): the URDF's joint limits are +-3.14159 rad."""
VELOCITY_MAX_RAD_S = 10.0
"""Initial joint velocity bound (rad/s): a few times the URDF's 3 rad/s velocity limit."""
