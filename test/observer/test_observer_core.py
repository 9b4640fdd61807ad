"""The observer core: stamps, duplicates, reordering, gaps, resets, effort fallback."""

from __future__ import annotations

import numpy as np
import pytest

from fara_common.model import RobotModel
from fara_common.stamps import STAMP_CONFIRM
from fara_observer.config import ObserverCoreConfig, observer_setup
from fara_observer.core import IGNORED, NEW, REPEAT, ObserverCore
from fara_observer.observer import ObserverGains, Usosmdo
from fara_sim.plant import Disturbance, Friction, Plant

MS = 1_000_000


@pytest.fixture(scope='module')
def model() -> RobotModel:
    return RobotModel()


def quantum_nm(model: RobotModel) -> float:
    """One step of the sign term, xi2 h / 2, in torque through the largest inertia (N m)."""
    lam = max(np.linalg.eigvalsh(model.mass_matrix(np.array([0.1, 0.2, 0.3]))))
    return ObserverGains().xi2 * 1e-3 / 2 * lam


def excite(model: RobotModel, gap_ms: int = 0, at_s: float = 1.0, steps: int = 2500,
           config: ObserverCoreConfig | None = None):
    """Open-loop excitation of the arm (friction, the paper's disturbance); the observer core
    misses the samples of a ``gap_ms`` stall after ``at_s`` (the plant holds its torque
    through it, as the realtime plant does). Returns times, psi_hat - psi (N m), the core."""
    plant = Plant(model, model, Friction(), Disturbance(), (0.1, 0.2, 0.3))
    core = ObserverCore(model, ObserverGains(), config)
    k0 = int(round(at_s * 1000))
    skipped = range(k0 + 1, k0 + gap_ms)
    t, err, tau = [], [], np.zeros(3)
    for k in range(steps):
        if k not in skipped:
            assert core.update(plant.time_ns, plant.q, plant.qd, plant.applied_torque_nm) == NEW
            t.append(plant.time_s)
            err.append(core.psi_hat_nm - plant.lumped_disturbance_nm())
            tau = (model.gravity(plant.q) - 5.0 * plant.qd
                   + np.array([2.0, 3.0, 1.0]) * np.sin(2 * plant.time_s))
        plant.step(tau)
    return np.array(t), np.abs(np.array(err)).max(axis=1), core


@pytest.mark.parametrize('gap_ms', [2, 5, 20])
def test_short_gaps_are_substepped_and_the_error_stays_in_its_band(model, gap_ms) -> None:
    # A gap much shorter than the observer's settling time, integrated in 1 ms sub-steps
    # over the interpolated state, must not take the estimate out of its steady band (ten
    # chattering quanta, the bound of the convergence test).
    t, err, core = excite(model, gap_ms)
    assert core.substeps == gap_ms - 1 and core.gap_resets == 0 and core.resets == 0
    band = 10 * quantum_nm(model)
    assert err[t >= 0.5].max() < band


def test_a_335_ms_stall_reinitialises_and_recovers_in_the_fixed_time_bound(model) -> None:
    # 335 ms > max_gap_s: re-initialised (counted), then back in the band within 1 s, the
    # settling bound the convergence test holds the observer to from any initial error.
    t, err, core = excite(model, 335)
    assert core.gap_resets == 1 and core.substeps == 0
    band = 10 * quantum_nm(model)
    after = t > 1.0
    assert np.isfinite(err).all()
    settled = [ti for i, ti in enumerate(t[after]) if err[after][i:].max() < band]
    assert settled and settled[0] - 1.0 < 1.0
    assert err[after][0] > band  # the reset is visible: it starts again from psi_hat = 0


def test_a_335_ms_stall_substepped_when_allowed_recovers_too(model) -> None:
    t, err, core = excite(model, 335, config=ObserverCoreConfig(max_gap_s=1.0))
    assert core.gap_resets == 0 and core.substeps == 334
    band = 10 * quantum_nm(model)
    after = t > 1.0
    settled = [ti for i, ti in enumerate(t[after]) if err[after][i:].max() < band]
    assert settled and settled[0] - 1.0 < 1.0


