"""The compiled dynamics against Pinocchio, the model of record, on random states.

Every function of :mod:`fara_common.model.dynamics` is compared with the Pinocchio algorithm it
replaces on 1,000 random states of the nominal arm and of arms with a mass error, to 1e-12
relative (the largest difference over a vector or matrix against its largest entry).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from fara_common.errors import DomainError
from fara_common.model import RobotModel
from fara_common.model.dynamics import crba, forward_dynamics, from_pinocchio, rnea

STATES = 1000
REL = 1e-12
MASS_ERRORS = [(0.0, 0.0, 0.0), (0.3, -0.2, 0.1), (-0.5, 2.0, 0.7)]


def rel(x: np.ndarray, ref: np.ndarray) -> float:
    return float(np.abs(x - ref).max() / np.abs(ref).max())


@pytest.fixture(params=MASS_ERRORS, ids=['nominal', 'heavier-lighter', 'far'])
def arm(request: pytest.FixtureRequest) -> tuple[RobotModel, pin.Model, pin.Data]:
    model = RobotModel(request.param)
    reference = pin.buildModelFromXML(open(model_path()).read())  # its own Pinocchio model
    for i, e in enumerate(request.param, start=1):
        inertia = reference.inertias[i]
        reference.inertias[i] = pin.Inertia(inertia.mass * (1.0 + e), inertia.lever,
                                            inertia.inertia * (1.0 + e))
    return model, reference, reference.createData()


def model_path() -> str:
    from fara_common.model import urdf_path
    return str(urdf_path())


def states(seed: int) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    return (rng.uniform(-np.pi, np.pi, (STATES, 3)), rng.uniform(-3.0, 3.0, (STATES, 3)),
            rng.uniform(-50.0, 50.0, (STATES, 3)), rng.uniform(-300.0, 300.0, (STATES, 3)))


def test_every_algorithm_matches_pinocchio_on_random_states(arm) -> None:  # noqa: ANN001
    model, ref, data = arm
    dyn = model.dynamics
    zero = np.zeros(3)
    out, m = np.empty(3), np.empty((3, 3))
    worst = dict.fromkeys(('rnea', 'crba', 'nle', 'gravity', 'aba'), 0.0)
    for q, v, a, tau in zip(*states(7)):
        rnea(dyn, q, v, a, True, out)
        worst['rnea'] = max(worst['rnea'], rel(out, pin.rnea(ref, data, q, v, a)))
        crba(dyn, q, m)
        full = pin.crba(ref, data, q)
        full = np.triu(full) + np.triu(full, 1).T  # Pinocchio fills the upper triangle
        worst['crba'] = max(worst['crba'], rel(m, full))
        rnea(dyn, q, v, zero, True, out)
        worst['nle'] = max(worst['nle'], rel(out, pin.nonLinearEffects(ref, data, q, v)))
        rnea(dyn, q, zero, zero, True, out)
        worst['gravity'] = max(worst['gravity'],
                               rel(out, pin.computeGeneralizedGravity(ref, data, q)))
        forward_dynamics(dyn, q, v, tau, out)
        worst['aba'] = max(worst['aba'], rel(out, pin.aba(ref, data, q, v, tau)))
    assert max(worst.values()) < REL, worst


def test_rnea_without_gravity_is_the_mass_matrix_times_the_acceleration() -> None:
    model = RobotModel()
    q, _, a, _ = (x[0] for x in states(3))
    out = np.empty(3)
    rnea(model.dynamics, q, np.zeros(3), a, False, out)
    assert rel(out, model.mass_matrix(q) @ a) < REL


def test_the_model_comes_from_pinocchio_and_nothing_else() -> None:
    """Changing the Pinocchio model changes the compiled dynamics: the numbers are read from
    it, joint by joint."""
    model = RobotModel()
    q = np.array([0.3, -0.4, 0.5])
    before = model.mass_matrix(q)
    inertia = model.model.inertias[3]
    model.model.inertias[3] = pin.Inertia(2.0 * inertia.mass, inertia.lever, inertia.inertia)
    model.dynamics = from_pinocchio(model.model)
    assert not np.allclose(model.mass_matrix(q), before)
    assert rel(model.mass_matrix(q), np.triu(pin.crba(model.model, model.data, q))
               + np.triu(pin.crba(model.model, model.data, q), 1).T) < REL


def test_a_joint_that_is_not_revolute_is_refused() -> None:
    urdf = open(model_path()).read().replace(
        '<joint name="joint3" type="revolute">', '<joint name="joint3" type="prismatic">')
    with pytest.raises(DomainError, match='joint3.*not a revolute joint'):
        from_pinocchio(pin.buildModelFromXML(urdf))
