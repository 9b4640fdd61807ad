"""The plant node's state logic without ROS: command checks, hold, refused steps."""

from __future__ import annotations

import math

import numpy as np

from fara_sim.core import PlantCore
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


def test_a_step_whose_disturbance_overflows_is_refused_and_never_propagates() -> None:
    # omega t overflows to inf from t = 1.8 s on and sin(inf) is NaN (the declared bounds
    # refuse such an omega; the disturbance is swapped in behind them)
    core = PlantCore(PlantConfig(), PlantNodeConfig())
    core.plant.disturbance = Disturbance((4.0, 5.0, 6.0), 1e308)
    assert core.step(np.zeros(3))  # t = 0: omega t = 0, fine
    core.plant.record[0]['step_count'] = 1800
    q, count = core.plant.q, core.plant.step_count
    assert not core.step(np.zeros(3))
    assert core.non_finite_states == 1 and core.last_refusal == 'non-finite state'
    np.testing.assert_array_equal(core.plant.q, q)
    assert core.plant.step_count == count
    assert core.truth_nm() is None  # not finite: nothing is published


def test_a_step_to_a_non_finite_state_is_refused() -> None:
    core = PlantCore(PlantConfig(), PlantNodeConfig())
    core.plant.record[0]['qd'] = [1e300, 0.0, 0.0]  # viscous friction overflows in the step
    before = core.plant.q.copy()
    assert not core.step(np.zeros(3))
    assert core.last_refusal == 'non-finite state' and core.non_finite_states == 1
    np.testing.assert_array_equal(core.plant.q, before)
    assert np.isfinite(core.plant.applied_torque_nm).all()


def test_clock_goes_out_with_the_first_state_of_every_clock_period() -> None:
    # 1 ms states, /clock every 10 ms: t = 0, 10, 20 ... ms; a state re-published after a
    # timeout (same stamp) never repeats it; a stamp that lands past a window boundary
    # (here 25 ms after 19 ms) still opens its window
    core = PlantCore(PlantConfig(), PlantNodeConfig(clock_period_s=0.01))
    stamps = [k * 1_000_000 for k in range(20)] + [19_000_000, 25_000_000, 29_000_000, 30_000_000]
    due = [ns for ns in stamps if core.clock_due(ns)]
    assert due == [0, 10_000_000, 25_000_000, 30_000_000]


def test_a_clock_period_of_one_step_or_less_sends_clock_with_every_state() -> None:
    for period in (0.001, 1e-6):
        core = PlantCore(PlantConfig(), PlantNodeConfig(clock_period_s=period))
        assert all(core.clock_due(k * 1_000_000) for k in range(50))


def test_a_new_clock_period_applies_from_the_next_state_on() -> None:
    # the node swaps in a new PlantNodeConfig when the parameter is set at run time
    core = PlantCore(PlantConfig(), PlantNodeConfig(clock_period_s=0.01))
    assert [core.clock_due(k * 1_000_000) for k in range(3)] == [True, False, False]
    core.node_config = PlantNodeConfig(clock_period_s=0.001)
    assert [core.clock_due(k * 1_000_000) for k in range(3, 6)] == [True, True, True]
    # 5 ms sent in 1 ms windows (index 5), then 1.2 ms windows: 6 ms has index 5 too but in
    # the new windows, so it opens one; 7 ms (index 5) does not, 7.2 ms (index 6) does
    core.node_config = PlantNodeConfig(clock_period_s=0.0012)
    assert [core.clock_due(ns) for ns in (6_000_000, 7_000_000, 7_200_000)] == [
        True, False, True]


def test_a_realtime_timeout_counts_the_plant_s_own_steps_not_wall_time() -> None:
    """A plant that stood still (its process stopped, the machine busy) does not count that
    time against the controller: the command's age is the plant's steps since it came."""
    core = PlantCore(PlantConfig(), PlantNodeConfig(mode='realtime', command_timeout_s=0.01))
    assert core.realtime_torque()[1] is None and core.timed_out  # no command yet: safe torque
    assert core.accept([1.0, 2.0, 3.0], 0)
    tau, change = core.realtime_torque()
    assert change is False and not core.timed_out
    np.testing.assert_array_equal(tau, [1.0, 2.0, 3.0])
    for _ in range(10):  # 10 steps of 1 ms: 10 ms, not more than the timeout
        core.step(core.realtime_torque()[0])
    assert not core.timed_out and core.realtime_timeouts == 0
    core.step(core.realtime_torque()[0])
    assert core.realtime_torque()[1] is True and core.realtime_timeouts == 1
