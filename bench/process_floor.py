"""Each node's CPU per lockstep step in ``fara run --processes`` beside a bare node with the
same subscriptions and publishers (not a test).

The floor is ``bench/lockstep_floor.py``'s topology split into processes as ``--processes``
starts them: a "plant" that publishes a 3-joint ``sensor_msgs/JointState`` state and ground
truth (and ``/clock`` every 10 steps) when a command arrives, an "observer" that answers each
state with an estimate and takes the commands (for the first 1000 steps, as the observer lets
them go once the states carry their effort), a "controller" that answers each estimate with a
command and a reference and takes the states, a "recorder" that takes every topic, and a
"monitor" that takes the states (``fara run``'s gate subscription, which stays all run); the
observer and controller take ``/clock`` too. Raw CDR bytes, the suite's QoS
(reliable; publishers depth 5000, the recorder depth 10000), rclpy's EventsExecutor in
:class:`fara_common.ros.executor.SlicedSpin` slices; no model, no law, no bag. Each process
reports its CPU time (``time.process_time``, every thread) from its first message to its last
(the monitor's is not compared: ``fara run`` is not a node of the suite).

The suite: ``fara run --processes`` lockstep, recording, the proposed law, ``--short`` and
``--long`` steps; each node's CPU per step is the difference of the two runs' CPU (the start-up
and the bag's summary cancel) over the difference of steps. Both are measured in one run,
alternating, ``--rounds`` times; the goal is suite / floor <= 2 for every node.

    .venv/bin/python bench/process_floor.py [--rounds 2] [--steps 5000] [--short 2000]
        [--long 7000]

Takes ROS domains of its own (fara_bringup.domains), localhost discovery.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import statistics
import subprocess
import sys
import tempfile
import time

from fara_bringup.domains import lease_domain
from lockstep_floor import floor_messages

ROLES = ('plant', 'observer', 'controller', 'recorder')
"""The roles compared with the suite's nodes."""
COMMANDS_RELEASE = 1000
"""Steps after which the floor observer drops its command subscription (the observer's
``COMMANDS_RELEASE_STATES``)."""
QUIET_S = 5.0
"""A role that has taken nothing for this long (wall s) after its first message ends."""


def role_main(role: str, steps: int) -> None:
    """One node of the floor in this process; prints ``{"cpu_s": .., "steps": ..}``."""
    import rclpy
    from rclpy.context import Context
    from rclpy.experimental import EventsExecutor
    from rclpy.node import Node
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from fara_common.ros.executor import SlicedSpin

    state, command, clock, pub_qos, sub_qos, rec_qos = floor_messages()
    context = Context()
    rclpy.init(context=context, args=[])
    node = Node(role, context=context)
    executor = EventsExecutor(context=context)
    count, first = [0], [0.0, 0.0]  # steps seen; (CPU, wall) at the first message
    last = [time.monotonic()]
    at_last = [0.0, 0.0]  # (CPU, wall) at the last step message

    def seen() -> None:
        if not count[0]:
            first[:] = time.process_time(), time.monotonic()
        count[0] += 1
        last[0] = time.monotonic()
        at_last[:] = time.process_time(), last[0]

    def ignore(_data: bytes) -> None:
        last[0] = time.monotonic()

    if role == 'plant':
        p_state = node.create_publisher(JointState, 'joint_states', pub_qos)
        p_truth = node.create_publisher(JointState, 'disturbance_truth', pub_qos)
        p_clock = node.create_publisher(Clock, '/clock', pub_qos)

        def publish_step() -> None:
            if count[0] % 10 == 0:
                p_clock.publish(clock)
            p_state.publish(state)
            p_truth.publish(state)

        def on_command(_data: bytes) -> None:
            seen()
            if count[0] < steps:
                publish_step()

        node.create_subscription(Float64MultiArray, 'commands', on_command, sub_qos, raw=True)
    elif role == 'observer':
        o_est = node.create_publisher(JointState, 'disturbance_estimate', pub_qos)

        commands = [node.create_subscription(Float64MultiArray, 'commands', ignore, sub_qos,
                                             raw=True)]

        def on_state(_data: bytes) -> None:
            seen()
            o_est.publish(state)
            if count[0] == COMMANDS_RELEASE and commands:
                node.destroy_subscription(commands.pop())

        node.create_subscription(JointState, 'joint_states', on_state, sub_qos, raw=True)
    elif role == 'monitor':
        node.create_subscription(JointState, 'joint_states', lambda _d: seen(), sub_qos,
                                 raw=True)
    elif role == 'controller':
        c_cmd = node.create_publisher(Float64MultiArray, 'commands', pub_qos)
        c_ref = node.create_publisher(JointState, 'reference', pub_qos)

        def on_estimate(_data: bytes) -> None:
            seen()
            c_cmd.publish(command)
            c_ref.publish(state)

        node.create_subscription(JointState, 'joint_states', ignore, sub_qos, raw=True)
        node.create_subscription(JointState, 'disturbance_estimate', on_estimate, sub_qos,
                                 raw=True)
    else:
        def on_state(_data: bytes) -> None:
            seen()

        for topic, kind in (('disturbance_truth', JointState),
                            ('disturbance_estimate', JointState),
                            ('commands', Float64MultiArray), ('reference', JointState),
                            ('/clock', Clock)):
            node.create_subscription(kind, topic, ignore, rec_qos, raw=True)
        node.create_subscription(JointState, 'joint_states', on_state, rec_qos, raw=True)
    if role in ('observer', 'controller'):
        node.create_subscription(Clock, '/clock', ignore, sub_qos, raw=True)
    sliced = SlicedSpin(executor, node, 0.01)
    executor.add_node(node)
    try:
        if role == 'plant':  # every other node matched, then the first step
            give_up = time.monotonic() + 60.0
            while (node.count_subscribers('joint_states') < 4
                   or node.count_publishers('commands') < 1):
                if time.monotonic() > give_up:
                    raise SystemExit('process_floor.py: the floor nodes did not match in 60 s')
                sliced.spin()
            end = time.monotonic() + 1.0
            while time.monotonic() < end:
                sliced.spin()
            publish_step()
        while count[0] < steps and time.monotonic() - last[0] < QUIET_S + 60.0 * (not count[0]):
            sliced.spin()
        cpu, wall = at_last[0] - first[0], at_last[1] - first[1]
    finally:
        executor.remove_node(node)
        node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown(context=context)
    print(json.dumps({'cpu_s': cpu, 'wall_s': wall, 'steps': count[0]}), flush=True)


