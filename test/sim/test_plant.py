"""Friction, disturbance, the reference of eq 28, and the fixed-step plant."""

from __future__ import annotations

import numpy as np
import pytest

from fara_common.errors import DomainError
from fara_common.model import RobotModel
from fara_common.parameters import build, specs
from fara_common.trajectory import CosineReference
from fara_sim.plant import (
    NO_DISTURBANCE,
    NO_FRICTION,
    Disturbance,
    Friction,
    Plant,
    PlantConfig,
    step,
)


@pytest.fixture(scope='module')
def model() -> RobotModel:
    return RobotModel()


def test_friction_and_disturbance_of_section_4_1(model: RobotModel) -> None:
    """F_f = 0.1 sign(qd) + 2 qd and delta = (4, 5, 6) sin(t), as the plant's step computes
    them (distinct coefficients per joint, so a swapped index shows)."""
    plant = Plant(model, model, Friction((0.1, 0.3, 0.2), (2.0, 1.0, 4.0)),
                  Disturbance((4.0, 5.0, 6.0), 1.3))
    rec = plant.record[0]
    qd = np.array([0.5, -0.5, 0.0])
    assert [step.friction(rec, qd, j) for j in range(3)] == pytest.approx(
        [0.1 + 2.0 * 0.5, -0.3 - 1.0 * 0.5, 0.0])
    t = 0.7
    assert [step.disturbance(rec, t, j) for j in range(3)] == pytest.approx(
        [a * np.sin(1.3 * t) for a in (4.0, 5.0, 6.0)])
    with pytest.raises(DomainError):
        Friction((-0.1, 0.1, 0.1))


def test_reference_eq28_and_its_derivatives() -> None:
    ref = CosineReference()
    r0 = ref.sample(0.0)
    assert r0.q == pytest.approx([0.0, 0.0, 0.0])
    t = 1.3
    r = ref.sample(t)
    assert r.q == pytest.approx(
        [0.5 * np.cos(t / 2) - 0.5, 0.3 * np.cos(t) - 0.3, 0.2 * np.cos(t) - 0.2])
    h = 1e-5
    fd_v = (ref.sample(t + h).q - ref.sample(t - h).q) / (2 * h)
    fd_a = (ref.sample(t + h).qd - ref.sample(t - h).qd) / (2 * h)
    assert r.qd == pytest.approx(fd_v, abs=1e-8)
    assert r.qdd == pytest.approx(fd_a, abs=1e-8)
    many = ref.sample_many(np.array([0.0, t]))
    assert many.q[1] == pytest.approx(r.q)


def test_torque_is_clipped_and_reported_as_applied(model: RobotModel) -> None:
    plant = Plant(model, model, NO_FRICTION, NO_DISTURBANCE)
    plant.step(np.array([1000.0, -1000.0, 10.0]))
    assert plant.applied_torque_nm == pytest.approx([300.0, -300.0, 10.0])
    assert plant.time_ns == 1_000_000


def test_rk4_converges_at_fourth_order(model: RobotModel) -> None:
    def final_q(substeps: int) -> np.ndarray:
        p = Plant(model, model, NO_FRICTION, Disturbance(), (0.3, 0.8, -0.5), dt_s=0.01,
                  substeps=substeps)
        for _ in range(50):
            p.step(np.array([1.0, 20.0, 5.0]))
        return p.q

    ref = final_q(64)
    e1 = np.abs(final_q(1) - ref).max()
    e2 = np.abs(final_q(2) - ref).max()
    assert e1 / e2 > 12.0  # 2^4 = 16 for a fourth-order method


def test_lumped_disturbance_is_friction_plus_disturbance_without_mass_error(
    model: RobotModel,
) -> None:
    plant = Plant(model, model, Friction(), Disturbance(), (0.1, 0.2, 0.3), (0.4, -0.2, 0.1))
    for _ in range(700):
        plant.step(np.array([1.0, 30.0, 10.0]))
    qd, t = plant.qd, plant.time_s
    expected = 0.1 * np.sign(qd) + 2.0 * qd + np.array([4.0, 5.0, 6.0]) * np.sin(t)
    assert plant.lumped_disturbance_nm() == pytest.approx(expected, abs=1e-9)


