"""``fara_control``: the observer and a controller in one process drive the plant exactly as
the two separate nodes do (a lockstep run reproduces the offline loop to the bit), and stop
cleanly on SIGINT."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import numpy as np
import pytest
from ros_support import StateCollector

from fara_common.ros.ros_params import to_overrides
from fara_sim.nodes.plant_node import PlantNode
from fara_studies.closed_loop import ClosedLoop
from fara_studies.config_files import config_path
from fara_studies.run_config import load_run_config

FARA_CONTROL = [sys.executable, '-m', 'fara_controller.nodes.composed']


@pytest.mark.ros
@pytest.mark.parametrize('law', [None, 'smc'])
def test_fara_control_reproduces_the_offline_loop_and_stops_on_sigint(ros, law) -> None:
    cfg = load_run_config(law or 'proposed')
    n = 300
    references = StateCollector(ros.node('probe'), 'reference')
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros.domain_id))
    cmd = [*FARA_CONTROL, *(['--law', law] if law else []), '--ros-args',
           '--params-file', str(config_path('observer')),
           '--params-file', str(config_path('controller')), '-p', 'use_sim_time:=true']
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)
    try:
        # step 0 waits for both readers of joint_states in the composed process
        plant = ros.add(PlantNode(context=ros.context, parameter_overrides=to_overrides(
            {**cfg.raw['plant'], 'mode': 'lockstep', 'min_subscribers': 2})))
        assert ros.spin_until(lambda: references.count() >= n, 120.0)
        offline = ClosedLoop(cfg.plant, cfg.observer, cfg.controller).run(n * cfg.plant.dt_s)
        stamps = [k * 1_000_000 for k in range(n)]
        np.testing.assert_array_equal(references.field(2, stamps), offline.tau_nm)
        assert plant.core.sources.foreign == 0  # fara_controller / fara_smc: followed
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=30)
        assert proc.returncode == 0, out
        assert 'Traceback' not in out
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
