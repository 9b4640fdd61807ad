"""A lockstep ROS run in one process reproduces the offline closed loop (docs/interfaces.md)."""

from __future__ import annotations

import time

import numpy as np
import pytest
from ros_support import StateCollector

from fara_bringup.closed_loop import ClosedLoop
from fara_bringup.runs import load_run_config


@pytest.mark.ros
@pytest.mark.parametrize(('law', 'duration_s'), [('proposed', 1.0), ('smc', 1.0), ('nftsmc', 0.5)])
def test_lockstep_matches_offline_loop(ros, lockstep, record_property, law, duration_s):
    cfg = load_run_config(law)
    dt_ns = int(round(cfg.plant.dt_s * 1e9))
    n = int(round(duration_s / cfg.plant.dt_s))
    probe = ros.node('probe')
    states = StateCollector(probe, 'joint_states')
    estimates = StateCollector(probe, 'disturbance_estimate')
    references = StateCollector(probe, 'reference')
    plant, _, _ = lockstep(cfg)

    start = time.perf_counter()
    assert ros.spin_until(lambda: references.count() >= n and estimates.count() >= n, 60.0)
    wall_s = time.perf_counter() - start
    record_property('lockstep_wall_s', wall_s)
    print(f'{law}: {duration_s} s simulated in {wall_s:.3f} s wall ({duration_s / wall_s:.2f}x)')

    stamps = [k * dt_ns for k in range(n)]
    assert states.stamps()[:n] == stamps
    offline = ClosedLoop(cfg.plant, cfg.observer, cfg.controller).run(duration_s)
    q = states.field(0, stamps)
    assert np.max(np.abs(q - offline.q_rad)) <= 1e-9
    np.testing.assert_array_equal(q, offline.q_rad)  # in fact bit-exact
    np.testing.assert_array_equal(states.field(1, stamps), offline.qd_rad_s)
    np.testing.assert_array_equal(references.field(2, stamps), offline.tau_nm)
    np.testing.assert_array_equal(references.field(0, stamps), offline.q_ref_rad)
    np.testing.assert_array_equal(estimates.field(2, stamps), offline.psi_hat_nm)
    # effort of /joint_states k is the torque applied over [t_(k-1), t_k]
    np.testing.assert_array_equal(states.field(2, stamps[1:]), offline.tau_nm[:-1])
    assert plant.core.rejected_commands == 0
