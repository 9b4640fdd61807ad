"""The common interface of the control laws.

Every law of the paper has the computed-torque form ``tau = V^+ (v - H)`` with ``V^+ = M_c``
(eq 17 and the ``V^-1(...)`` of eq 29-30), i.e. ``tau = M_c v + C_c qd + G_c``, plus, for a law
that uses the observer, ``tau_ob = -V^+ y3_hat = psi_hat`` (the estimated lumped uncertainty
torque, N m). A law therefore only states its *acceleration command* v (rad/s^2) from the
tracking error; the torque, the observer term and the saturation are computed once, in
:mod:`fara_controller.laws.tracking`.

Errors follow Section 3.3: ``e = q - q_d`` (rad), ``e_dot = qd - qd_d`` (rad/s).
"""

from __future__ import annotations

from typing import ClassVar, NamedTuple, Protocol

from fara_common.mathutil import FloatArray


class LawOutput(NamedTuple):
    """What a law returns for one control step (every field per joint)."""

    v: FloatArray
    """Acceleration command (rad/s^2)."""
    s: FloatArray
    """Sliding variable (units of the law's surface: rad for eq 13 and NFTSMC, rad/s for SMC)."""
    guard_active: FloatArray
    """Boolean per joint: the law replaced a singular factor by its guarded value this step."""


class ControlLaw(Protocol):
    """A tracking law: maps the error and the reference to an acceleration command."""

    name: ClassVar[str]
    uses_observer: ClassVar[bool]

    def command(self, e: FloatArray, e_dot: FloatArray, qdd_ref: FloatArray) -> LawOutput:
        """Acceleration command from error ``e`` (rad), ``e_dot`` (rad/s) and reference
        acceleration ``qdd_ref`` (rad/s^2)."""
        ...
