"""The USOSMDO of eq 9: convergence on a known bounded disturbance, and the printed sign."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from fara_analysis.metrics import moving_average
from fara_common.errors import DomainError
from fara_common.model import RobotModel
from fara_observer.config import observer_gains
from fara_observer.observer import ObserverGains, Usosmdo, psi1, psi2
from fara_sim.plant import Disturbance, Friction, Plant

DT = 1e-3


@pytest.fixture(scope='module')
def model() -> RobotModel:
    return RobotModel()


def run_observer(model: RobotModel, y3_hat0: float, sign: float = 1.0, steps: int = 3000):
    """Open-loop excitation of the arm with friction and the paper's disturbance; returns the
    times and psi_hat - psi (N m) per step, stopping early if the estimate blows up."""
    plant = Plant(model, model, Friction(), Disturbance(), (0.1, 0.2, 0.3))
    obs = Usosmdo(model, ObserverGains(), y3_hat0=y3_hat0, sign=sign)
    t, err = [], []
    for _ in range(steps):
        obs.update(plant.q, plant.qd, plant.applied_torque_nm, plant.dt_s)
        e = obs.disturbance_torque_nm() - plant.lumped_disturbance_nm()
        t.append(plant.time_s)
        err.append(e)
        if not np.all(np.abs(e) < 1e4):
            break
        tk = plant.time_s
        plant.step(model.gravity(plant.q) - 5.0 * plant.qd
                   + np.array([2.0, 3.0, 1.0]) * np.sin(2 * tk))
    return np.array(t), np.array(err)


def chatter_quantum_nm(model: RobotModel) -> float:
    """One step of the sign term, xi2 h / 2 (rad/s^2), in torque through the largest inertia."""
    lam = max(np.linalg.eigvalsh(model.mass_matrix(np.array([0.1, 0.2, 0.3]))))
    return ObserverGains().xi2 * DT / 2 * lam


@pytest.mark.parametrize('y3_hat0', [0.0, 5.0, -20.0, 60.0])
def test_converges_from_several_initial_errors(model: RobotModel, y3_hat0: float) -> None:
    t, err = run_observer(model, y3_hat0)
    assert t.size == 3000
    initial = np.abs(err[1]).max()
    late = t >= 1.0
    worst = np.abs(err[late]).max()
    smooth = np.abs(moving_average(err, 10)[late]).max()
    amplitude = max(Disturbance().amplitude_nm)
    # After 1 s whatever the initial error (fixed-time), the raw estimate stays within ten
    # chattering quanta of the truth and its 10 ms mean within 5 % of the disturbance amplitude.
    assert worst < 10 * chatter_quantum_nm(model)
    assert smooth < 0.05 * amplitude
    if y3_hat0 != 0.0:
        assert worst < initial / 50


def test_printed_minus_sign_diverges(model: RobotModel) -> None:
    t, err = run_observer(model, 0.0, sign=-1.0, steps=500)
    assert np.abs(err[-1]).max() >= 1e4  # N m: blown up ...
    assert t[-1] < 0.5  # ... within half a second


def spow(x: np.ndarray, a: float) -> np.ndarray:
    """|x|^a sign(x), written out."""
    return np.abs(x) ** a * np.sign(x)


def test_error_dynamics_match_lemma3(model: RobotModel) -> None:
    # One Euler step from a known state: e' = -xi1 Psi1(e) + (y3 - y3_hat), y3_hat' = +xi2 Psi2(e).
    g = ObserverGains()
    obs = Usosmdo(model, g, y3_hat0=0.5)
    q, qd, tau = (np.array([0.1, 0.2, 0.3]), np.array([0.01, -0.02, 0.03]),
                  np.array([1.0, 30.0, 5.0]))
    obs.update(q, qd, tau, DT)
    e = np.array([1e-3, -2e-3, 0.0])
    obs.record[0]['e'] = e  # impose an error to see both terms act
    y2_hat, y3_hat = obs.y2_hat, obs.y3_hat
    obs.update(q, qd, tau, DT)
    psi1_e = spow(e, 0.5) + g.gamma * spow(e, 1.5)
    psi2_e = 0.5 * np.sign(e) + 2 * g.gamma * e + 1.5 * g.gamma**2 * spow(e, 2.0)
    accel = pin.aba(model.model, model.data, q, qd, tau)  # V(y1) tau + H(y1, y2)
    assert obs.y2_hat == pytest.approx(y2_hat + DT * (accel + y3_hat + g.xi1 * psi1_e),
                                       abs=1e-15)
    assert obs.y3_hat == pytest.approx(y3_hat + DT * g.xi2 * psi2_e, abs=1e-15)
    assert [psi1(x, g.gamma) for x in e] == pytest.approx(psi1_e, rel=1e-15)
    assert [psi2(x, g.gamma) for x in e] == pytest.approx(psi2_e, rel=1e-15)


def test_gains_are_validated() -> None:
    assert observer_gains({'xi1': 4.0}).xi1 == 4.0
    with pytest.raises(DomainError, match='xi2'):
        observer_gains({'xi2': -1.0})
    with pytest.raises(DomainError, match='unknown'):
        observer_gains({'zeta': 1.0})
