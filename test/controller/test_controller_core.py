"""The controller core: exact and newest pairing, staleness, stamps, staged parameters."""

from __future__ import annotations

import numpy as np
import pytest

from fara_common.model import RobotModel
from fara_common.stamps import STAMP_CONFIRM
from fara_controller.config import controller_setup
from fara_controller.core import EXACT, NEWEST, ControllerCore

MS = 1_000_000
Q, QD = np.array([0.1, 0.2, 0.3]), np.array([0.01, -0.02, 0.03])
PSI = np.array([4.0, -5.0, 6.0])


@pytest.fixture(scope='module')
def model() -> RobotModel:
    return RobotModel()


def core(model: RobotModel, pairing: str, **values) -> ControllerCore:
    return ControllerCore(controller_setup(values), model, pairing)


def torque(model: RobotModel, t_s: float, psi: np.ndarray, **values) -> np.ndarray:
    """What a fresh TrackingController gives for (Q, QD) at reference time t_s with psi."""
    return controller_setup(values).make_controller(model).step(Q, QD, t_s, psi)[1].tau_nm


def test_exact_pairing_waits_for_the_estimate_of_the_same_stamp(model) -> None:
    c = core(model, EXACT)
    c.on_state(0, Q, QD)
    assert c.step() is None  # no estimate yet
    c.on_estimate(0, PSI)
    out = c.step()
    assert out is not None and out.ns == 0 and out.estimate_age_ns == 0
    np.testing.assert_array_equal(out.step.tau_nm, torque(model, 0.0, PSI))
    c.on_state(MS, Q, QD)
    c.on_estimate(0, PSI)  # the observer re-sending estimate 0: not for state 1
    assert c.step() is None
    c.on_estimate(MS, 2 * PSI)
    assert c.step() is not None and c.steps == 2


def test_newest_pairing_acts_on_every_state_with_the_previous_estimate(model) -> None:
    c = core(model, NEWEST)
    c.on_estimate(0, PSI)
    c.on_state(0, Q, QD)
    assert c.step().estimate_age_ns == 0
    c.on_state(MS, Q, QD)  # estimate 1 not there yet: act at once with estimate 0
    out = c.step()
    assert out is not None and out.estimate_age_ns == MS
    np.testing.assert_array_equal(out.step.tau_nm, torque(model, 1e-3, PSI))
    c.on_estimate(2 * MS, 3 * PSI)  # estimate 2 before state 2 ...
    c.on_state(2 * MS, Q, QD)
    assert c.step().estimate_age_ns == 0  # ... is used, age 0
    c.on_estimate(4 * MS, PSI)  # newer than the state: the previous one (2) serves
    c.on_state(3 * MS, Q, QD)
    assert c.step().estimate_age_ns == MS
    assert c.stale_estimate_steps == 0 and c.take_max_age() == MS and c.take_max_age() == 0


def test_stale_estimate_drops_the_observer_term_with_a_warning(model) -> None:
    c = core(model, NEWEST, max_estimate_age_s=0.005)
    c.on_state(0, Q, QD)
    out = c.step()  # no estimate at all
    assert out.estimate_age_ns is None and c.stale_estimate_steps == 1
    np.testing.assert_array_equal(out.step.tau_nm, torque(model, 0.0, np.zeros(3)))
    c.on_estimate(0, PSI)
    c.on_state(5 * MS, Q, QD)  # 5 ms old: still within the bound
    assert c.step().estimate_age_ns == 5 * MS
    c.on_state(6 * MS, Q, QD)  # 6 ms: dropped
    out = c.step()
    assert out.estimate_age_ns is None and c.stale_estimate_steps == 2
    assert c.notice is not None and c.notice[0] == 'warn'
    np.testing.assert_array_equal(out.step.tau_nm, torque(model, 6e-3, np.zeros(3)))


@pytest.mark.parametrize('pairing', [EXACT, NEWEST])
def test_each_stamp_is_acted_on_once_older_ignored_far_back_restarts(model, pairing) -> None:
    c = core(model, pairing)
    for k in range(300):
        c.on_estimate(k * MS, PSI)
        c.on_state(k * MS, Q, QD)
        assert c.step() is not None
    assert not c.on_state(299 * MS, Q, QD) and c.step() is None  # duplicate
    assert not c.on_state(250 * MS, Q, QD) and c.step() is None  # older, within 0.1 s
    assert (c.duplicates, c.older) == (1, 1)
    # far back (a restarted plant): re-initialised, time origin on the new first state
    c.on_estimate(0, PSI)
    assert c.on_state(0, Q, QD)
    c.on_estimate(0, PSI)
    out = c.step()
    assert c.stamp_restarts == 1 and out is not None and out.ns == 0 and c.origin_ns == 0