def test_substeps_are_no_longer_than_the_nominal_period(model) -> None:
    """7.5 ms after the last sample: 8 Euler sub-steps of 0.9375 ms, sub-step j at the state
    interpolated j/8 of the way (the last at sample k itself), the same torque: the same bits
    as taking those 8 samples one by one. 1 ms later: one step of exactly 1e-3 s."""
    core = ObserverCore(model, ObserverGains())
    by_hand = Usosmdo(model, ObserverGains())  # one Euler step per sample
    q0, qd0 = np.array([0.1, 0.2, 0.3]), np.array([0.01, -0.02, 0.03])
    q1, qd1 = np.array([0.11, 0.19, 0.33]), np.array([0.02, -0.01, 0.0])
    tau = np.array([1.0, 30.0, 5.0])
    core.update(0, q0, qd0, np.zeros(3))
    by_hand.update(q0, qd0, np.zeros(3), 0.0)
    core.update(7_500_000, q1, qd1, tau)
    for j in range(1, 8):
        f = j / 8
        by_hand.update(q0 + f * (q1 - q0), qd0 + f * (qd1 - qd0), tau, 7.5e-3 / 8)
    by_hand.update(q1, qd1, tau, 7.5e-3 / 8)
    assert core.substeps == 7
    np.testing.assert_array_equal(core.y2_hat, by_hand.y2_hat)
    np.testing.assert_array_equal(core.psi_hat_nm, by_hand.disturbance_torque_nm())
    core.update(8_500_000, q1, qd1, tau)
    by_hand.update(q1, qd1, tau, 1e-3)
    assert core.substeps == 7
    np.testing.assert_array_equal(core.psi_hat_nm, by_hand.disturbance_torque_nm())


def test_duplicates_repeat_and_older_stamps_are_ignored(model) -> None:
    core = ObserverCore(model, ObserverGains())
    q, qd, tau = np.full(3, 0.1), np.zeros(3), np.zeros(3)
    assert core.update(0, q, qd, tau) == NEW
    assert core.update(MS, q, qd, tau) == NEW
    first = core.psi_hat_nm.copy()
    assert core.update(MS, q + 1.0, qd, tau) == REPEAT  # same stamp: the first copy stands
    np.testing.assert_array_equal(core.psi_hat_nm, first)
    assert core.update(3 * MS, q, qd, tau) == NEW
    assert core.update(2 * MS, q, qd, tau) == IGNORED  # reordered: too late, dropped
    assert core.update(4 * MS, q, qd, tau) == NEW
    assert (core.duplicates, core.older, core.stamp_restarts) == (1, 1, 0)
    assert core.last_ns == 4 * MS


def test_one_forward_stamped_sample_is_dropped_a_confirmed_new_timeline_resets(model) -> None:
    core = ObserverCore(model, ObserverGains())
    q, qd, tau = np.full(3, 0.1), np.zeros(3), np.full(3, 5.0)
    t0, hour = 1_700_000_000 * 10**9, 3600 * 10**9
    for k in range(500):
        assert core.update(t0 + k * MS, q, qd, tau) == NEW
    settled = core.psi_hat_nm.copy()
    assert core.update(t0 + 500 * MS + hour, q, qd, tau) == IGNORED  # one bad stamp
    assert core.forward_stamps == 1 and core.notice is not None and core.notice[0] == 'warn'
    assert core.update(t0 + 500 * MS, q, qd, tau) == NEW  # the next real sample goes on
    assert (core.stamp_restarts, core.gap_resets, core.resets) == (0, 0, 0)
    assert np.all(np.abs(core.psi_hat_nm - settled) < 1.0)  # no reset: y3_hat kept
    new = t0 + 2 * hour
    for j in range(STAMP_CONFIRM - 1):
        assert core.update(new + j * MS, q, qd, tau) == IGNORED
    assert core.update(new + (STAMP_CONFIRM - 1) * MS, q, qd, tau) == NEW
    assert core.stamp_restarts == 1 and core.forward_stamps == STAMP_CONFIRM
    np.testing.assert_array_equal(core.psi_hat_nm, np.zeros(3))  # re-initialised on it


def test_after_a_foreign_state_of_stamp_0_the_re_sent_state_recovers_the_observer(
        model) -> None:
    """A foreign /joint_states of stamp 0 at t = 12.703 s: the observer re-initialises on it
    (a stamp far back), then drops the plant's next state as 12.703 s ahead. The lockstep plant
    re-sends only that one state (nothing answered it), and its repeats confirm the timeline:
    the observer answered none of them and the run stood still for 20 s."""
    core = ObserverCore(model, ObserverGains())
    q, qd, tau = np.full(3, 0.1), np.zeros(3), np.full(3, 5.0)
    for k in range(12703):
        assert core.update(k * MS, q, qd, tau) == NEW
    assert core.update(0, q, qd, tau) == NEW  # the foreign state: re-initialised on it
    assert core.stamp_restarts == 1
    real = 12703 * MS
    for _ in range(STAMP_CONFIRM - 1):  # the plant's state, re-sent after each timeout
        assert core.update(real, q, qd, tau) == IGNORED
    assert core.update(real, q, qd, tau) == NEW
    assert core.last_ns == real and core.stamp_restarts == 2
    assert core.update(real + MS, q, qd, tau) == NEW  # and on


