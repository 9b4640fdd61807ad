"""What one ROS message costs on this machine (not a test): the floor under the suite's CPU.

Measured in one run, each part for ``--duration`` seconds at 1 kHz, CPU time of the processes
(``time.process_time``: every thread, Fast DDS's included):

1. ``sleep``: a Python process that only sleeps to absolute 1 ms deadlines (what a wake-up
   costs here, with nothing else);
2. ``two processes``: a publisher sleeping to 1 ms deadlines and publishing a 3-joint
   ``sensor_msgs/JointState`` (reliable, depth 10), and a subscriber in another process on
   rclpy's EventsExecutor whose callback does nothing;
3. ``one process``: the same publisher and subscriber as two nodes of one process (the
   subscriber's executor in a thread), as ``fara run`` without ``--processes`` runs them.

Each message's CPU (us) is printed beside the sleep loop's, so the cost of ROS alone is the
difference. The realtime suite receives about eleven messages per millisecond (observer 2,
controller 2, plant 1, recorder 5, the run's monitor 1; ``fara run`` prints each node's CPU)
and sends five (states, ground truth, estimate, command, reference): eleven receptions plus
five sends above the floor is what the suite spends on delivery alone (printed in cores).
The subscriber's figure counts its CPU from its first message to its last; Python's thread
switch interval is left at its default everywhere.

    .venv/bin/python bench/dds_floor.py [--duration 6]

Every run takes a ROS domain of its own (fara_bringup.domains), localhost discovery.
"""

from __future__ import annotations

import argparse
from collections.abc import Iterator
import os
import subprocess
import sys
import threading
import time
from typing import Any

from fara_bringup.domains import lease_domain

JOINTS = ['joint1', 'joint2', 'joint3']


def ticks(n: int) -> Iterator[int]:
    """0 .. n-1, each after sleeping to its absolute 1 ms deadline."""
    t0 = time.monotonic()
    for k in range(n):
        d = t0 + (k + 1) * 1e-3 - time.monotonic()
        if d > 0:
            time.sleep(d)
        yield k


def sleep_loop(duration_s: float) -> float:
    """CPU us per wake-up of a loop that only sleeps to absolute 1 ms deadlines."""
    n = int(duration_s * 1000)
    c0 = time.process_time()
    for _ in ticks(n):
        pass
    return (time.process_time() - c0) / n * 1e6


def _qos() -> Any:
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                      reliability=ReliabilityPolicy.RELIABLE)


def publish(duration_s: float, node: Any) -> float:
    """Publish JointState at 1 kHz for ``duration_s`` from ``node``; CPU us per message."""
    from sensor_msgs.msg import JointState

    pub = node.create_publisher(JointState, 'dds_floor', _qos())
    time.sleep(2.0)  # discovery
    msg = JointState()
    msg.name = JOINTS
    n = int(duration_s * 1000)
    c0 = time.process_time()
    for k in ticks(n):
        sec, ms = divmod(k, 1000)
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec, ms * 1_000_000
        msg.position = [1e-3 * k, 0.2, 0.3]
        msg.velocity = [0.0, 0.1, 0.2]
        msg.effort = [1.0, 2.0, 3.0]
        pub.publish(msg)
    return (time.process_time() - c0) / n * 1e6


def subscriber_main(duration_s: float) -> None:
    """The subscriber process of part 2: prints ``received cpu_us_per_message``, the CPU
    between its first and its last message over the messages in between (idle spinning before
    and after is not counted)."""
    import rclpy
    from rclpy.experimental import EventsExecutor
    from sensor_msgs.msg import JointState

    rclpy.init()
    node = rclpy.create_node('dds_floor_sub')
    cpu: list[float] = []

    def on_msg(_msg: JointState) -> None:
        cpu.append(time.process_time())

    node.create_subscription(JointState, 'dds_floor', on_msg, _qos())
    ex = EventsExecutor()
    ex.add_node(node)
    end = time.monotonic() + duration_s
    while time.monotonic() < end:
        ex.spin_once(timeout_sec=0.1)
    per = (cpu[-1] - cpu[0]) / (len(cpu) - 1) * 1e6 if len(cpu) > 1 else float('nan')
    print(len(cpu), per, flush=True)
    ex.shutdown()
    node.destroy_node()
    rclpy.shutdown()


def two_processes(duration_s: float) -> tuple[float, float, int]:
    """Part 2: (publisher us/msg, subscriber us/msg, messages received)."""
    import rclpy

    sub = subprocess.Popen([sys.executable, __file__, '--subscriber', str(duration_s + 4.0)],
                           stdout=subprocess.PIPE, text=True)
    try:
        rclpy.init()
        node = rclpy.create_node('dds_floor_pub')
        try:
            pub_us = publish(duration_s, node)
        finally:
            node.destroy_node()
            rclpy.shutdown()
        out, _ = sub.communicate(timeout=duration_s + 30)
    finally:
        if sub.poll() is None:
            sub.kill()
            sub.wait()
    n, sub_us = out.split()
    return pub_us, float(sub_us), int(n)


def one_process(duration_s: float) -> tuple[float, int]:
    """Part 3: (CPU us per message, both sides, messages received)."""
    import rclpy
    from rclpy.experimental import EventsExecutor
    from sensor_msgs.msg import JointState

    rclpy.init()
    pub_node, sub_node = rclpy.create_node('dds_floor_pub'), rclpy.create_node('dds_floor_sub')
    seen = [0]
    sub_node.create_subscription(JointState, 'dds_floor',
                                 lambda _m: seen.__setitem__(0, seen[0] + 1), _qos())
    ex = EventsExecutor()
    ex.add_node(sub_node)
    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set():
            ex.spin_once(timeout_sec=0.1)

    th = threading.Thread(target=spin)
    th.start()
    try:
        us = publish(duration_s, pub_node)
        time.sleep(0.5)
    finally:
        stop.set()
        th.join()
        ex.shutdown()
        pub_node.destroy_node()
        sub_node.destroy_node()
        rclpy.shutdown()
    return us, seen[0]


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('--duration', type=float, default=6.0, help='seconds per part (default 6)')
    p.add_argument('--subscriber', type=float, help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.subscriber is not None:
        subscriber_main(args.subscriber)
        return 0
    lease = lease_domain()
    os.environ['ROS_DOMAIN_ID'] = str(lease.domain_id)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    try:
        print(f'load average {os.getloadavg()[0]:.2f}; {args.duration:g} s per part at 1 kHz; '
              f'CPU us per message (all threads of the process)')
        wake = sleep_loop(args.duration)
        print(f'  sleep loop alone (floor)           {wake:7.1f} us per wake-up')
        pub_us, sub_us, n = two_processes(args.duration)
        print(f'  two processes: publisher           {pub_us:7.1f} us per message '
              f'({pub_us - wake:.1f} above the floor)')
        print(f'  two processes: subscriber          {sub_us:7.1f} us per message '
              f'({n} received, callback empty)')
        both, n1 = one_process(args.duration)
        print(f'  one process: publisher+subscriber  {both:7.1f} us per message '
              f'({n1} received; {both - wake:.1f} above the floor)')
        sends = 5 * (pub_us - wake)
        print(f'  the realtime suite, 11 receives and 5 sends per ms in four processes: '
              f'{(11 * sub_us + sends) / 1000:.2f} cores for delivery alone '
              f'(11 x subscriber + 5 x (publisher - floor))')
    finally:
        lease.release()
    return 0


if __name__ == '__main__':
    sys.exit(main())
