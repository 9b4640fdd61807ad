"""Errors of bag analysis.

Each derives from :class:`fara_common.errors.FaraError`, so ``fara analyze`` (and
``fara_analyze``) reports it as one line on stderr with exit status 2.
"""

from __future__ import annotations

from fara_common.errors import FaraError


class BagError(FaraError):
    """A bag cannot be used: missing path, not a rosbag2/MCAP bag, damaged before its first
    message, or without a topic the analysis needs."""


class AnalysisError(FaraError):
    """A bag was read but the requested analysis is not defined on it (e.g. an empty window)."""
