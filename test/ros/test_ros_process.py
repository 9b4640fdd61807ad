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
