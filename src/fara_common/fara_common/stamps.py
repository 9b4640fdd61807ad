"""Stamp bookkeeping the node cores share (no ROS): confirming a forward jump of the timeline.

A sample stamped more than ``jump_ns`` after the last one is either one bad stamp (dropped)
or the first of a new timeline (a restarted plant). :class:`ForwardJump` tells them apart:
only :data:`STAMP_CONFIRM` consecutive samples, each within ``jump_ns`` of the one before,
confirm the new timeline.
"""

from __future__ import annotations

STAMP_CONFIRM = 3
"""Consecutive samples that confirm a forward stamp jump (a new timeline)."""


class ForwardJump:
    """Tracks an unconfirmed forward jump (see module docstring)."""

    def __init__(self) -> None:
        self._ahead: tuple[int, int] | None = None
        """Last sample of the unconfirmed jump (stamp ns, consecutive count)."""

    def clear(self) -> None:
        """A sample on the current timeline arrived: forget any unconfirmed jump."""
        self._ahead = None

    def confirms(self, ns: int, jump_ns: int) -> bool:
        """Sample ``ns`` jumped forward: True once it is the :data:`STAMP_CONFIRM`-th in a row
        on the new timeline (then forgotten), False while unconfirmed (drop it)."""
        ahead = self._ahead
        count = ahead[1] + 1 if ahead and 0 < ns - ahead[0] <= jump_ns else 1
        if count < STAMP_CONFIRM:
            self._ahead = (ns, count)
            return False
        self._ahead = None
        return True
