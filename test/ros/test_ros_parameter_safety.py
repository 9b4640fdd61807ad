"""Every parameter of every node set to NaN, +-inf, 0, -1 and 1e308 at run time, through the
parameter services: each set is accepted exactly when the declaration accepts it, and the
nodes stay alive with finite output (a lockstep run goes on stepping after every batch).

One node set-up for the whole test; each hostile value goes to each node in one SetParameters
request (every parameter set on its own, in order, as ``ros2 param set`` would one by one).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rclpy.parameter import Parameter
from ros_support import ParamClient, StateCollector
from std_msgs.msg import Float64MultiArray

from fara_common.errors import DomainError
from fara_common.parameters import ParamSpec, specs
from fara_common.ros import qos
from fara_controller.config import controller_setup, controller_specs
from fara_observer.config import observer_setup, observer_specs
from fara_recorder.nodes.recorder_node import RecorderConfig, RecorderNode, recorder_config
from fara_sim.plant.node_config import (
    plant_config,
    plant_node_config,
    plant_node_specs,
    plant_specs,
)
from fara_studies.run_config import load_run_config
from ros_harness import RosHarness

HOSTILE = (math.nan, math.inf, -math.inf, 0.0, -1.0, 1e308)
STEPS_AFTER = 20
"""Lockstep steps the run must take after each batch of sets."""

Validator = Callable[[Mapping[str, Any]], Any]


def shaped(spec: ParamSpec, v: float) -> Any:
    """``v`` in the spec's shape: an int where the spec is an int and ``v`` is one, a list of
    the spec's length for lists; otherwise a double (which rclpy rejects as the wrong type)."""
    one: Any = int(v) if spec.kind == 'int' and abs(v) < 2**63 and v.is_integer() else v
    return [one] * spec.length[0] if spec.is_list and spec.length else one


def expected(validate: Validator, current: dict[str, Any], spec: ParamSpec, value: Any) -> bool:
    """Whether the declaration accepts ``value`` for ``spec`` given the node's other values."""
    if spec.read_only:
        return False
    try:
        validate({**current, spec.name: value})
    except DomainError:
        return False
    return True


@pytest.mark.ros
def test_hostile_values_at_run_time_keep_every_node_alive_and_finite(
    ros: RosHarness, lockstep: Callable[..., Any], tmp_path: Path
) -> None:
    cfg = load_run_config('proposed')
    probe = ros.node('probe')
    states = StateCollector(probe, 'joint_states')
    estimates = StateCollector(probe, 'disturbance_estimate')
    commands: list[list[float]] = []
    probe.create_subscription(Float64MultiArray, 'effort_controller/commands',
                              lambda msg: commands.append(list(msg.data)), qos.STATE_QOS)
    lockstep(cfg)
    recorder = ros.add(RecorderNode(context=ros.context, parameter_overrides=[
        Parameter('bag_path', value=str(tmp_path / 'bag'))]))
    assert ros.spin_until(lambda: states.count() >= 50 and estimates.count() >= 50, 30.0)

    plant_raw = dict(cfg.raw['plant'])
    node_names = {s.name for s in plant_node_specs()}
    # (node, spec, validator, the values that validator sees)
    groups: list[tuple[str, list[ParamSpec], Validator, dict[str, Any]]] = [
        ('fara_plant', plant_specs(), plant_config,
         {k: v for k, v in plant_raw.items() if k not in node_names}),
        ('fara_plant', plant_node_specs(), plant_node_config,
         {k: v for k, v in plant_raw.items() if k in node_names}),
        ('fara_observer', observer_specs(), observer_setup, dict(cfg.raw['observer'])),
        ('fara_controller', controller_specs(), controller_setup, dict(cfg.raw['controller'])),
        ('fara_recorder', specs(RecorderConfig), recorder_config,
         {'bag_path': str(tmp_path / 'bag')}),
    ]
    client_node = ros.node('param_client')
    clients = {name: ParamClient(ros, client_node, name) for name, *_ in groups}
    mismatches: list[tuple[str, Any, bool]] = []
    accepted: list[tuple[str, Any]] = []
    for v in HOSTILE:
        for node, group, validate, current in groups:
            values = {s.name: shaped(s, v) for s in group}
            results = clients[node].set_many(values)
            for spec, result in zip(group, results):
                value = values[spec.name]
                want = expected(validate, current, spec, value)
                if result.successful != want:
                    mismatches.append((spec.name, value, result.successful))
                if result.successful:
                    current[spec.name] = value
                    accepted.append((spec.name, value))
        # the nodes hold exactly the values the declaration accepted
        for node, group, _, current in groups:
            held = clients[node].get_many([s.name for s in group])
            assert {k: held[k] for k in current if k in held} == {
                k: v for k, v in current.items() if k in held}, node
        n_states, n_est, n_cmd = states.count(), estimates.count(), len(commands)
        assert ros.spin_until(
            lambda n=n_states, e=n_est, c=n_cmd: states.count() >= n + STEPS_AFTER
            and estimates.count() >= e + STEPS_AFTER and len(commands) >= c + STEPS_AFTER,
            30.0), f'the lockstep run stopped after the sets of {v!r}'
        last = states.stamps()[-STEPS_AFTER:]
        for i in range(3):
            assert np.isfinite(states.field(i, last)).all(), v
        assert np.isfinite(estimates.field(2, estimates.stamps()[-STEPS_AFTER:])).all(), v
        assert np.isfinite(np.array(commands[-STEPS_AFTER:])).all(), v
    assert not mismatches
    # nothing non-finite or huge got in; some zeros and negatives did (they are meaningful)
    flat = [x for _, value in accepted for x in (value if isinstance(value, list) else [value])]
    assert all(math.isfinite(x) and abs(x) <= 1 for x in flat)
    assert {name for name, _ in accepted} >= {'disturbance_amplitude_nm', 'coulomb_nm',
                                              'reference_amplitude_rad'}
    assert recorder.received_counts()['/joint_states'] > 0
