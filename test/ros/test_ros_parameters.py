"""Parameters through the parameter services, as ``ros2 param set/get`` uses them."""

from __future__ import annotations

import numpy as np
import pytest
from ros_support import ParamClient, StateCollector, watch_diagnostics
from std_msgs.msg import Float64MultiArray

from fara_common.model.robot import RobotModel
from fara_common.ros import qos
from fara_common.units import NS_PER_S
from fara_controller.config import controller_setup
from fara_controller.nodes.controller_node import ControllerNode
from fara_observer.nodes.observer_node import ObserverNode
from fara_sim.nodes.plant_node import PlantNode
from fara_studies.run_config import load_run_config

REJECTED = [
    ('proposed.rho1', 0.4, ['proposed.rho1', 'out of range', '0.5']),
    ('proposed.rho1', 1.0, ['proposed.rho1 must be > 0.5 and < 1, got 1']),
    ('proposed.mu1', 1.0, ['mu1 must be > 1']),
    ('proposed.kappa2', 0.0, ['proposed.kappa2', 'out of range']),
    ('proposed.kappa1', 1e308, ['proposed.kappa1', 'out of range']),
    ('nftsmc.q', 4, ['odd']),
    ('nftsmc.q', 9, ['1 < q/p < 2']),
    ('smc.kappa3', -1.0, ['smc.kappa3', 'out of range']),
    ('controller', 'pid', ['controller must be one of proposed, smc, nftsmc']),
    ('torque_limits_nm', [100.0, 100.0], ['torque_limits_nm']),
    ('torque_limits_nm', [100.0, 100.0, -1.0], ['torque_limits_nm must be > 0 and <= 10000']),
    ('smc.psi3', 5, ['Wrong parameter type']),
]


@pytest.mark.ros
def test_invalid_parameters_are_rejected_with_reasons(ros):
    ros.add(ControllerNode(context=ros.context))
    ros.add(ObserverNode(context=ros.context))
    ros.add(PlantNode(context=ros.context))
    client_node = ros.node('param_client')
    ctl = ParamClient(ros, client_node, 'fara_controller')
    for name, value, phrases in REJECTED:
        before = ctl.get(name)
        result = ctl.set(name, value)
        assert not result.successful, (name, value)
        for phrase in phrases:
            assert phrase in result.reason, (name, value, result.reason)
        assert ctl.get(name) == before, name

    # valid changes are taken; q and p that only fit together are set atomically
    assert ctl.set('smc.kappa4', 12.5).successful
    assert ctl.get('smc.kappa4') == 12.5
    assert not ctl.set('nftsmc.q', 7).successful  # 7/3 > 2 with the current p
    # one SetParameters call checks each against the other's current value (as documented)
    assert [r.successful for r in ctl.set_many({'nftsmc.q': 7, 'nftsmc.p': 5})] == [False, False]
    assert (ctl.get('nftsmc.q'), ctl.get('nftsmc.p')) == (5, 3)
    assert ctl.set_atomically({'nftsmc.q': 7, 'nftsmc.p': 5}).successful
    assert (ctl.get('nftsmc.q'), ctl.get('nftsmc.p')) == (7, 5)

    obs = ParamClient(ros, client_node, 'fara_observer')
    result = obs.set('xi1', 0.0)
    assert not result.successful and 'xi1 out of range' in result.reason
    assert obs.set('xi2', 50.0).successful

    plant = ParamClient(ros, client_node, 'fara_plant')
    result = plant.set('dt_s', 0.002)
    assert not result.successful and 'read-only' in result.reason
    result = plant.set('mode', 'realtime')
    assert not result.successful and 'read-only' in result.reason
    result = plant.set('safe_damping_nms', [1.0, -1.0, 1.0])
    assert not result.successful and 'safe_damping_nms' in result.reason
    assert plant.get('safe_damping_nms') == [5.0, 5.0, 5.0]


@pytest.mark.ros
def test_live_controller_swap_through_parameter_service(ros, lockstep):
    cfg = load_run_config('proposed')
    probe = ros.node('probe')
    states = StateCollector(probe, 'joint_states')
    estimates = StateCollector(probe, 'disturbance_estimate')
    references = StateCollector(probe, 'reference')
    commands: list[list[float]] = []
    probe.create_subscription(
        Float64MultiArray, 'effort_controller/commands',
        lambda msg: commands.append(list(msg.data)), qos.STATE_QOS,
    )
    diag = watch_diagnostics(probe, 'fara_controller: law')
    lockstep(cfg)
    assert ros.spin_until(lambda: references.count() >= 200 and diag, 30.0)
    assert diag['controller'] == 'proposed'

    client = ParamClient(ros, ros.node('param_client'), 'fara_controller')
    requested_at = max(references.stamps())
    assert client.set('controller', 'smc').successful
    assert ros.spin_until(lambda: diag.get('controller') == 'smc', 10.0)
    after = references.count()
    assert ros.spin_until(lambda: references.count() >= after + 200, 30.0)

    # every command of the run is finite and within the limits, whichever law produced it
    limits = np.array(cfg.controller.config.torque_limits_nm)
    tau = np.array(commands)
    assert np.isfinite(tau).all() and (np.abs(tau) <= limits).all()

    # each published torque is exactly what one of the two laws gives for that sample, and
    # the law switches once, after the request, from proposed to smc
    model = RobotModel()
    laws = {name: controller_setup({**cfg.raw['controller'], 'controller': name})
            .make_controller(model) for name in ('proposed', 'smc')}
    used = []
    for ns in references.stamps():
        if ns not in states.by_ns or ns not in estimates.by_ns:
            continue
        q, qd, _ = states.by_ns[ns]
        psi_hat = estimates.by_ns[ns][2]
        published = references.by_ns[ns][2]
        match = [name for name, c in laws.items()
                 if np.array_equal(c.step(q, qd, ns / NS_PER_S, psi_hat)[1].tau_nm,
                                   published)]
        assert len(match) >= 1, ns
        used.append((ns, match[0]))
    names = [name for _, name in used]
    switch = names.index('smc')
    assert set(names[:switch]) == {'proposed'} and set(names[switch:]) == {'smc'}
    assert used[switch][0] > requested_at
    assert len(names) - switch >= 200
