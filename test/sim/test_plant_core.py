"""The plant node's state logic without ROS: command checks, hold, refused steps."""

from __future__ import annotations

import math

import numpy as np

from fara_sim.nodes.plant_core import PlantCore
from fara_sim.plant.config import PlantConfig
from fara_sim.plant.node_config import PlantNodeConfig
from fara_sim.plant.uncertainty import Disturbance


def test_commands_are_validated_and_held() -> None:
    core = PlantCore(PlantConfig(), PlantNodeConfig(mode='lockstep'))
    assert core.accept([1.0, 2.0, 3.0], 0)
    for bad in ([math.nan, 0.0, 0.0], [0.0, math.inf, 0.0], [1.0, 2.0], [0.0] * 4, []):
        assert not core.accept(bad, 1)
    assert core.rejected_commands == 5
    np.testing.assert_array_equal(core.held_nm, [1.0, 2.0, 3.0])


def test_a_step_that_raises_is_refused_counted_and_never_propagates() -> None:
    # omega t overflows to inf from t = 1.8 s on, and math.sin(inf) raises ValueError (the
    # declared bounds refuse such an omega; the disturbance is swapped in behind them)
    core = PlantCore(PlantConfig(), PlantNodeConfig())
    core.plant.disturbance = Disturbance((4.0, 5.0, 6.0), 1e308)
    assert core.step(np.zeros(3))  # t = 0: omega t = 0, fine
    core.plant.step_count = 1800
    q, count = core.plant.q.copy(), core.plant.step_count
    assert not core.step(np.zeros(3))
    assert core.non_finite_states == 1 and core.last_refusal is not None
    assert 'ValueError' in core.last_refusal
    np.testing.assert_array_equal(core.plant.q, q)
    assert core.plant.step_count == count
    assert core.truth_nm() is None  # not computable: nothing is published


def test_a_step_to_a_non_finite_state_is_refused() -> None:
    core = PlantCore(PlantConfig(), PlantNodeConfig())
    core.plant.qd = np.array([1e300, 0.0, 0.0])  # viscous friction overflows within the step
    before = core.plant.q.copy()
    assert not core.step(np.zeros(3))
    assert core.last_refusal == 'non-finite state' and core.non_finite_states == 1
    np.testing.assert_array_equal(core.plant.q, before)
    assert np.isfinite(core.plant.applied_torque_nm).all()
