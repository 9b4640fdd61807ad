"""Tracking controllers: the proposed fixed-time law, SMC and NFTSMC."""

from __future__ import annotations

__version__ = '0.1.0'
