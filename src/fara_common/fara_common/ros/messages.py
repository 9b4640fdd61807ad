"""Message helpers shared by the fara nodes: stamps, diagnostics (QoS: :mod:`fara_common.ros.qos`).

Per-message work is kept small: messages are allocated once and refilled, arrays go in as
``list`` (rclpy stores them as ``array('d')``) and come out as NumPy float64 exactly once.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from fara_common.units import sec_nanosec

DIAGNOSTICS_PERIOD_S = 0.1
"""/diagnostics at 10 Hz."""

HARDWARE_ID = 'fara_at2'
"""``hardware_id`` of every fara status: the arm the suite controls (simulated or real)."""


def status_name(node_name: str, task: str) -> str:
    """A status name as diagnostic_updater makes it: ``"<node>: <task>"``."""
    return f'{node_name}: {task}'


def set_stamp(stamp: Time, ns: int) -> None:
    """Write integer nanoseconds ``ns`` into ``stamp`` in place."""
    stamp.sec, stamp.nanosec = sec_nanosec(ns)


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