def test_lumped_disturbance_with_mass_error_includes_the_inertia_mismatch(
    model: RobotModel,
) -> None:
    true = RobotModel([0.2, 0.2, 0.2])
    plant = Plant(true, model, NO_FRICTION, NO_DISTURBANCE, (0.1, 0.2, 0.3))
    plant.step(np.array([1.0, 30.0, 10.0]))
    q, qd, tau = plant.q, plant.qd, plant.applied_torque_nm
    qdd = true.forward_dynamics(q, qd, tau)
    # psi = M_Delta qdd + C_Delta qd + G_Delta (eq 3)
    expected = true.inverse_dynamics(q, qd, qdd) - model.inverse_dynamics(q, qd, qdd)
    assert plant.lumped_disturbance_nm() == pytest.approx(expected, abs=1e-9)
    assert np.abs(expected).max() > 1.0


def test_plant_config_declares_and_validates() -> None:
    names = {s.name for s in specs(PlantConfig)}
    assert {'q0_rad', 'dt_s', 'mass_error', 'torque_limits_nm', 'coulomb_nm'} <= names
    assert build(PlantConfig, {'q0_rad': [0.2, 0.0, 0.0]}).q0_rad == [0.2, 0.0, 0.0]
    with pytest.raises(DomainError, match='q0_rad'):
        build(PlantConfig, {'q0_rad': [0.2, 0.0]})
    with pytest.raises(DomainError, match='dt_s'):
        build(PlantConfig, {'dt_s': 0.0})
    with pytest.raises(DomainError, match='torque_limits_nm'):
        build(PlantConfig, {'torque_limits_nm': [1.0, 0.0, 1.0]})


def test_encoder_quantises_position_and_differences_velocity(model: RobotModel) -> None:
    from fara_sim.plant.sensor import Encoder

    quantum = 2 * np.pi / 4096
    q0, qd0 = np.array([0.1, -0.2, 0.3]), np.array([0.5, 0.0, -0.3])
    plant = Plant(model, model, NO_FRICTION, NO_DISTURBANCE, q0, qd0, encoder_bits=12)
    q_m = plant.q_meas
    assert np.abs(q_m - q0).max() <= quantum / 2
    assert np.allclose(q_m / quantum, np.round(q_m / quantum), rtol=0, atol=1e-9)
    assert not np.array_equal(q_m, q0)
    assert plant.qd_meas == pytest.approx(qd0)  # the first reading's velocity is exact
    for _ in range(5):
        before = plant.q_meas
        plant.step(np.array([0.0, 50.0, -20.0]))
        assert plant.q_meas == pytest.approx(quantum * np.round(plant.q / quantum), abs=1e-15)
        assert plant.qd_meas == pytest.approx((plant.q_meas - before) / 1e-3)
    ideal = Plant(model, model, NO_FRICTION, NO_DISTURBANCE, q0, qd0)
    ideal.step(np.array([0.0, 50.0, -20.0]))
    assert np.array_equal(ideal.q_meas, ideal.q) and np.array_equal(ideal.qd_meas, ideal.qd)
    for bad in (4, 40, 1.5):
        with pytest.raises(DomainError):
            Encoder(bad, 1e-3)


def test_position_noise_is_seeded_and_drawn_before_the_encoder(model: RobotModel) -> None:
    """The sensing study's noise: q_m = Q(q + n), n ~ N(0, sigma^2) from the seed, velocity by
    difference; the same seed gives the same readings."""
    def readings(seed: int) -> np.ndarray:
        p = Plant(model, model, NO_FRICTION, NO_DISTURBANCE, (0.1, 0.2, 0.3),
                  noise_rad=1e-3, noise_seed=seed)
        out = [p.q_meas]
        for _ in range(20):
            p.step(np.zeros(3))
            out.append(p.q_meas)
            assert p.qd_meas == pytest.approx((out[-1] - out[-2]) / 1e-3)
        return np.array(out)

    a, b = readings(4), readings(4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, readings(5))
    ideal = Plant(model, model, NO_FRICTION, NO_DISTURBANCE, (0.1, 0.2, 0.3))
    noise = a[0] - ideal.q_meas
    assert 1e-5 < np.abs(noise).max() < 5e-3  # of the order of sigma = 1 mrad
