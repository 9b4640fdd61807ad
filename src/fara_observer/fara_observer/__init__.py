"""USOSMDO: the uniform second-order sliding-mode disturbance observer of eq 9."""

from __future__ import annotations

__version__ = '0.1.0'
