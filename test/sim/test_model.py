"""The rigid-body model: Table 1 in the URDF, and the identities every manipulator model obeys."""

from __future__ import annotations

import numpy as np
import pytest

from fara_common.errors import DomainError
from fara_common.model import RobotModel, urdf_effort_limits
from fara_sim.plant import NO_DISTURBANCE, NO_FRICTION, Plant

G = 9.81
M2, M3 = 35.6, 58.9
C2X, C3X, C3Z = -0.0055, 0.0546, 0.0805
L2 = 0.255


@pytest.fixture(scope='module')
def model() -> RobotModel:
    return RobotModel()


def random_states(n: int, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(-np.pi, np.pi, size=(n, 3)), rng.uniform(-2.0, 2.0, size=(n, 3))


def test_urdf_carries_table1(model: RobotModel) -> None:
    masses = [model.model.inertias[i].mass for i in (1, 2, 3)]
    assert masses == pytest.approx([56.5, 35.6, 58.9])
    levers = [np.array(model.model.inertias[i].lever) for i in (1, 2, 3)]
    assert levers[0] == pytest.approx([-0.0983, -0.0029, -0.0854])
    assert levers[1] == pytest.approx([-0.0055, 0.000001, -0.1569])
    assert levers[2] == pytest.approx([0.0546, -0.00001, 0.0805])
    diag = [np.diag(model.model.inertias[i].inertia) for i in (1, 2, 3)]
    assert diag[0] == pytest.approx([0.39, 0.59, 0.56])
    assert diag[1] == pytest.approx([0.76, 0.44, 0.39])
    assert diag[2] == pytest.approx([0.22, 1.2, 1.2])
    assert urdf_effort_limits() == [300.0, 300.0, 150.0]


def test_mass_matrix_symmetric_positive_definite(model: RobotModel) -> None:
    qs, _ = random_states(200)
    for q in qs:
        m = model.mass_matrix(q)
        assert np.allclose(m, m.T, atol=1e-14)
        assert np.linalg.eigvalsh(m).min() > 0.1  # kg m^2: the smallest link inertia is 0.22


def test_mdot_minus_2c_is_skew_symmetric(model: RobotModel) -> None:
    qs, qds = random_states(50, seed=2)
    h = 1e-6
    for q, qd in zip(qs, qds):
        mdot = (model.mass_matrix(q + h * qd) - model.mass_matrix(q - h * qd)) / (2 * h)
        n = mdot - 2.0 * model.coriolis_matrix(q, qd)
        assert np.abs(n + n.T).max() < 1e-6 * max(1.0, np.abs(mdot).max())


def test_coriolis_and_gravity_make_nonlinear_effects(model: RobotModel) -> None:
    qs, qds = random_states(20, seed=3)
    for q, qd in zip(qs, qds):
        nle = model.coriolis_matrix(q, qd) @ qd + model.gravity(q)
        assert np.allclose(nle, model.nonlinear_effects(q, qd), atol=1e-10)


def test_inverse_dynamics_of_forward_dynamics_returns_tau(model: RobotModel) -> None:
    qs, qds = random_states(100, seed=4)
    rng = np.random.default_rng(5)
    for q, qd in zip(qs, qds):
        tau = rng.uniform(-200, 200, size=3)
        qdd = model.forward_dynamics(q, qd, tau)
        assert np.allclose(model.inverse_dynamics(q, qd, qdd), tau, atol=1e-9)
        assert np.allclose(model.mass_matrix(q) @ qdd + model.nonlinear_effects(q, qd), tau,
                           atol=1e-9)


def test_gravity_matches_hand_computation(model: RobotModel) -> None:
    # At q = 0 the upper arm hangs along -z and the forearm points along +x (URDF comment).
    # G = dV/dq with V = sum m g z; turning about y by dq moves a point at x by dz = -x dq, so
    # G2 = -g (m2 c2x + m3 c3x), G3 = -g m3 c3x and G1 = 0 (vertical axis).
    g0 = model.gravity(np.zeros(3))
    assert g0 == pytest.approx([0.0, -G * (M2 * C2X + M3 * C3X), -G * M3 * C3X], abs=1e-9)
    # Elbow at +90 deg: the forearm points down (-z), its centre of mass at x = c3z, z = -c3x
    # relative to the elbow, so G3 = -g m3 c3z and G2 = -g (m2 c2x + m3 c3z).
    g1 = model.gravity(np.array([0.0, 0.0, np.pi / 2]))
    assert g1 == pytest.approx([0.0, -G * (M2 * C2X + M3 * C3Z), -G * M3 * C3Z], abs=1e-9)


def test_energy_is_conserved_without_torque_friction_or_disturbance(model: RobotModel) -> None:
    plant = Plant(model, model, NO_FRICTION, NO_DISTURBANCE, (0.3, 0.8, -0.5), (0.5, -0.3, 0.2))

    def energy() -> float:
        return model.kinetic_energy(plant.q, plant.qd) + model.potential_energy(plant.q)

    e0 = energy()
    moved = 0.0
    worst = 0.0
    for _ in range(10_000):  # 10 s at 1 ms
        plant.step(np.zeros(3))
        worst = max(worst, abs(energy() - e0))
        moved = max(moved, model.kinetic_energy(plant.q, plant.qd))
    assert moved > 1.0  # J: the arm really swings, so the check is not vacuous
    assert worst / abs(e0) < 1e-6


def test_mass_error_scales_links() -> None:
    nominal, heavy = RobotModel(), RobotModel([0.1, 0.2, -0.3])
    q = np.array([0.2, 0.4, -0.3])
    assert heavy.model.inertias[2].mass == pytest.approx(35.6 * 1.2)
    assert heavy.model.inertias[3].mass == pytest.approx(58.9 * 0.7)
    assert not np.allclose(heavy.mass_matrix(q), nominal.mass_matrix(q))
    with pytest.raises(DomainError, match='mass_error'):
        RobotModel([0.0, -1.0, 0.0])


def test_tool_position_at_zero(model: RobotModel) -> None:
    # Column 0.15 m, upper arm 0.255 m down, forearm 0.41 m forward.
    assert model.tool_position(np.zeros(3)) == pytest.approx([0.41, 0.0, 0.15 - L2])
