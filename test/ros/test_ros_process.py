"""A node as its own process, as ``ros2 run`` starts it: parameters file, Ctrl-C."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import numpy as np
import pytest
from ros_support import StateCollector

from fara_bringup.config_files import config_path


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
