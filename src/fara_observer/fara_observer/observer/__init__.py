"""The observer of eq 9, compiled (no ROS import)."""

from fara_observer.observer.usosmdo import ObserverGains, Usosmdo, psi1, psi2

__all__ = ['ObserverGains', 'Usosmdo', 'psi1', 'psi2']
