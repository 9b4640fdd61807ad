"""The three control laws: sliding surfaces, validation, and tracking on the exact model."""

from __future__ import annotations

import numpy as np
import pytest

from fara_common.errors import DomainError
from fara_common.mathutil import sig
from fara_common.model import RobotModel
from fara_controller.config import controller_setup, controller_specs
from fara_controller.laws import TrackingController, make_law, proposed
from fara_controller.laws.nftsmc import NftsmcGains
from fara_controller.laws.proposed import ProposedGains
from fara_controller.laws.smc import SmcGains
from fara_observer.observer import Usosmdo
from fara_sim.plant import NO_DISTURBANCE, NO_FRICTION, Plant

DT = 1e-3
LIMITS = np.array([300.0, 300.0, 150.0])


@pytest.fixture(scope='module')
def model() -> RobotModel:
    return RobotModel()


def eq14_rate(e: np.ndarray, g: ProposedGains) -> np.ndarray:
    """Eq 14 with signed powers: e_dot = -psi1 sig(e)^mu1 - kappa1 sig(e)^rho1."""
    return -g.psi1 * sig(e, g.mu1) - g.kappa1 * sig(e, g.rho1)


def surface(g: ProposedGains, e: np.ndarray, e_dot: np.ndarray) -> tuple[np.ndarray, ...]:
    """``(Y, s)`` of eq 13 per joint, as the law's kernel computes them."""
    values = make_law('proposed', g).gain_values
    terms = [proposed.joint_terms(values, a, b) for a, b in zip(e, e_dot)]
    return np.array([t[0] for t in terms]), np.array([t[1] for t in terms])


def test_proposed_surface_zero_is_eq14() -> None:
    g = ProposedGains()
    rng = np.random.default_rng(7)
    for _ in range(100):
        e = rng.uniform(-0.5, 0.5, size=3)
        _, s = surface(g, e, eq14_rate(e, g))
        assert np.abs(s).max() < 1e-12
        # ... and off eq 14 the surface is not zero.
        _, s_off = surface(g, e, eq14_rate(e, g) + 0.01)
        assert np.abs(s_off).min() > 1e-6


def test_printed_surface_coefficient_does_not_give_eq14() -> None:
    # Eq 13 as printed: s = e + kappa1^(-rho1) sig(Y)^(1/rho1). On eq 14 it is not zero, while
    # the law's surface (kappa1^(-1/rho1)) is; the law therefore does not use the printed form.
    g = ProposedGains()
    e = np.array([0.05, -0.2, 0.3])
    e_dot = eq14_rate(e, g)
    y, s_law = surface(g, e, e_dot)
    assert y == pytest.approx(g.psi1 * sig(e, g.mu1) + e_dot, rel=1e-14)
    s_printed = e + g.kappa1 ** (-g.rho1) * sig(y, 1 / g.rho1)
    assert np.abs(s_law).max() < 1e-12
    assert np.abs(s_printed).min() > 1e-3
    assert np.abs(s_printed - s_law).min() > 1e-3


def test_proposed_gains_enforce_the_paper_constraints() -> None:
    for bad in ({'rho1': 0.5}, {'rho1': 1.0}, {'mu1': 1.0}, {'rho2': 0.0}, {'rho2': 1.0},
                {'kappa2': 0.0}, {'psi1': -1.0}, {'epsilon': 0.0}):
        with pytest.raises(DomainError):
            ProposedGains(**bad)


def test_nftsmc_exponents_must_be_odd_with_ratio_between_1_and_2() -> None:
    for q, p in ((4, 3), (5, 2), (3, 3), (7, 3), (3, 5)):
        with pytest.raises(DomainError):
            NftsmcGains(q=q, p=p)
    NftsmcGains(q=5, p=3)


def test_guard_is_explicit_and_counted() -> None:
    law = make_law('proposed', ProposedGains(epsilon=1e-3))
    e, e_dot = np.array([0.0, 0.0, 0.1]), np.array([1e-5, 0.5, 0.0])
    out = law.command(e, e_dot, np.zeros(3))
    assert out.guard_active.tolist() == [True, False, False]
    assert np.all(np.isfinite(out.v))


