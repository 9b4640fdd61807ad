"""Simulated 3-DOF Samsung FARA-AT2 arm: uncertainty, plant, encoders and the plant node.

The model, the reference and the parameter machinery live in :mod:`fara_common`, which the
controller and the observer use without this package.
"""

from __future__ import annotations

from fara_common import JOINT_NAMES, __version__

__all__ = ['JOINT_NAMES', '__version__']
