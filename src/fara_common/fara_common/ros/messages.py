"""Message helpers shared by the fara nodes: stamps, JointState filling, diagnostics, QoS.

Per-message work is kept small: messages are allocated once and refilled, arrays go in as
``list`` (rclpy stores them as ``array('d')``) and come out as NumPy float64 exactly once.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
import math
import struct

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
import numpy as np
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from fara_common import JOINT_NAMES
from fara_common.mathutil import FloatArray, all_finite

NS_PER_S = 1_000_000_000

PUBLISHER_DEPTH = 5000
"""History of every data publisher: a reliable KEEP_LAST writer drops its oldest sample when
its history is full, acknowledged or not, so a recorder process descheduled for 0.6 s on a
loaded machine lost ~640 lockstep states with depth 10. 5000 samples are 5 s at 1 kHz (less in
a fast lockstep run), a few MB per topic."""

STATE_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=PUBLISHER_DEPTH,
    reliability=ReliabilityPolicy.RELIABLE,
)
"""QoS of every data topic published (states, estimates, commands, reference): reliable,
depth :data:`PUBLISHER_DEPTH`, so that a recorder can fall behind and catch up."""

LATEST_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE
)
"""QoS of the nodes' own subscriptions: reliable, only the newest sample. In lockstep at most
one new sample per topic is ever outstanding; in realtime a node that falls behind works on
the newest state instead of a queue of stale ones."""

LATCHED_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
"""QoS of /robot_description: transient local, depth 1."""

CLOCK_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=PUBLISHER_DEPTH,
    reliability=ReliabilityPolicy.RELIABLE,
)
"""QoS of /clock (rclpy's time source subscribes best effort, which matches; the depth is for
the recorder)."""

DIAGNOSTICS_PERIOD_S = 0.1
"""/diagnostics at 10 Hz."""

HARDWARE_ID = 'fara_at2'
"""``hardware_id`` of every fara status: the arm the suite controls (simulated or real)."""


def status_name(node_name: str, task: str) -> str:
    """A status name as diagnostic_updater makes it: ``"<node>: <task>"``."""
    return f'{node_name}: {task}'


def stamp_ns(stamp: Time) -> int:
    """A ``builtin_interfaces/Time`` as integer nanoseconds."""
    return stamp.sec * NS_PER_S + stamp.nanosec


_STAMP_LE = struct.Struct('<iI').unpack_from
_STAMP_BE = struct.Struct('>iI').unpack_from


def raw_stamp_ns(data: bytes) -> int | None:
    """The ``header.stamp`` (integer ns) of a serialized message that starts with a
    ``std_msgs/Header`` (e.g. JointState), read from its CDR bytes without deserializing: the
    4-byte encapsulation header (byte 1: 1 little-endian, 0 big-endian), then ``sec`` (int32)
    and ``nanosec`` (uint32), as :func:`stamp_ns` adds them. None if ``data`` is too short or of
    another encapsulation."""
    if len(data) < 12 or data[0] != 0 or data[1] not in (0, 1):
        return None
    sec, nsec = (_STAMP_LE if data[1] == 1 else _STAMP_BE)(data, 4)
    return sec * NS_PER_S + nsec


def set_stamp(stamp: Time, ns: int) -> None:
    """Write integer nanoseconds ``ns`` into ``stamp`` in place."""
    stamp.sec, stamp.nanosec = divmod(ns, NS_PER_S)


def as_vector(values: Sequence[float]) -> FloatArray:
    """A message array (``array('d')``) as a NumPy float64 vector (bit-exact copy)."""
    return np.array(values, dtype=np.float64)


def diagnostics(
    ns: int,
    name: str,
    hardware_id: str,
    values: Mapping[str, object],
    level: bytes = DiagnosticStatus.OK,
    message: str = 'ok',
) -> DiagnosticArray:
    """A DiagnosticArray with one status carrying ``values`` as strings."""
    msg = DiagnosticArray()
    set_stamp(msg.header.stamp, ns)
    status = DiagnosticStatus(level=level, name=name, message=message, hardware_id=hardware_id)
    status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
    msg.status = [status]
    return msg


def ints(values: Sequence[int]) -> str:
    """Integers as the comma-separated string of the diagnostics contract."""
    return ','.join(str(int(v)) for v in values)


def counts(values: Mapping[str, int]) -> str:
    """Counters by name as ``name=count,...`` (sorted; ``none`` if empty)."""
    return ','.join(f'{k}={v}' for k, v in sorted(values.items())) or 'none'


def command_vector(data: Sequence[float], n: int) -> FloatArray | str:
    """A ``Float64MultiArray.data`` of ``n`` finite torques as a vector (N m), or the drop
    reason ``length`` / ``non_finite``."""
    if len(data) != n:
        return 'length'
    return np.array(data, dtype=np.float64) if all_finite(data) else 'non_finite'


def finite3(values: Sequence[float]) -> bool:
    """True if ``values`` has exactly three finite entries (a valid torque command)."""
    if len(values) != len(JOINT_NAMES):
        return False
    return all(math.isfinite(v) for v in values)
