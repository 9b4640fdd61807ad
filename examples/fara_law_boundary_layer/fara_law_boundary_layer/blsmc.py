"""Sliding-mode control with a boundary layer (Slotine and Li, *Applied Nonlinear Control*,
Prentice Hall 1991, section 7.2), as a law of the fara suite.

The switching term of SMC (eq 29 of the paper) is replaced inside a layer of width phi around
the surface by its linear interpolation, which removes the chattering at the cost of an error
of order phi:

    s   = e_dot + lam e                                                     (rad/s)
    v   = qdd_d - lam e_dot - k s - eta sat(s / phi)                        (rad/s^2)
    sat(x) = x for |x| <= 1, sign(x) otherwise

and the suite adds ``tau = M_c v + C_c qd + G_c``, the saturation and (with ``uses_observer``)
the observer's estimate. Everything the suite needs to know of the law is the ``LAW``
declaration below; setup.py registers it under the entry-point group ``fara.laws``.
"""

from __future__ import annotations

from dataclasses import dataclass

from fara_common.compiled import kernel
from fara_common.parameters import check_fields, param
from fara_controller.laws.law_kernel import LAW_SIGNATURE, LawSpec


@dataclass(frozen=True)
class BoundaryLayerGains:
    """lam (1/s), k (1/s), eta (rad/s^2), phi (rad/s)."""

    lam: float = param(10.0, 'surface slope lambda', unit='1/s', gt=0.0, high=1e4)
    k: float = param(10.0, 'proportional reaching gain k', unit='1/s', gt=0.0, high=1e4)
    eta: float = param(10.0, 'switching gain eta', unit='rad/s^2', gt=0.0, high=1e4)
    phi: float = param(0.01, 'boundary layer width phi', unit='rad/s', gt=0.0, high=10.0)

    def __post_init__(self) -> None:
        check_fields(self)


@kernel(signature=LAW_SIGNATURE)
def command(g, e, e_dot, qdd_ref, v, s) -> int:  # noqa: ANN001 (numba arrays)
    """The acceleration command of the module docstring, per joint; no guard (returns 0)."""
    lam, k, eta, phi = g[0], g[1], g[2], g[3]
    for j in range(e.shape[0]):
        s_j = e_dot[j] + lam * e[j]
        x = s_j / phi
        sat = x if -1.0 <= x <= 1.0 else (1.0 if x > 0.0 else -1.0)
        v[j] = qdd_ref[j] - lam * e_dot[j] - k * s_j - eta * sat
        s[j] = s_j
    return 0


LAW = LawSpec(
    name='blsmc', label='BL-SMC',
    summary='sliding-mode control with a boundary layer (Slotine and Li 1991, section 7.2), '
    'without the observer',
    uses_observer=False, gains=BoundaryLayerGains, command=command,
    gains_source='Slotine and Li give none; chosen like SMC (config of the suite)',
    colour='tab:orange', linestyle=':', marker='P',
)
