"""Plant side of the simulation: friction, disturbance and the integrator."""

from fara_sim.plant.plant import NS_PER_S, Plant
from fara_sim.plant.uncertainty import NO_DISTURBANCE, NO_FRICTION, Disturbance, Friction

__all__ = [
    'NO_DISTURBANCE',
    'NO_FRICTION',
    'NS_PER_S',
    'Disturbance',
    'Friction',
    'Plant',
]

from fara_sim.plant.config import DEFAULT_TORQUE_LIMITS_NM, PlantConfig  # noqa: E402

__all__ += ['DEFAULT_TORQUE_LIMITS_NM', 'PlantConfig']
