"""The observer of eq 9 as a plain NumPy module (no ROS import)."""

from fara_observer.observer.usosmdo import ObserverGains, Usosmdo, psi1, psi2

__all__ = ['ObserverGains', 'Usosmdo', 'psi1', 'psi2']
