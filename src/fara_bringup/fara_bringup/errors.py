"""Errors of the bringup package (``fara run``, ``fara compare``, the domain leases).

Each derives from :class:`fara_common.errors.FaraError`, so ``fara`` reports it as one line on
stderr with exit status 2.
"""

from __future__ import annotations

from fara_common.errors import FaraError


class BringupError(FaraError):
    """Base class of the errors :mod:`fara_bringup` raises on purpose."""
