"""Safe torque of the plant when the controller is silent (realtime mode).

    tau_safe = clip(G_c(q) - D qd, -tau_max, tau_max)                      (N m)

Nominal gravity compensation holds the arm against gravity and the joint damping ``D``
(N m s/rad, per joint) brakes any motion, so a timed-out arm comes to rest near where it was
instead of falling. No ROS import here.
"""

from __future__ import annotations

import numpy as np

from fara_common.mathutil import FloatArray
from fara_common.model.robot import RobotModel


def safe_torque(
    nominal: RobotModel,
    q: FloatArray,
    qd: FloatArray,
    damping_nms: FloatArray,
    torque_limits_nm: FloatArray,
) -> FloatArray:
    """``clip(G_c(q) - D qd)`` (N m) for position ``q`` (rad) and velocity ``qd`` (rad/s)."""
    tau = nominal.gravity(q) - np.asarray(damping_nms, dtype=float) * qd
    lim = np.asarray(torque_limits_nm, dtype=float)
    return np.clip(tau, -lim, lim)
