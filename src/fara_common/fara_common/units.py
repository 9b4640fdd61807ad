"""Time as the suite counts it: integer nanoseconds, and ROS's ``(sec, nanosec)`` stamps.

Every stamp of the loop is an integer number of nanoseconds (``t_k = k h`` exactly in
lockstep); this module is the one place that converts it (no ROS import).
"""

from __future__ import annotations

NS_PER_S = 1_000_000_000
"""Nanoseconds per second."""

WALL_STAMP_NS = 10**15
"""A stamp at or beyond this (11.6 days after its epoch) is wall-clock time (a realtime run's,
a robot's), below it simulated time (a lockstep run starts at 0)."""


def to_ns(sec: int, nanosec: int) -> int:
    """``builtin_interfaces/Time`` (sec, nanosec) as integer nanoseconds."""
    return int(sec) * NS_PER_S + int(nanosec)


def sec_nanosec(ns: int) -> tuple[int, int]:
    """Integer nanoseconds as ``(sec, nanosec)``, ``0 <= nanosec < 1e9``."""
    return divmod(int(ns), NS_PER_S)


def is_wall_stamp(ns: int) -> bool:
    """True for a wall-clock stamp (:data:`WALL_STAMP_NS`)."""
    return ns >= WALL_STAMP_NS
