"""Declared configuration of the simulated arm (the plant node's parameters)."""

from __future__ import annotations

from dataclasses import dataclass

from fara_common.limits import (
    DAMPING_MAX_NMS,
    DISTURBANCE_MAX_NM,
    FREQUENCY_MAX_RAD_S,
    FRICTION_MAX_NM,
    POSITION_MAX_RAD,
    TORQUE_MAX_NM,
    VELOCITY_MAX_RAD_S,
)
from fara_common.model.robot import DEFAULT_TORQUE_LIMITS_NM, RobotModel
from fara_common.parameters import check_fields, param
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
        [0.1, 0.1, 0.1], 'initial joint positions (the reference starts at 0)', unit='rad',
        low=-POSITION_MAX_RAD, high=POSITION_MAX_RAD, read_only=True,
    )
    qd0_rad_s: list[float] = param(
        [0.0, 0.0, 0.0], 'initial joint velocities', unit='rad/s',
        low=-VELOCITY_MAX_RAD_S, high=VELOCITY_MAX_RAD_S, read_only=True,
    )
    dt_s: float = param(
        0.001, 'control period: plant step, zero-order-hold interval, 1/publish rate', unit='s',
        low=1e-5, high=0.1, read_only=True,
    )
    substeps: int = param(1, 'RK4 sub-steps per control period', low=1, high=1000)
    coulomb_nm: list[float] = param(
        [0.1, 0.1, 0.1], 'Coulomb friction level f_c of Section 4.1', unit='N m',
        low=0.0, high=FRICTION_MAX_NM,
    )
    viscous_nms: list[float] = param(
        [2.0, 2.0, 2.0], 'viscous friction coefficient f_v of Section 4.1', unit='N m s/rad',
        low=0.0, high=DAMPING_MAX_NMS,
    )
    disturbance_amplitude_nm: list[float] = param(
        [4.0, 5.0, 6.0], 'external disturbance amplitude a in a sin(w t), Section 4.1', unit='N m',
        low=-DISTURBANCE_MAX_NM, high=DISTURBANCE_MAX_NM,
    )
    disturbance_omega_rad_s: float = param(
        1.0, 'external disturbance frequency w in a sin(w t)', unit='rad/s',
        low=0.0, high=FREQUENCY_MAX_RAD_S,
    )
    mass_error: list[float] = param(
        [0.0, 0.0, 0.0],
        'relative mass/inertia error of each true link against the nominal model',
        low=-0.99,
        high=10.0,
    )
    torque_limits_nm: list[float] = param(
        DEFAULT_TORQUE_LIMITS_NM, 'actuator torque limit per joint', unit='N m',
        gt=0.0, high=TORQUE_MAX_NM,
    )
    encoder_bits: int = param(
        0, 'position encoder resolution in bits per revolution (0 or 8 to 32), velocity by '
        'backward difference; 0 = ideal sensing (the paper)', low=0, high=32,
    )

    def __post_init__(self) -> None:
        check_fields(self)
        Encoder(self.encoder_bits, self.dt_s)  # validates the resolution (0 or 8 to 32)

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

    def build_noisy(self, nominal: RobotModel | None, noise_rad: float, seed: int) -> Plant:
        """:meth:`build` with Gaussian position noise (rad) before the encoder, seeded."""
        plant = self.build(nominal)
        return Plant(plant.true_model, plant.nominal_model, plant.friction, plant.disturbance,
                     self.q0_rad, self.qd0_rad_s, self.dt_s, self.substeps,
                     self.torque_limits_nm, self.encoder_bits, noise_rad, seed)
