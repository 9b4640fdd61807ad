"""Plant side of the simulation: friction, disturbance, reference and the integrator."""

from fara_sim.plant.plant import NS_PER_S, Plant
from fara_sim.plant.trajectory import CosineReference, ReferenceSample
from fara_sim.plant.uncertainty import NO_DISTURBANCE, NO_FRICTION, Disturbance, Friction

__all__ = [
    'NO_DISTURBANCE',
    'NO_FRICTION',
    'NS_PER_S',
    'CosineReference',
    'Disturbance',
    'Friction',
    'Plant',
    'ReferenceSample',
]

from fara_sim.plant.config import DEFAULT_TORQUE_LIMITS_NM, PlantConfig  # noqa: E402

__all__ += ['DEFAULT_TORQUE_LIMITS_NM', 'PlantConfig']
