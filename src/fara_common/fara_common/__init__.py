"""What every fara node needs, simulator or robot: the FARA-AT2 model, the reference of eq 28,
declared parameters and their ROS binding, message helpers, topics, errors."""

from __future__ import annotations

__version__ = '0.1.0'

JOINT_NAMES: tuple[str, str, str] = ('joint1', 'joint2', 'joint3')
"""Default joint names: the URDF's, used on every topic and in every per-joint array."""
