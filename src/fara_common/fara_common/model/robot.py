"""The FARA-AT2 (Table 1): its Pinocchio model, from the URDF, and its compiled dynamics.

    M(q) qdd + C(q, qd) qd + G(q) = tau                                   (eq 1, F_f = delta = 0)

q in rad, qd in rad/s, qdd in rad/s^2, tau in N m. The same class gives the controller's and
the observer's nominal model (M_c, C_c, G_c of eq 3) and, with a per-link mass/inertia error,
the "true" plant of eq 2 (M_c + M_Delta, ...).

Pinocchio is the model of record: the ``pinocchio.Model`` built from the URDF (with the mass
error applied to its inertias) is what :attr:`RobotModel.dynamics` is made from, and what a test
checks the compiled dynamics against. The dynamics methods below call the compiled functions of
:mod:`fara_common.model.dynamics` (the ones every kernel uses); kinematics and energies, which
no control step needs, are Pinocchio's.
"""

from __future__ import annotations

from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pinocchio as pin

from fara_common import JOINT_NAMES
from fara_common.errors import DomainError
from fara_common.mathutil import FloatArray, as_vector
from fara_common.model import dynamics

N_JOINTS = len(JOINT_NAMES)


def urdf_path() -> Path:
    """Path of the installed URDF of the arm (package data of ``fara_common``)."""
    return Path(str(resources.files('fara_common') / 'urdf' / 'fara_at2.urdf'))


def urdf_text() -> str:
    """The URDF of the arm as a string (what the plant publishes on /robot_description)."""
    return urdf_path().read_text(encoding='utf-8')


def urdf_effort_limits() -> list[float]:
    """Per-joint actuator limits (N m): the ``effort`` of each joint's ``<limit>`` in the URDF."""
    root = ElementTree.fromstring(urdf_text())
    by_name = {j.get('name'): j for j in root.iter('joint')}
    return [float(by_name[name].find('limit').get('effort')) for name in JOINT_NAMES]


class RobotModel:
    """Pinocchio model of the arm with optional per-link mass/inertia scaling.

    Args:
        mass_error: per-link relative error ``(e1, e2, e3)``; link i's mass and rotational
            inertia are multiplied by ``1 + e_i`` (centres of mass unchanged). Zero gives the
            nominal model of Table 1. Each ``e_i`` must be > -1.
    """

    def __init__(self, mass_error: Sequence[float] | float = 0.0) -> None:
        err = as_vector(mass_error, N_JOINTS, 'mass_error')
        if np.any(err <= -1.0):
            raise DomainError(f'mass_error must be > -1 for every link, got {err.tolist()}')
        self.mass_error = err
        self.model = pin.buildModelFromXML(urdf_text())
        if self.model.nv != N_JOINTS:
            raise DomainError(f'URDF has {self.model.nv} joints, expected {N_JOINTS}')
        for i, e in enumerate(err, start=1):
            inertia = self.model.inertias[i]
            self.model.inertias[i] = pin.Inertia(
                inertia.mass * (1.0 + e), inertia.lever, inertia.inertia * (1.0 + e)
            )
        self.data = self.model.createData()
        self.dynamics = dynamics.from_pinocchio(self.model)
        """The compiled dynamics' record of this model (:mod:`fara_common.model.dynamics`); one
        thread at a time."""
        self.effort_limits: FloatArray = np.array(self.model.effortLimit, dtype=float)
        self._tool = self.model.getFrameId('tool')
        self._zero = np.zeros(N_JOINTS)

    # --- dynamics terms (compiled) -----------------------------------------------------------
    def mass_matrix(self, q: FloatArray) -> FloatArray:
        """Symmetric inertia matrix M(q) (kg m^2)."""
        m = np.empty((N_JOINTS, N_JOINTS))
        dynamics.crba(self.dynamics, _vec(q), m)
        return m

    def gravity(self, q: FloatArray) -> FloatArray:
        """Gravity torque G(q) (N m)."""
        return self.inverse_dynamics(q, self._zero, self._zero)

    def nonlinear_effects(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        """C(q, qd) qd + G(q) (N m)."""
        return self.inverse_dynamics(q, qd, self._zero)

    def forward_dynamics(self, q: FloatArray, qd: FloatArray, tau: FloatArray) -> FloatArray:
        """qdd = M^-1 (tau - C qd - G) (rad/s^2). For the nominal model this is
        ``V(q) tau + H(q, qd)`` of eq 7."""
        out = np.empty(N_JOINTS)
        dynamics.forward_dynamics(self.dynamics, _vec(q), _vec(qd), _vec(tau), out)
        return out

    def inverse_dynamics(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        """tau = M qdd + C qd + G (N m). For the nominal model and ``qdd = v`` this is
        ``V^+ (v - H)`` with ``V^+ = M_c``: the torque of every control law of this project,
        written as an acceleration command v."""
        out = np.empty(N_JOINTS)
        dynamics.rnea(self.dynamics, _vec(q), _vec(qd), _vec(qdd), True, out)
        return out

    def coriolis_matrix(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        """Centripetal-Coriolis matrix C(q, qd) (N m s/rad) with Mdot - 2C skew-symmetric
        (Pinocchio's; no control step uses it)."""
        return np.array(pin.computeCoriolisMatrix(self.model, self.data, _vec(q), _vec(qd)))

    # --- energy and kinematics ---------------------------------------------------------
    def kinetic_energy(self, q: FloatArray, qd: FloatArray) -> float:
        """Kinetic energy 1/2 qd^T M qd (J)."""
        return float(pin.computeKineticEnergy(self.model, self.data, q, qd))

    def potential_energy(self, q: FloatArray) -> float:
        """Gravitational potential energy (J), zero at base height."""
        return float(pin.computePotentialEnergy(self.model, self.data, q))

    def tool_position(self, q: FloatArray) -> FloatArray:
        """Position of the tool point in the base frame (m), by forward kinematics."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return np.array(self.data.oMf[self._tool].translation)


def _vec(x: FloatArray) -> FloatArray:
    return np.ascontiguousarray(x, dtype=np.float64)


DEFAULT_TORQUE_LIMITS_NM: list[float] = urdf_effort_limits()
"""Actuator torque limits of the URDF (``<limit effort>``), N m per joint."""
