"""``rosgraph_msgs/Clock`` read from its CDR bytes, and written.

Layout (plain CDR, :mod:`fara_common.cdr.wire`): ``clock.sec`` int32 and ``clock.nanosec``
uint32 at byte 4; 12 bytes in all.
"""

from __future__ import annotations

import struct

import numpy as np

from fara_common.cdr.rows import put_times, template
from fara_common.cdr.wire import HEADER_LE, ORIGIN, Layout, read_time, value_run
from fara_common.units import sec_nanosec

FIELDS: tuple[str, ...] = ()
"""A Clock has no float64 sequence."""
_CLOCK = struct.Struct('<4siI').pack


def clock_layout(data: bytes) -> Layout | None:
    """The layout of a serialized Clock (its time at byte 4), or None where the bytes are too
    short or of another encapsulation."""
    if len(data) < 12 or data[0] != 0 or data[1] > 1:
        return None
    return Layout(len(data), data[1], (), ORIGIN, None, (), 12, value_run(()))


def clock_time(data: bytes) -> tuple[int, int] | None:
    """``(sec, nanosec)`` of a serialized Clock, or None (see :func:`clock_layout`)."""
    return read_time(data, ORIGIN)


def clock_bytes(ns: int) -> bytes:
    """A Clock of ``ns`` (sec, nanosec = divmod(ns, 1e9)) as CDR bytes, for
    ``publisher.publish`` (the plant's lockstep /clock: ~10 us less than rclpy's conversion of a
    Clock message); rclpy and rosbags write the same bytes."""
    sec, nanosec = sec_nanosec(ns)
    return _CLOCK(HEADER_LE, sec, nanosec)


def clock_rows(stamp_ns: np.ndarray) -> np.ndarray:
    """K Clock messages at once, one per row of a (K, 12) uint8 array."""
    stamp = np.asarray(stamp_ns, dtype=np.int64).reshape(-1)
    rows = template(clock_bytes(0), stamp.size)
    put_times(rows, ORIGIN, stamp)
    return rows
