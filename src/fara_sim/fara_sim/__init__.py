"""Simulated 3-DOF Samsung FARA-AT2 arm: rigid-body model, uncertainty, reference, plant."""

from __future__ import annotations

__version__ = '0.1.0'

JOINT_NAMES: tuple[str, str, str] = ('joint1', 'joint2', 'joint3')
"""Joint names used on every topic, in the URDF and in every per-joint array."""