def floor_round(steps: int) -> dict[str, float]:
    """CPU us per step of each floor process (four processes on one leased domain)."""
    with lease_domain() as lease:
        env = dict(os.environ, ROS_DOMAIN_ID=str(lease.domain_id))
        procs = {r: subprocess.Popen([sys.executable, __file__, '--role', r, '--steps',
                                      str(steps)], env=env, stdout=subprocess.PIPE, text=True)
                 for r in ('monitor', *reversed(ROLES))}
        out = {}
        try:
            for role, proc in procs.items():
                try:
                    stdout, _ = proc.communicate(timeout=600)
                except subprocess.TimeoutExpired:
                    raise SystemExit(f'process_floor.py: the floor {role} did not end') from None
                if proc.returncode:
                    raise SystemExit(f'process_floor.py: the floor {role} failed '
                                     f'(status {proc.returncode})')
                rec = json.loads(stdout.strip().splitlines()[-1])
                if role in ROLES and rec['steps'] < steps - 1:  # the monitor takes the newest
                    raise SystemExit(f'process_floor.py: the floor {role} took '
                                     f'{rec["steps"]} of {steps} steps')
                if role in ROLES:
                    out[role] = rec['cpu_s'] / rec['steps'] * 1e6
        finally:
            for proc in procs.values():
                if proc.poll() is None:
                    proc.kill()
                    proc.wait()
    return out


def suite_cpu(steps: int, tmp: Path, law: str) -> dict[str, float]:
    """CPU s of each process of a lockstep ``fara run --processes`` of ``steps`` steps."""
    from fara_bringup.bringup import RunRequest, run

    bag = Path(tempfile.mkdtemp(dir=tmp)) / 'bag'
    with lease_domain() as lease:
        out = run(RunRequest(law, 'lockstep', steps / 1000.0, bag, domain_id=lease.domain_id),
                  processes=True)
    return dict(out.cpu_s)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rounds', type=int, default=2)
    parser.add_argument('--steps', type=int, default=5000, help='steps of a floor run')
    parser.add_argument('--short', type=int, default=2000, help='steps of the short suite run')
    parser.add_argument('--long', type=int, default=7000, help='steps of the long suite run')
    parser.add_argument('--law', default='proposed')
    parser.add_argument('--role', choices=(*ROLES, 'monitor'), help=argparse.SUPPRESS)
    args = parser.parse_args()
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    if args.role:
        role_main(args.role, args.steps)
        return
    tmp = Path(tempfile.mkdtemp(prefix='fara-process-floor-'))
    n = args.long - args.short
    ratios: dict[str, list[float]] = {r: [] for r in ROLES}
    for r in range(args.rounds):
        floor = floor_round(args.steps)
        long, short = suite_cpu(args.long, tmp, args.law), suite_cpu(args.short, tmp, args.law)
        suite = {k: (long[k] - short[k]) / n * 1e6 for k in ROLES}
        print(f'round {r + 1}: CPU us per step, suite / floor:', flush=True)
        for k in ROLES:
            ratios[k].append(suite[k] / floor[k])
            print(f'  {k:<10} suite {suite[k]:6.1f}  floor {floor[k]:6.1f}  '
                  f'{suite[k] / floor[k]:4.2f}x', flush=True)
    print(f'suite / floor over {args.rounds} rounds (goal <= 2 for every node): ' + ', '.join(
        f'{k} best {min(v):.2f} median {statistics.median(v):.2f}' for k, v in ratios.items()))
    print(f'load average at the end: {os.getloadavg()[0]:.1f}')


if __name__ == '__main__':
    main()