def test_time_origin_is_the_first_state_acted_on(model) -> None:
    c = core(model, NEWEST)
    t0 = 1_800_000_000_000_000_000  # wall stamps
    c.on_estimate(t0, PSI)
    c.on_state(t0, Q, QD)
    c.step()
    c.on_state(t0 + 250 * MS, Q, QD)
    c.on_estimate(t0 + 250 * MS, PSI)
    out = c.step()
    np.testing.assert_array_equal(out.step.tau_nm, torque(model, 0.25, PSI))


def test_staged_parameters_apply_at_the_next_step(model) -> None:
    c = core(model, EXACT)
    c.stage(controller_setup({'controller': 'smc'}))
    assert c.controller.law.name == 'proposed'
    c.on_estimate(0, PSI)
    c.on_state(0, Q, QD)
    out = c.step()
    assert c.controller.law.name == 'smc' and c.notice[0] == 'info'
    np.testing.assert_array_equal(out.step.tau_nm, torque(model, 0.0, PSI, controller='smc'))


def test_new_parameters_are_declared_and_validated() -> None:
    cfg = controller_setup({'joints': ['a', 'b', 'c'], 'pairing': 'newest'}).config
    assert cfg.joints == ['a', 'b', 'c'] and cfg.pairing == 'newest'
    for bad in ({'joints': ['a', 'a', 'b']}, {'pairing': 'nearest'},
                {'max_estimate_age_s': float('inf')}, {'stamp_reset_s': 0.0},
                {'max_stamp_jump_s': 0.4}):
        with pytest.raises(Exception, match=next(iter(bad))):
            controller_setup(bad)


def test_one_forward_stamped_state_is_dropped_a_confirmed_new_timeline_restarts(model) -> None:
    c = core(model, NEWEST)
    t0, hour = 1_700_000_000 * 10**9, 3600 * 10**9  # wall stamps
    for k in range(3000):
        assert c.on_state(t0 + k * MS, Q, QD) and c.step() is not None
    assert not c.on_state(t0 + 3000 * MS + hour, Q, QD)  # one bad stamp: not acted on
    assert c.forward_stamps == 1 and c.notice is not None and c.notice[0] == 'warn'
    assert c.on_state(t0 + 3000 * MS, Q, QD)  # the next real state
    out = c.step()
    assert out is not None and c.stamp_restarts == 0 and c.origin_ns == t0
    np.testing.assert_array_equal(out.ref.q, c.controller.reference.sample(3.0).q)  # goes on
    new = t0 + 2 * hour  # a restarted plant on a new timeline: taken once confirmed
    for j in range(STAMP_CONFIRM - 1):
        assert not c.on_state(new + j * MS, Q, QD)
    assert c.on_state(new + (STAMP_CONFIRM - 1) * MS, Q, QD)
    out = c.step()
    assert out is not None and c.stamp_restarts == 1 and c.forward_stamps == STAMP_CONFIRM
    assert c.origin_ns == new + (STAMP_CONFIRM - 1) * MS
    np.testing.assert_array_equal(out.ref.q, c.controller.reference.sample(0.0).q)


def test_one_forward_stamped_estimate_does_not_hide_the_real_ones(model) -> None:
    c = core(model, NEWEST)
    t0, hour = 1_700_000_000 * 10**9, 3600 * 10**9
    psi = np.array([1.0, 2.0, 3.0])
    for k in range(100):
        assert c.on_state(t0 + k * MS, Q, QD)
        assert c.on_estimate(t0 + k * MS, psi)
        assert c.step() is not None
    assert not c.on_estimate(t0 + 100 * MS + hour, 10 * psi)  # dropped, counted
    assert c.forward_stamps == 1 and c.notice is not None and c.notice[0] == 'warn'
    assert c.on_state(t0 + 100 * MS, Q, QD)
    assert c.on_estimate(t0 + 100 * MS, 2 * psi)  # the real estimate is still taken
    out = c.step()
    assert out is not None and out.estimate_age_ns == 0


@pytest.mark.parametrize('pairing', [EXACT, NEWEST])
def test_ready_says_whether_step_acts(model, pairing) -> None:
    """step() writes ready()'s test out (the 1 kHz path): over a sequence of states, estimates,
    duplicates and older stamps, ready() is True exactly when step() acts."""
    c = core(model, pairing)
    rng = np.random.default_rng(5)
    events = [('state', 0), ('estimate', 0), ('state', MS), ('state', MS), ('estimate', MS),
              ('estimate', 0), ('state', 0), ('state', 3 * MS), ('estimate', 2 * MS),
              ('estimate', 3 * MS), ('state', 3 * MS)]
    events += [(rng.choice(['state', 'estimate']), int(k) * MS)
               for k in rng.integers(3, 12, 60)]
    acted = 0
    for kind, ns in events:
        (c.on_state(ns, Q, QD) if kind == 'state' else c.on_estimate(ns, PSI))
        expected = c.ready()
        out = c.step()
        assert (out is not None) == expected, (kind, ns)
        acted += out is not None
        assert not c.ready()  # acted, or still not ready
    assert 0 < acted < len(events)
