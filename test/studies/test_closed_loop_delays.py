"""The offline loop's realtime pairing: integer estimate and command delays."""

from __future__ import annotations

import numpy as np
import pytest

from fara_controller.config import controller_setup
from fara_studies.closed_loop import ClosedLoop
from fara_studies.run_config import load_run_config

PAPER_TABLE3 = {'proposed': (2.74e-6, 7.78e-6, 1.991e-5)}


def rmse(record, t0: float = 2.0) -> np.ndarray:
    w = record.t_s >= t0
    return np.sqrt(np.mean((record.q_rad[w] - record.q_ref_rad[w]) ** 2, axis=0))


def test_delays_shift_the_estimate_and_the_applied_command() -> None:
    cfg = load_run_config('proposed')
    loop = ClosedLoop(cfg.plant, cfg.observer, cfg.controller, estimate_delay_steps=2,
                      command_delay_steps=3)
    rec = loop.run(0.2)
    dt_ns = loop.plant.dt_ns
    assert loop.core.pairing == 'newest' and loop.core.last_age_ns == 2 * dt_ns
    assert rec.stale_estimate_steps == 2  # samples 0 and 1 had no estimate yet
    # the torque the plant holds over the last period is the command of three samples before
    np.testing.assert_array_equal(loop.plant.applied_torque_nm, rec.tau_nm[-4])
    lockstep = ClosedLoop(cfg.plant, cfg.observer, cfg.controller).run(0.2)
    assert not np.array_equal(lockstep.q_rad, rec.q_rad)
    np.testing.assert_array_equal(lockstep.q_rad[0], rec.q_rad[0])
    assert ClosedLoop(cfg.plant, cfg.observer, cfg.controller).core.pairing == 'exact'
    with pytest.raises(ValueError):
        ClosedLoop(cfg.plant, cfg.observer, cfg.controller, command_delay_steps=-1)


@pytest.mark.slow
def test_one_sample_realtime_pairing_keeps_the_ordering_and_the_paper_bound() -> None:
    # The realtime loop delay (estimate and command one sample late) costs the proposed law
    # accuracy but it stays below the paper's Table 3, and SMC > NFTSMC > proposed holds.
    out = {}
    for law in ('smc', 'nftsmc', 'proposed'):
        cfg = load_run_config(law)
        out[law] = rmse(ClosedLoop(cfg.plant, cfg.observer, cfg.controller, 1, 1).run(4.0))
    assert (out['smc'] > out['nftsmc']).all() and (out['nftsmc'] > out['proposed']).all()
    assert (out['proposed'] < np.array(PAPER_TABLE3['proposed'])).all()


VARIANTS = {
    'smc': ('smc', {}, {}, False),
    'proposed': ('proposed', {}, {}, True),
    'proposed, observer term off': ('proposed', {'use_observer': False}, {}, False),
    'smc, realtime delays': ('smc', {}, {'estimate_delay_steps': 1, 'command_delay_steps': 1},
                             False),
    'smc, observer velocity': ('smc', {}, {'controller_velocity': 'observer'}, True),
    'smc with the observer term': ('smc', {}, {'observer_term': True}, True),
}


def _loop(name: str, lean: bool) -> ClosedLoop:
    law, control, options, _ = VARIANTS[name]
    cfg = load_run_config(law)
    setup = controller_setup(dict(cfg.raw['controller'], controller=law, **control))
    return ClosedLoop(cfg.plant, cfg.observer, setup, observer_if_used=lean, **options)


@pytest.mark.parametrize('name', list(VARIANTS))
def test_observer_if_used_changes_nothing_but_the_unread_estimate(name: str) -> None:
    """Studies skip the observer when nothing reads it: the same commands and states to the
    bit in every variant; only where nothing reads it is the (recorded) estimate NaN."""
    full, lean = _loop(name, False).run(0.3), _loop(name, True).run(0.3)
    for field in ('q_rad', 'qd_rad_s', 'tau_nm', 'q_ref_rad', 'saturated', 'guard_active'):
        np.testing.assert_array_equal(getattr(lean, field), getattr(full, field), field)
    assert lean.stale_estimate_steps == full.stale_estimate_steps
    assert lean.non_finite_steps == full.non_finite_steps == 0
    if VARIANTS[name][3]:
        np.testing.assert_array_equal(lean.psi_hat_nm, full.psi_hat_nm)
    else:
        assert np.isnan(lean.psi_hat_nm).all() and np.isfinite(full.psi_hat_nm).all()


def test_observer_if_used_starts_the_observer_for_a_staged_law_that_reads_it() -> None:
    """A law swapped in during the run that uses the observer gets a finite estimate from the
    step it applies on (the observer initialises then), never the NaN placeholder."""
    loop = _loop('smc', True)
    swap = controller_setup(dict(load_run_config().raw['controller'], controller='proposed'))
    staged: list[float] = []

    def progress(t_s: float) -> None:
        if t_s >= 0.1 and not staged:
            loop.core.stage(swap)
            staged.append(t_s)

    record = loop.run(0.4, progress=progress)
    assert staged and record.non_finite_steps == 0
    k = int(round(staged[0] / 1e-3)) + 1  # the step the swap applies on
    assert np.isnan(record.psi_hat_nm[:k]).all() and np.isfinite(record.psi_hat_nm[k:]).all()
    assert np.abs(record.tau_nm[k:]).max() > 0.0  # the proposed law commands (not a held zero)
    assert np.abs(record.q_rad[-1] - record.q_ref_rad[-1]).max() < 1e-3
