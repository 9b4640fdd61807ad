"""The plant's compiled step against eq 2 written out: RK4 over Pinocchio's ABA, with the
friction and disturbance of Section 4.1 and the actuator clip, in plain Python.

The oracle below is the printed model, evaluated with Pinocchio (the model of record) and NumPy;
the compiled step must agree with it to 1e-12 relative on every state of a 300-step run (its
forward dynamics is a Cholesky solve, Pinocchio's the articulated-body algorithm: the two round
differently in the last bits). A changed sign, coefficient or stage weight moves the state by
far more.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from fara_common.model import RobotModel
from fara_sim.plant import Disturbance, Friction, Plant

REL = 1e-12


def sgn(x: float) -> float:
    return float(x > 0) - float(x < 0)


def oracle_accel(model: RobotModel, fc, fv, amp, w, q, qd, t, tau):  # noqa: ANN001, ANN201
    """qdd of eq 2: M^-1 (tau - F_f(qd) - delta(t) - C qd - G), by Pinocchio's ABA."""
    ext = np.array([tau[j] - (fc[j] * sgn(qd[j]) + fv[j] * qd[j]) - amp[j] * math.sin(w * t)
                    for j in range(3)])
    return pin.aba(model.model, model.data, q, qd, ext)


def oracle_step(plant: Plant, fc, fv, amp, w, limits, tau_nm):  # noqa: ANN001, ANN201
    """Classical RK4 over the period, ``substeps`` times, under the clipped torque."""
    tau = np.clip(np.asarray(tau_nm, dtype=float), -np.asarray(limits), np.asarray(limits))
    h = plant.dt_s / plant.substeps
    q, qd, t = plant.q, plant.qd, plant.time_s

    def f(q, qd, t):  # noqa: ANN001, ANN202
        return oracle_accel(plant.true_model, fc, fv, amp, w, q, qd, t, tau)

    for i in range(plant.substeps):
        ti = t + i * h
        k1q, k1v = qd, f(q, qd, ti)
        k2q, k2v = qd + h / 2 * k1v, f(q + h / 2 * k1q, qd + h / 2 * k1v, ti + h / 2)
        k3q, k3v = qd + h / 2 * k2v, f(q + h / 2 * k2q, qd + h / 2 * k2v, ti + h / 2)
        k4q, k4v = qd + h * k3v, f(q + h * k3q, qd + h * k3v, ti + h)
        q = q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        qd = qd + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    return q, qd, tau


def close(a: np.ndarray, b: np.ndarray) -> bool:
    return float(np.abs(a - b).max()) <= REL * max(1.0, float(np.abs(b).max()))


@pytest.mark.parametrize('substeps', [1, 3])
def test_step_is_rk4_over_eq2(substeps: int) -> None:
    fc, fv, amp, w = (0.1, 0.3, 0.2), (2.0, 1.0, 4.0), (4.0, 5.0, 6.0), 1.3
    limits = (300.0, 300.0, 150.0)
    true = RobotModel([0.2, -0.1, 0.3])
    plant = Plant(true, RobotModel(), Friction(fc, fv), Disturbance(amp, w), (0.1, -0.2, 0.3),
                  (0.0, 0.5, -1.0), substeps=substeps, torque_limits_nm=limits)
    rng = np.random.default_rng(2)
    for k in range(300):
        tau = rng.normal(0, 60, 3) if k % 50 else np.array([400.0, -500.0, 0.0])  # saturates
        q, qd, clipped = oracle_step(plant, fc, fv, amp, w, limits, tau)
        assert plant.step(tau)
        assert close(plant.q, q) and close(plant.qd, qd), k
        np.testing.assert_array_equal(plant.applied_torque_nm, clipped)
    # A friction, disturbance or torque limit swapped in later is used from the next step on.
    plant.friction = Friction((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    plant.disturbance = Disturbance((1.0, -2.0, 3.0), 0.4)
    plant.torque_limits_nm = (0.5, 300.0, 300.0)
    q, qd, _ = oracle_step(plant, (0.0,) * 3, (0.0,) * 3, (1.0, -2.0, 3.0), 0.4,
                           (0.5, 300.0, 300.0), np.ones(3))
    plant.step(np.ones(3))
    assert close(plant.q, q) and close(plant.qd, qd)
    assert plant.applied_torque_nm.tolist() == [0.5, 1.0, 1.0]


def test_step_from_rest_takes_the_sign_of_zero_velocity_as_zero() -> None:
    """Every default run starts at qd0 = 0: the first RK4 stage takes Coulomb friction's
    sign(0) = 0 on every joint (a ``>=`` for ``>`` in the friction fails here), -0.0
    included: with a torque that holds the arm still, it stays still."""
    for qd0 in ((0.0, 0.0, 0.0), (-0.0, -0.0, -0.0)):
        model = RobotModel()
        plant = Plant(model, RobotModel(), Friction((3.0, 4.0, 5.0), (2.0, 2.0, 2.0)),
                      Disturbance((0.0, 0.0, 0.0)), (0.1, -0.2, 0.3), qd0)
        hold = model.gravity(plant.q)
        plant.step(hold)
        assert np.abs(plant.qd).max() < 1e-12


def test_a_command_of_another_length_is_refused() -> None:
    plant = Plant(RobotModel(), RobotModel(), Friction(), Disturbance())
    for bad in (np.ones(4), np.ones(2), 7.0):
        with pytest.raises(ValueError, match='3 values'):
            plant.step(bad)
    assert plant.step_count == 0


def test_lumped_disturbance_is_eq3() -> None:
    """The published ground truth psi = tau - (M_c qdd + C_c qd + G_c), qdd the true
    acceleration under the torque last applied, zero velocities included."""
    nominal = RobotModel()
    fc, fv, amp, w = (0.1, 0.3, 0.2), (2.0, 1.0, 4.0), (4.0, 5.0, 6.0), 1.3
    plant = Plant(RobotModel([0.2, -0.1, 0.3]), nominal, Friction(fc, fv), Disturbance(amp, w))
    rng = np.random.default_rng(7)
    rec = plant.record[0]
    for k in range(200):
        rec['q'], rec['step_count'] = rng.uniform(-2, 2, 3), k
        rec['qd'] = np.array([0.0, -0.0, 0.0]) if k % 7 == 0 else rng.normal(0, 1, 3)
        rec['applied'] = rng.normal(0, 50, 3)
        tau = plant.applied_torque_nm
        qdd = oracle_accel(plant.true_model, fc, fv, amp, w, plant.q, plant.qd, plant.time_s,
                           tau)
        expected = tau - pin.rnea(nominal.model, nominal.data, plant.q, plant.qd, qdd)
        assert close(plant.lumped_disturbance_nm(), expected), k
