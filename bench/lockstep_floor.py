"""The ROS floor under an in-process lockstep step (not a test): the suite's topology with
callbacks that do nothing but pass the step on.

Five nodes in one process on rclpy's EventsExecutor, as ``fara run`` without ``--processes``
builds them: a "plant" that publishes a 3-joint ``sensor_msgs/JointState`` state and ground
truth (and ``/clock`` every ``--clock-every`` steps) when a command arrives, an "observer" that
answers each state with an estimate and also takes the commands, a "controller" that answers
each estimate with a command and a reference and also takes the states, and a "recorder" that
takes all five topics and ``/clock``; the observer and controller take ``/clock`` too. Every
message is published and taken as CDR bytes (raw), with the suite's QoS (reliable; publishers
depth 5000, the recorder depth 10000). No model, no observer, no control law, no bag.

Spinning: ``--spin sliced`` (the default) runs the executor as the suite's nodes do
(:class:`fara_common.ros.executor.SlicedSpin`: every event of a 10 ms slice in one call, a
steady timer ending the slice); ``--spin once`` calls ``spin_once`` per event, as the suite did
before (each call a round trip through Python).

What it prints: wall and CPU time per step (us) and the real-time factor this floor allows at a
1 ms control period, for the topology as it is and without the recorder's subscriptions.
``bench/ros_bench.py``'s in-process figure divided into this shows how much of a step is the
suite's own Python.

    .venv/bin/python bench/lockstep_floor.py [--steps 10000] [--clock-every 10]
        [--spin sliced|once]

Takes a ROS domain of its own (fara_bringup.domains), localhost discovery.
"""

from __future__ import annotations

import argparse
import os
import time
from typing import Any

from fara_bringup.domains import lease_domain

JOINTS = ['joint1', 'joint2', 'joint3']


def floor_messages() -> tuple[bytes, bytes, bytes, Any, Any, Any]:
    """The floor's messages as CDR bytes (a 3-joint state, a command, a ``/clock``) and its QoS
    (publishers, the loop's subscriptions, the recorder's), as the suite has them."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    js = JointState(name=JOINTS, position=[0.1] * 3, velocity=[0.2] * 3, effort=[0.3] * 3)
    state, command = serialize_message(js), serialize_message(Float64MultiArray(data=[1.0] * 3))
    clock = serialize_message(Clock())
    pub_qos = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
    sub_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
    rec_qos = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)
    return state, command, clock, pub_qos, sub_qos, rec_qos


def measure(steps: int, clock_every: int, recorder: bool, domain_id: int,
            spin: str = 'sliced') -> tuple[float, float]:
    """(wall us, CPU us) per lockstep step of the floor topology."""
    import rclpy
    from rclpy.context import Context
    from rclpy.experimental import EventsExecutor
    from rclpy.node import Node
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    state, command, clock, pub_qos, sub_qos, rec_qos = floor_messages()
    context = Context()
    rclpy.init(context=context, args=[], domain_id=domain_id)
    executor = EventsExecutor(context=context)
    nodes = [Node(n, context=context) for n in ('plant', 'observer', 'controller', 'recorder')]
    plant, observer, controller, rec = nodes
    try:
        p_state = plant.create_publisher(JointState, 'joint_states', pub_qos)
        p_truth = plant.create_publisher(JointState, 'disturbance_truth', pub_qos)
        p_clock = plant.create_publisher(Clock, '/clock', pub_qos)
        o_est = observer.create_publisher(JointState, 'disturbance_estimate', pub_qos)
        c_cmd = controller.create_publisher(Float64MultiArray, 'commands', pub_qos)
        c_ref = controller.create_publisher(JointState, 'reference', pub_qos)
        done = [0]

        def publish_step() -> None:
            if done[0] % clock_every == 0:
                p_clock.publish(clock)
            p_state.publish(state)
            p_truth.publish(state)

        def on_command(_data: bytes) -> None:
            done[0] += 1
            if done[0] < steps:
                publish_step()

        def on_estimate(_data: bytes) -> None:
            c_cmd.publish(command)
            c_ref.publish(state)

        def ignore(_data: bytes) -> None:
            pass

        plant.create_subscription(Float64MultiArray, 'commands', on_command, sub_qos, raw=True)
        observer.create_subscription(JointState, 'joint_states', lambda _d: o_est.publish(state),
                                     sub_qos, raw=True)
        observer.create_subscription(Float64MultiArray, 'commands', ignore, sub_qos, raw=True)
        controller.create_subscription(JointState, 'joint_states', ignore, sub_qos, raw=True)
        controller.create_subscription(JointState, 'disturbance_estimate', on_estimate, sub_qos,
                                       raw=True)
        for node in (observer, controller):
            node.create_subscription(Clock, '/clock', ignore, sub_qos, raw=True)
        if recorder:
            for topic, kind in (('joint_states', JointState), ('disturbance_truth', JointState),
                                ('disturbance_estimate', JointState),
                                ('commands', Float64MultiArray), ('reference', JointState),
                                ('/clock', Clock)):
                rec.create_subscription(kind, topic, ignore, rec_qos, raw=True)
        if spin == 'sliced':
            from fara_common.ros.executor import SlicedSpin

            sliced = SlicedSpin(executor, rec, 0.01)

            def spin_some() -> None:
                sliced.spin()
        else:
            def spin_some() -> None:
                executor.spin_once(timeout_sec=1.0)
        for node in nodes:
            executor.add_node(node)
        end = time.monotonic() + 2.0  # discovery and matching
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        wall0, cpu0 = time.monotonic(), time.process_time()
        publish_step()
        while done[0] < steps:
            spin_some()
        wall, cpu = time.monotonic() - wall0, time.process_time() - cpu0
    finally:
        for node in nodes:
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown(context=context)
    return wall / steps * 1e6, cpu / steps * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--steps', type=int, default=10000, help='lockstep steps per run')
    parser.add_argument('--clock-every', type=int, default=10,
                        help='steps per /clock message (10: the plant\'s default clock_period_s '
                             'of 0.01 s at dt_s = 0.001 s)')
    parser.add_argument('--spin', choices=('sliced', 'once'), default='sliced',
                        help='how the executor is run (see above)')
    args = parser.parse_args()
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    for recorder in (True, False):
        with lease_domain() as lease:
            wall, cpu = measure(args.steps, args.clock_every, recorder, lease.domain_id,
                                args.spin)
        label = 'with the recorder\'s subscriptions' if recorder else 'without the recorder'
        print(f'floor {label:<36} {wall:6.1f} us/step wall, {cpu:6.1f} us CPU, '
              f'real-time factor ceiling {1000.0 / wall:5.1f}')


if __name__ == '__main__':
    main()
