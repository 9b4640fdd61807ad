"""A node as its own process, as ``ros2 run`` starts it: parameters file, Ctrl-C."""

from __future__ import annotations

import os
from pathlib import Path
import signal
import subprocess
import sys

import numpy as np
import pytest
from ros_support import StateCollector

from fara_bringup.registry import BY_STEM
from fara_studies.config_files import config_path


@pytest.mark.ros
def test_plant_process_reads_params_file_and_stops_on_sigint(ros):
    states = StateCollector(ros.node('probe'), 'joint_states')
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros.domain_id))
    cmd = [
        sys.executable, '-m', 'fara_sim.nodes.plant_node', '--ros-args',
        '--params-file', str(config_path('plant')), '-p', 'q0_rad:=[0.2, -0.1, 0.05]',
    ]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)
    try:
        # lockstep without a controller: state 0 is re-published at every command timeout
        assert ros.spin_until(lambda: 0 in states.by_ns, 30.0)
        np.testing.assert_array_equal(states.by_ns[0][0], [0.2, -0.1, 0.05])
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=10)
        assert proc.returncode == 0, out
        assert 'lockstep mode' in out
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


@pytest.mark.ros
@pytest.mark.slow
def test_killed_controller_and_observer_processes_never_take_the_plant_down(ros):
    from ros_support import watch_diagnostics
    from std_msgs.msg import Float64MultiArray

    from fara_common.ros.ros_params import to_overrides
    from fara_sim.nodes.plant_node import PlantNode

    commands = []
    probe = ros.node('probe')
    probe.create_subscription(Float64MultiArray, 'effort_controller/commands',
                              lambda msg: commands.append(list(msg.data)), 10)
    diag = watch_diagnostics(probe, 'fara_plant: loop')
    states = StateCollector(probe, 'joint_states')
    plant = ros.add(PlantNode(context=ros.context, parameter_overrides=to_overrides(
        {'mode': 'realtime', 'command_timeout_s': 0.2})))
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros.domain_id))
    procs = {  # the executables ros2 run starts (a module run with -m may have no main)
        name: subprocess.Popen(
            [str(Path(sys.executable).with_name(BY_STEM[name].executable)), '--ros-args',
             '--params-file', str(config_path(name))],
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        for name in ('observer', 'controller')
    }
    try:
        # the loop closes: commands flow and the plant leaves its start-up safe torque
        assert ros.spin_until(lambda: len(commands) > 200 and not plant.core.timed_out, 60.0)
        procs['controller'].kill()  # SIGKILL: no goodbye
        procs['controller'].wait(timeout=10)
        before = states.count()
        assert ros.spin_until(lambda: plant.core.timed_out, 5.0)
        assert ros.spin_until(lambda: diag.get('safe_torque_active') == 'True', 5.0)
        procs['observer'].kill()
        procs['observer'].wait(timeout=10)
        assert ros.spin_until(lambda: states.count() > before + 300, 10.0)  # still at ~1 kHz
        q, qd, effort = states.by_ns[states.stamps()[-1]]
        assert np.all(np.isfinite(q)) and np.all(np.isfinite(effort))
        assert plant.core.timeouts >= 1
    finally:
        for proc in procs.values():
            if proc.poll() is None:
                proc.kill()
            proc.wait()


@pytest.mark.ros
def test_flushing_to_a_reader_that_does_not_acknowledge_leaves_other_threads_running(ros):
    """A stopping node waits up to ACK_TIMEOUT_S for its readers' acknowledgements. rclpy's
    wait held the interpreter lock all that time: the realtime plant's loop thread stood still
    for 1 s at the end of every run whose reader did not answer (a 1.0 s stall in the bag)."""
    import threading
    import time

    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    from fara_common.ros.executor import ACK_TIMEOUT_S, flush_publishers

    reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    node = ros.node('flusher')
    pub = node.create_publisher(String, 'acks', reliable)
    reader = subprocess.Popen(
        [sys.executable, '-c', 'import rclpy, time\n'
         'from rclpy.node import Node\nfrom std_msgs.msg import String\n'
         'from rclpy.qos import QoSProfile, ReliabilityPolicy\n'
         'rclpy.init()\nn = Node("reader")\n'
         'n.create_subscription(String, "acks", lambda m: None, '
         'QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))\n'
         'rclpy.spin(n)\n'],
        env=dict(os.environ, ROS_DOMAIN_ID=str(ros.domain_id)))
    ticks = [0]
    done = threading.Event()

    def count() -> None:
        while not done.is_set():
            ticks[0] += 1
            time.sleep(0.001)

    counter = threading.Thread(target=count)
    try:
        assert ros.spin_until(lambda: pub.get_subscription_count() >= 1, 30.0)
        os.kill(reader.pid, signal.SIGSTOP)  # it acknowledges nothing from now on
        for _ in range(20):
            pub.publish(String(data='x' * 100))
        counter.start()
        start, before = time.monotonic(), ticks[0]
        flush_publishers([node])
        waited, ran = time.monotonic() - start, ticks[0] - before
    finally:
        done.set()
        if counter.is_alive():
            counter.join()
        reader.kill()
        reader.wait()
    assert waited >= ACK_TIMEOUT_S * 0.9  # it did wait (nothing was acknowledged)
    # the other thread ran through the wait (1 ms sleeps: ~1000 ticks a second here, a
    # loaded machine gives it far more than 20); with the lock held it ran once
    assert ran > 20, (ran, waited)
