"""An outside subscriber for bench/ros_bench.py (run as its own process; not a test).

    ROS_DOMAIN_ID=N .venv/bin/python bench/rt_probe.py OUT.npz [PRIORITY]

Subscribes ``/joint_states``, ``/reference`` (reliable, deep history, like a recorder) and
``/effort_controller/commands``, notes the monotonic receive time (ns) of every message and
the header stamp of the stamped ones, and on SIGINT or SIGTERM writes them to ``OUT.npz``:
``js_stamp``, ``js_recv``, ``ref_stamp``, ``ref_recv``, ``cmd_recv`` (int64 ns).
:func:`load` reads them back. With ``PRIORITY > 0`` the whole process (set before rclpy
starts its middleware threads, which inherit it) runs in SCHED_FIFO at that priority, so that
its receive times measure the publishers rather than its own scheduling.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
import signal
import sys
import time

import numpy as np


@dataclass(frozen=True)
class ProbeData:
    """What the probe saw (int64 ns; receive times on the monotonic clock)."""

    js_stamp: np.ndarray
    js_recv: np.ndarray
    ref_stamp: np.ndarray
    ref_recv: np.ndarray
    cmd_recv: np.ndarray


def load(path: Path) -> ProbeData:
    with np.load(path) as d:
        return ProbeData(*(d[k].astype(np.int64) for k in
                           ('js_stamp', 'js_recv', 'ref_stamp', 'ref_recv', 'cmd_recv')))


def main(out: str, priority: int = 0) -> None:
    if priority > 0:
        import os

        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    import rclpy
    from rclpy.context import Context
    from rclpy.experimental import EventsExecutor
    from rclpy.node import Node
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    stop = [False]

    def on_signal(_sig: int, _frame: object) -> None:
        stop[0] = True

    context = Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    node = Node('fara_bench_probe', context=context)
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000,
                     reliability=ReliabilityPolicy.RELIABLE)
    clock = time.monotonic_ns
    js_stamp: list[int] = []
    js_recv: list[int] = []
    ref_stamp: list[int] = []
    ref_recv: list[int] = []
    cmd_recv: list[int] = []

    def on_state(msg: JointState) -> None:
        js_recv.append(clock())
        js_stamp.append(msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)

    def on_reference(msg: JointState) -> None:
        ref_recv.append(clock())
        ref_stamp.append(msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)

    node.create_subscription(JointState, 'joint_states', on_state, qos)
    node.create_subscription(JointState, 'reference', on_reference, qos)
    node.create_subscription(Float64MultiArray, 'effort_controller/commands',
                             lambda _msg: cmd_recv.append(clock()), qos)
    executor = EventsExecutor(context=context)
    executor.add_node(node)
    try:
        while not stop[0]:
            executor.spin_once(timeout_sec=0.05)
    finally:
        executor.remove_node(node)
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    np.savez(out, js_stamp=np.array(js_stamp, np.int64), js_recv=np.array(js_recv, np.int64),
             ref_stamp=np.array(ref_stamp, np.int64), ref_recv=np.array(ref_recv, np.int64),
             cmd_recv=np.array(cmd_recv, np.int64))


if __name__ == '__main__':
    main(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 0)
