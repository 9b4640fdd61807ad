"""Tracking controllers: the proposed fixed-time law, SMC, NFTSMC and a computed-torque PD
baseline (not in the paper)."""

from __future__ import annotations

__version__ = '0.1.0'