def test_sub_steps_per_sample_are_capped_beyond_it_the_observer_reinitialises(model) -> None:
    cfg = ObserverCoreConfig(period_s=1e-4, max_gap_s=10.0)  # the extremes allowed
    core = ObserverCore(model, ObserverGains(), cfg)
    q, qd, tau = np.full(3, 0.1), np.zeros(3), np.full(3, 5.0)
    core.update(0, q, qd, tau)
    assert core.update(50 * MS, q, qd, tau) == NEW  # 500 sub-steps of 0.1 ms: integrated
    assert core.substeps == 499 and core.substep_resets == 0
    assert core.update(250 * MS, q, qd, tau) == NEW  # 2000 > max_substeps: not integrated
    assert core.substeps == 499 and core.substep_resets == 1 and core.gap_resets == 0
    assert core.notice is not None and core.notice[0] == 'warn'
    np.testing.assert_array_equal(core.psi_hat_nm, np.zeros(3))  # re-initialised on it


def test_far_back_stamp_reinitialises_with_a_warning(model) -> None:
    core = ObserverCore(model, ObserverGains())
    q, qd = np.full(3, 0.1), np.zeros(3)
    for k in range(500):
        core.update(k * MS, q, qd, np.full(3, 5.0))
    assert core.update(0, q, qd, np.zeros(3)) == NEW  # a restarted plant: back 0.5 s
    assert core.stamp_restarts == 1 and core.notice is not None and core.notice[0] == 'warn'
    np.testing.assert_array_equal(core.psi_hat_nm, np.zeros(3))  # y3_hat = 0 again
    assert core.update(MS, q, qd, np.zeros(3)) == NEW


def test_never_publishes_a_non_finite_or_absurd_estimate(model) -> None:
    core = ObserverCore(model, ObserverGains())
    q, qd = np.full(3, 0.1), np.zeros(3)
    core.update(0, q, qd, np.zeros(3))
    bound = core.config.max_estimate_nm
    for k, tau in enumerate([1e12, 1e300, 1e308], start=1):
        core.update(k * MS, q, qd, np.full(3, tau))
        assert np.isfinite(core.psi_hat_nm).all() and np.abs(core.psi_hat_nm).max() <= bound
        assert np.isfinite(core.y2_hat).all()
    assert core.resets >= 1 and core.notice is not None and core.notice[0] == 'error'


def test_missing_or_nan_effort_uses_the_last_command(model) -> None:
    rng = np.random.default_rng(1)
    a, b = ObserverCore(model, ObserverGains()), ObserverCore(model, ObserverGains())
    for k in range(50):
        q, qd, tau = rng.normal(0, 0.3, 3), rng.normal(0, 0.3, 3), rng.normal(0, 20, 3)
        a.update(k * MS, q, qd, tau)
        b.on_command(tau)  # the command of step k-1 arrives before state k
        effort = None if k % 2 else np.array([tau[0], np.nan, tau[2]])
        b.update(k * MS, q, qd, effort)
        np.testing.assert_array_equal(a.psi_hat_nm, b.psi_hat_nm)
    assert b.effort_from_command == 50 and a.effort_from_command == 0


def test_core_parameters_are_declared_and_validated() -> None:
    setup = observer_setup({'max_gap_s': 0.5, 'joints': ['a', 'b', 'c']})
    assert setup.core.max_gap_s == 0.5 and setup.core.joints == ['a', 'b', 'c']
    for bad in ({'joints': ['a', 'a', 'b']}, {'max_gap_s': 0.0005}, {'period_s': 0.0},
                {'max_estimate_nm': float('nan')}, {'max_stamp_jump_s': 0.4},
                {'period_s': 1e-6}, {'max_gap_s': 3600.0}, {'max_substeps': 0}):
        with pytest.raises(Exception, match=next(iter(bad))):
            observer_setup(bad)
