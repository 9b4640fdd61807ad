"""The plant's float hot path gives RK4 over ``Plant.acceleration`` to the last bit."""

from __future__ import annotations

import numpy as np
import pytest

from fara_common.model import RobotModel
from fara_sim.plant import Disturbance, Friction, Plant


def reference_step(plant: Plant, tau_nm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Classical RK4 with NumPy over acceleration(), from the plant's current state."""
    tau = plant.saturate(np.asarray(tau_nm, dtype=float))
    h = plant.dt_s / plant.substeps
    hh, h6 = 0.5 * h, h / 6.0
    q, qd, t = plant.q, plant.qd, plant.time_s
    f = plant.acceleration
    for i in range(plant.substeps):
        ti = t + i * h
        a1 = f(q, qd, ti, tau)
        v2 = qd + hh * a1
        a2 = f(q + hh * qd, v2, ti + hh, tau)
        v3 = qd + hh * a2
        a3 = f(q + hh * v2, v3, ti + hh, tau)
        v4 = qd + h * a3
        a4 = f(q + h * v3, v4, ti + h, tau)
        q = q + h6 * (qd + 2.0 * (v2 + v3) + v4)
        qd = qd + h6 * (a1 + 2.0 * (a2 + a3) + a4)
    return q, qd


@pytest.mark.parametrize('substeps', [1, 3])
def test_step_is_rk4_over_acceleration_bit_for_bit(substeps: int) -> None:
    true = RobotModel([0.2, -0.1, 0.3])
    plant = Plant(true, RobotModel(), Friction((0.1, 0.3, 0.2), (2.0, 1.0, 4.0)),
                  Disturbance((4.0, 5.0, 6.0), 1.3), (0.1, -0.2, 0.3), (0.0, 0.5, -1.0),
                  substeps=substeps, torque_limits_nm=(300.0, 300.0, 150.0))
    rng = np.random.default_rng(2)
    for k in range(300):
        tau = rng.normal(0, 60, 3) if k % 50 else np.array([400.0, -500.0, 0.0])  # saturates
        q, qd = reference_step(plant, tau)
        plant.step(tau)
        assert plant.q.tolist() == q.tolist() and plant.qd.tolist() == qd.tolist(), k
    # A friction, disturbance, true model or torque limit swapped in later is used from the
    # next step on.
    for change in ('friction', 'disturbance', 'true_model', 'torque_limits_nm'):
        if change == 'friction':
            plant.friction = Friction((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        elif change == 'disturbance':
            plant.disturbance = Disturbance((1.0, -2.0, 3.0), 0.4)
        elif change == 'true_model':
            plant.true_model = RobotModel([0.5, 0.5, 0.5])
        else:
            plant.torque_limits_nm = (0.5, 300.0, 300.0)
        q, qd = reference_step(plant, np.ones(3))
        plant.step(np.ones(3))
        assert plant.q.tolist() == q.tolist() and plant.qd.tolist() == qd.tolist(), change
    assert plant.applied_torque_nm.tolist() == [0.5, 1.0, 1.0]


def test_step_from_rest_takes_the_sign_of_zero_velocity_as_zero() -> None:
    """Every default run starts at qd0 = 0: the first RK4 stage takes Coulomb friction's
    sign(0) = 0 on every joint, as NumPy's sign does (a ``>=`` for ``>`` in the written-out
    friction fails here), -0.0 included."""
    friction = Friction((3.0, 4.0, 5.0), (2.0, 2.0, 2.0))
    for qd0 in ((0.0, 0.0, 0.0), (-0.0, -0.0, -0.0)):
        plant = Plant(RobotModel(), RobotModel(), friction, Disturbance((0.0, 0.0, 0.0)),
                      (0.1, -0.2, 0.3), qd0)
        tau = plant.true_model.inverse_dynamics(plant.q, plant.qd, np.zeros(3))  # holds still
        q, qd = reference_step(plant, tau)
        plant.step(tau)
        assert plant.q.tolist() == q.tolist() and plant.qd.tolist() == qd.tolist()


def test_a_command_of_another_length_is_refused() -> None:
    plant = Plant(RobotModel(), RobotModel(), Friction(), Disturbance())
    with pytest.raises(ValueError):
        plant.step(np.ones(4))
    with pytest.raises(ValueError):
        plant.step(np.ones(2))
    plant.step(7.0)  # one value for every joint, as NumPy broadcasting always allowed
    assert plant.applied_torque_nm.tolist() == [7.0, 7.0, 7.0]


def test_lumped_disturbance_is_the_numpy_expression_to_the_bit() -> None:
    """The published ground truth psi = tau - (M_c qdd + C_c qd + G_c) with qdd from the float
    acceleration equals the same with NumPy's acceleration(), zero velocities included."""
    nominal = RobotModel()
    friction = Friction((0.1, 0.3, 0.2), (2.0, 1.0, 4.0))
    plant = Plant(RobotModel([0.2, -0.1, 0.3]), nominal, friction,
                  Disturbance((4.0, 5.0, 6.0), 1.3))
    rng = np.random.default_rng(7)
    for k in range(200):
        plant.q, plant.step_count = rng.uniform(-2, 2, 3), k
        plant.qd = np.array([0.0, -0.0, 0.0]) if k % 7 == 0 else rng.normal(0, 1, 3)
        plant.applied_torque_nm = rng.normal(0, 50, 3)
        tau = plant.applied_torque_nm
        qdd = plant.acceleration(plant.q, plant.qd, plant.time_s, tau)
        expected = tau - nominal.inverse_dynamics(plant.q, plant.qd, qdd)
        assert plant.lumped_disturbance_nm().tolist() == expected.tolist(), k
