"""The arm's rigid-body model (Table 1) as a URDF and a Pinocchio wrapper."""

from fara_sim.model.robot import N_JOINTS, RobotModel, urdf_effort_limits, urdf_path, urdf_text

__all__ = ['N_JOINTS', 'RobotModel', 'urdf_effort_limits', 'urdf_path', 'urdf_text']
