"""A lockstep ROS run in one process reproduces the offline closed loop (docs/interfaces.md)."""

from __future__ import annotations

import time

import numpy as np
import pytest
from ros_support import StateCollector, with_sim_time

from fara_common.ros.ros_params import to_overrides
from fara_controller.nodes.controller_node import ControllerNode
from fara_observer.nodes.observer_node import ObserverNode
from fara_sim.nodes.plant_node import PlantNode
from fara_studies.closed_loop import ClosedLoop
from fara_studies.run_config import load_run_config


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


@pytest.mark.ros
def test_late_joining_controller_picks_up_and_stays_exact(ros):
    cfg = load_run_config('proposed')
    n = 300
    states = StateCollector(ros.node('probe'), 'joint_states')
    plant = ros.add(PlantNode(context=ros.context, parameter_overrides=to_overrides(
        {**cfg.raw['plant'], 'mode': 'lockstep', 'command_timeout_s': 0.05})))
    ros.add(ObserverNode(context=ros.context,
                         parameter_overrides=with_sim_time(cfg.raw['observer'])))
    # no controller yet: the plant waits at state 0, re-sending it after each timeout
    assert ros.spin_until(lambda: plant.core.timeouts >= 2, 10.0)
    assert states.stamps() == [0]
    ros.add(ControllerNode(context=ros.context,
                           parameter_overrides=with_sim_time(cfg.raw['controller'])))
    assert ros.spin_until(lambda: states.count() >= n, 30.0)
    stamps = states.stamps()[:n]
    offline = ClosedLoop(cfg.plant, cfg.observer, cfg.controller).run(n * cfg.plant.dt_s)
    np.testing.assert_array_equal(states.field(0, stamps), offline.q_rad)


@pytest.mark.ros
def test_lockstep_with_encoder_publishes_measured_state_and_true_state(ros, lockstep):
    cfg = load_run_config('proposed', encoder_bits=12)
    n = 300
    probe = ros.node('probe')
    states = StateCollector(probe, 'joint_states')
    truth = StateCollector(probe, 'disturbance_truth')
    references = StateCollector(probe, 'reference')
    lockstep(cfg)
    assert ros.spin_until(lambda: references.count() >= n and truth.count() >= n, 30.0)
    stamps = references.stamps()[:n]
    offline = ClosedLoop(cfg.plant, cfg.observer, cfg.controller).run(n * cfg.plant.dt_s)
    np.testing.assert_array_equal(truth.field(0, stamps), offline.q_rad)  # true state
    np.testing.assert_array_equal(references.field(2, stamps), offline.tau_nm)
    quantum = 2 * np.pi / 2**12
    q_meas = states.field(0, stamps)
    np.testing.assert_allclose(q_meas / quantum, np.round(q_meas / quantum), atol=1e-6)
    assert np.max(np.abs(q_meas - offline.q_rad)) <= quantum / 2 + 1e-12


@pytest.mark.ros
def test_a_non_default_observer_file_keeps_lockstep_parity(ros, lockstep, tmp_path):
    """observer.yaml with a shorter nominal sample period (two observer sub-steps a state):
    the node runs it, and so does the offline loop (it takes the observer's whole setup, not
    only its gains); with the default input handling the estimates would differ."""
    import shutil

    from fara_observer.config import ObserverSetup
    from fara_studies.config_files import config_dir

    for name in ('plant', 'controller', 'recorder'):
        shutil.copy(config_dir() / f'{name}.yaml', tmp_path / f'{name}.yaml')
    text = (config_dir() / 'observer.yaml').read_text()
    assert '    period_s: 0.001\n' in text
    (tmp_path / 'observer.yaml').write_text(text.replace('    period_s: 0.001\n',
                                                         '    period_s: 0.0005\n'))
    cfg = load_run_config('proposed', config_dir=tmp_path)
    assert cfg.observer.core.period_s == 0.0005
    n = 300
    estimates = StateCollector(ros.node('probe'), 'disturbance_estimate')
    lockstep(cfg)
    assert ros.spin_until(lambda: estimates.count() >= n, 60.0)
    stamps = [k * 1_000_000 for k in range(n)]
    offline = ClosedLoop(cfg.plant, cfg.observer, cfg.controller).run(n * cfg.plant.dt_s)
    np.testing.assert_array_equal(estimates.field(2, stamps), offline.psi_hat_nm)
    default = ClosedLoop(cfg.plant, ObserverSetup(cfg.observer.gains, type(cfg.observer.core)()),
                         cfg.controller).run(n * cfg.plant.dt_s)
    assert not np.array_equal(default.psi_hat_nm, offline.psi_hat_nm)


@pytest.mark.ros
def test_the_lockstep_loop_goes_on_after_a_foreign_state_of_stamp_0(ros, lockstep):
    """One foreign /joint_states of stamp 0 at t = 2 s: the observer and the controller
    re-initialise on it (a stamp far back) and then drop the plant's next state as 2 s ahead.
    The plant re-sends only that one state; its repeats confirm the timeline and the loop
    goes on (it stood still until the run gave up). The run is void all the same: fara run
    fails on the foreign publisher (test_run_integrity)."""
    from sensor_msgs.msg import JointState

    from fara_common.ros import messages as m
    from fara_common.ros.qos import STATE_QOS

    cfg = load_run_config('proposed')
    outside = ros.node('stray_joint_states')
    stray = outside.create_publisher(JointState, 'joint_states', STATE_QOS)
    plant, obs, ctl = lockstep(cfg, {'command_timeout_s': 0.05})
    assert ros.spin_until(lambda: plant.core.plant.time_ns >= 2_000_000_000, 60.0)
    msg = JointState(name=['joint1', 'joint2', 'joint3'], position=[0.0] * 3,
                     velocity=[0.0] * 3, effort=[0.0] * 3)
    m.set_stamp(msg.header.stamp, 0)
    restarts = obs.core.stamp_restarts

    def again() -> None:  # the observer keeps the newest state only: until it took this one
        if obs.core.stamp_restarts == restarts:
            stray.publish(msg)

    outside.create_timer(0.02, again)
    assert ros.spin_until(lambda: obs.core.stamp_restarts > restarts, 10.0)  # it took it
    at = plant.core.plant.time_ns
    assert ros.spin_until(lambda: plant.core.plant.time_ns >= at + 500_000_000, 20.0), (
        plant.core.plant.time_ns, obs.core.forward_stamps, ctl.core.forward_stamps)
    assert obs.core.stamp_restarts >= restarts + 2  # stamp 0, then the confirmed timeline
