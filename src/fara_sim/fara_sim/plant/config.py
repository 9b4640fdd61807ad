"""Declared configuration of the simulated arm (the plant node's parameters)."""

from __future__ import annotations

from dataclasses import dataclass

from fara_common.errors import DomainError
from fara_common.mathutil import as_vector
from fara_common.model.robot import DEFAULT_TORQUE_LIMITS_NM, N_JOINTS, RobotModel
from fara_common.parameters import param
from fara_sim.plant.plant import Plant
from fara_sim.plant.sensor import Encoder
from fara_sim.plant.uncertainty import Disturbance, Friction


@dataclass(frozen=True)
class PlantConfig:
    """The true arm, its uncertainty and its initial state (defaults: Section 4.1).

    The paper gives no initial state; the reference of eq 28 starts at 0 rad, so the default
    ``q0_rad = (0.1, 0.1, 0.1)`` gives each joint a 0.1 rad initial error and a visible reaching
    phase.
    """

    q0_rad: list[float] = param(
        [0.1, 0.1, 0.1], 'initial joint positions (the reference starts at 0)', unit='rad'
    )
    qd0_rad_s: list[float] = param([0.0, 0.0, 0.0], 'initial joint velocities', unit='rad/s')
    dt_s: float = param(
        0.001, 'control period: plant step, zero-order-hold interval, 1/publish rate', unit='s',
        low=1e-5, high=0.1,
    )
    substeps: int = param(1, 'RK4 sub-steps per control period (>= 1)', low=1, high=1000)
    coulomb_nm: list[float] = param(
        [0.1, 0.1, 0.1], 'Coulomb friction level f_c of Section 4.1 (>= 0)', unit='N m'
    )
    viscous_nms: list[float] = param(
        [2.0, 2.0, 2.0], 'viscous friction coefficient f_v of Section 4.1 (>= 0)', unit='N m s/rad'
    )
    disturbance_amplitude_nm: list[float] = param(
        [4.0, 5.0, 6.0], 'external disturbance amplitude a in a sin(w t), Section 4.1', unit='N m'
    )
    disturbance_omega_rad_s: float = param(
        1.0, 'external disturbance frequency w in a sin(w t)', unit='rad/s'
    )
    mass_error: list[float] = param(
        [0.0, 0.0, 0.0],
        'relative mass/inertia error of each true link against the nominal model (> -1)',
        low=-0.99,
        high=10.0,
    )
    torque_limits_nm: list[float] = param(
        DEFAULT_TORQUE_LIMITS_NM, 'actuator torque limit per joint (> 0)', unit='N m', low=0.0
    )
    encoder_bits: int = param(
        0, 'position encoder resolution in bits per revolution, velocity by backward '
        'difference; 0 = ideal sensing (the paper)', low=0, high=32,
    )

    def __post_init__(self) -> None:
        for name in ('q0_rad', 'qd0_rad_s', 'coulomb_nm', 'viscous_nms',
                     'disturbance_amplitude_nm', 'mass_error', 'torque_limits_nm'):
            as_vector(getattr(self, name), N_JOINTS, name)
        Encoder(self.encoder_bits, self.dt_s)  # validates the resolution
        if min(self.torque_limits_nm) <= 0:
            raise DomainError('torque_limits_nm must be > 0 for every joint')

    def build(self, nominal: RobotModel | None = None) -> Plant:
        """The plant this configuration describes (``nominal`` defaults to Table 1)."""
        return Plant(
            RobotModel(self.mass_error),
            nominal or RobotModel(),
            Friction(self.coulomb_nm, self.viscous_nms),
            Disturbance(self.disturbance_amplitude_nm, self.disturbance_omega_rad_s),
            self.q0_rad,
            self.qd0_rad_s,
            self.dt_s,
            self.substeps,
            self.torque_limits_nm,
            self.encoder_bits,
        )
