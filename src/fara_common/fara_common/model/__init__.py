"""The arm's rigid-body model (Table 1) as a URDF and a Pinocchio wrapper."""

from fara_common.model.robot import (
    DEFAULT_TORQUE_LIMITS_NM,
    N_JOINTS,
    RobotModel,
    urdf_effort_limits,
    urdf_path,
    urdf_text,
)

__all__ = [
    'DEFAULT_TORQUE_LIMITS_NM', 'N_JOINTS', 'RobotModel', 'urdf_effort_limits', 'urdf_path',
    'urdf_text',
]