def track(model: RobotModel, law, seconds: float):
    """Exact nominal model, no friction or disturbance; returns (t, e) and the controller."""
    plant = Plant(model, model, NO_FRICTION, NO_DISTURBANCE, (0.1, 0.1, 0.1))
    ctl = TrackingController(model, law, LIMITS)
    obs = Usosmdo(model)
    n = int(round(seconds / DT))
    t, err = np.empty(n), np.empty((n, 3))
    for k in range(n):
        obs.update(plant.q, plant.qd, plant.applied_torque_nm, plant.dt_s)
        r, step = ctl.step(plant.q, plant.qd, plant.time_s, obs.disturbance_torque_nm())
        t[k], err[k] = plant.time_s, plant.q - r.q
        plant.step(step.tau_nm)
    return t, err, ctl


def test_proposed_tracks_exact_model(model: RobotModel) -> None:
    t, err, ctl = track(model, make_law('proposed'), 4.0)
    assert np.abs(err[0]).max() == pytest.approx(0.1)
    assert np.abs(err[t >= 3.0]).max() < 1e-6  # rad, from 0.1 rad
    assert ctl.counters.non_finite == 0
    assert ctl.counters.saturated.sum() > 0  # the reaching phase saturates (Table 2 gains)


def test_smc_tracks_exact_model_within_its_switching_band(model: RobotModel) -> None:
    g = SmcGains()
    t, err, _ = track(model, make_law('smc', g), 4.0)
    # Sampled switching keeps |s| ~ kappa4 h, so |e| <~ kappa4 h / psi3 in steady state.
    assert np.abs(err[t >= 3.0]).max() < g.kappa4 * DT / g.psi3


def test_nftsmc_tracks_exact_model(model: RobotModel) -> None:
    g = NftsmcGains()
    t, err, _ = track(model, make_law('nftsmc', g), 4.0)
    # Same switching gain as SMC: it must at least stay inside SMC's sampled switching band.
    assert np.abs(err[t >= 3.0]).max() < g.kappa6 * DT / SmcGains().psi3


def test_torque_never_exceeds_the_limits_and_swap_is_safe(model: RobotModel) -> None:
    plant = Plant(model, model, NO_FRICTION, NO_DISTURBANCE, (0.3, -0.3, 0.3))
    ctl = TrackingController(model, make_law('smc'), LIMITS)
    for k in range(600):
        if k == 300:
            ctl.law = make_law('proposed')
        _, step = ctl.step(plant.q, plant.qd, plant.time_s, np.zeros(3))
        assert np.all(np.abs(step.tau_nm) <= LIMITS) and np.all(np.isfinite(step.tau_nm))
        plant.step(step.tau_nm)


def test_non_finite_law_output_falls_back_to_the_last_torque(model: RobotModel) -> None:
    ctl = TrackingController(model, make_law('proposed'), LIMITS)
    first = ctl.step(np.array([0.01, 0.0, 0.0]), np.zeros(3), 0.0, np.zeros(3))[1].tau_nm
    _, bad = ctl.step(np.array([np.nan, 0.0, 0.0]), np.zeros(3), 0.0, np.zeros(3))
    assert np.array_equal(bad.tau_nm, first)
    assert ctl.counters.non_finite == 1


def test_controller_parameters_declared_once_and_validated() -> None:
    names = [s.name for s in controller_specs()]
    assert len(names) == len(set(names))
    assert 'controller' in names and 'proposed.rho1' in names and 'nftsmc.q' in names
    setup = controller_setup({'controller': 'smc', 'smc.kappa4': 12.0})
    assert setup.make_law().name == 'smc' and setup.gains['smc'].kappa4 == 12.0
    for bad, rule in (({'controller': 'pid'}, 'controller'), ({'proposed.rho1': 0.4}, 'rho1'),
                      ({'nftsmc.q': 4}, 'odd'), ({'smc.kappa4': -1.0}, 'kappa4'),
                      ({'nope': 1.0}, 'unknown')):
        with pytest.raises(DomainError, match=rule):
            controller_setup(bad)


def test_huge_finite_torque_saturates_instead_of_holding(model: RobotModel) -> None:
    # the largest declared gain on an absurd error: ~1e155 N m, finite
    ctl = TrackingController(model, make_law('smc', SmcGains(kappa3=1e4)), LIMITS)
    _, step = ctl.step(np.array([1e150, -1e150, 1e150]), np.zeros(3), 0.0, np.zeros(3))
    assert ctl.counters.non_finite == 0
    assert np.all(np.abs(step.tau_nm) == LIMITS)
