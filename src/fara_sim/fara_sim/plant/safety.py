"""Safe torque of the plant when the controller is silent (realtime mode).

    tau_safe = clip(G_c(q) - D qd, -tau_max, tau_max)                      (N m)

Nominal gravity compensation holds the arm against gravity and the joint damping ``D``
(N m s/rad, per joint) brakes any motion, so a timed-out arm comes to rest near where it was
instead of falling. Computed by :func:`fara_sim.plant.step.safe_torque`. No ROS import here.
"""

from __future__ import annotations

import numpy as np

from fara_common.mathutil import FloatArray
from fara_common.model.robot import RobotModel
from fara_sim.plant.step import safe_torque as _safe_torque


def safe_torque(
    nominal: RobotModel,
    q: FloatArray,
    qd: FloatArray,
    damping_nms: FloatArray,
    torque_limits_nm: FloatArray,
) -> FloatArray:
    """``clip(G_c(q) - D qd)`` (N m) for position ``q`` (rad) and velocity ``qd`` (rad/s)."""
    out = np.empty(len(q))
    f8 = np.float64
    _safe_torque(nominal.dynamics, np.ascontiguousarray(q, f8), np.ascontiguousarray(qd, f8),
                 np.ascontiguousarray(damping_nms, f8),
                 np.ascontiguousarray(torque_limits_nm, f8), out)
    return out
