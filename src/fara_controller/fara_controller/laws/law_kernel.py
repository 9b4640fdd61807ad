"""The interface every control law implements: one compiled function, its acceleration command.

Every law of the paper has the computed-torque form ``tau = V^+ (v - H)`` with ``V^+ = M_c``
(eq 17 and the ``V^-1(...)`` of eq 29-30), i.e. ``tau = M_c v + C_c qd + G_c``, plus, for a law
that uses the observer, ``tau_ob = -V^+ y3_hat = psi_hat`` (the estimated lumped uncertainty
torque, N m). A law therefore only states its *acceleration command* v (rad/s^2) from the
tracking error; the torque, the observer term and the saturation are computed once, in
:mod:`fara_controller.laws.torque`.

A law's command is a kernel (:func:`fara_common.compiled.kernel`) of signature
:data:`LAW_SIGNATURE`::

    command(gains, e, e_dot, qdd_ref, v, s) -> guard

with ``gains`` the law's gains in the order of its gains dataclass (floats), ``e = q - q_d``
(rad), ``e_dot = qd - qd_d`` (rad/s) and ``qdd_ref`` (rad/s^2) per joint (Section 3.3); it
writes the acceleration command ``v`` (rad/s^2) and its sliding variable ``s`` (the units of
its surface) per joint, and returns the joints whose singularity guard changed the value this
step as a bit mask (bit j for joint j; 0 for a law without a guard). It must allocate nothing.

:class:`Law` is one law with its gains, callable from Python (tests, studies, the controller
core); the compiled loops take ``spec.command`` itself as a first-class function.
"""

from __future__ import annotations

from collections.abc import Callable
import dataclasses
from dataclasses import astuple, dataclass, field
from typing import Any, NamedTuple

from numba import types
import numpy as np

from fara_common.compiled import kernel
from fara_common.errors import DomainError
from fara_common.mathutil import FloatArray

_ARR = types.float64[:]
LAW_SIGNATURE = types.int64(_ARR, _ARR, _ARR, _ARR, _ARR, _ARR)
"""``command(gains, e, e_dot, qdd_ref, v, s) -> guard bit mask`` (module docstring)."""
LAW_FUNCTION = types.FunctionType(LAW_SIGNATURE)
"""The type of a law's command as an argument of another kernel."""


class LawOutput(NamedTuple):
    """What a law returns for one control step, or for each row of arrays of rows."""

    v: FloatArray
    """Acceleration command (rad/s^2)."""
    s: FloatArray
    """Sliding variable (units of the law's surface: rad for eq 13 and NFTSMC, rad/s for SMC)."""
    guard_active: FloatArray
    """Boolean per joint: the law replaced a singular factor by its guarded value this step."""


class Deviation(NamedTuple):
    """Where a law departs from the printed paper (the report's deviations table)."""

    where: str
    """The paper's place: ``'eq 13, surface'``."""
    printed: str
    implemented: str
    why: str


@dataclass(frozen=True)
class LawSpec:
    """A control law, declared once in its own module as ``LAW = LawSpec(...)``: everything
    the rest of the suite knows of it (the nodes' parameters and help, the command line, the
    configuration files and their docs, the figures, the reports and the studies) comes from
    here."""

    name: str
    """The name on the command line and in the ``controller`` parameter (a Python identifier,
    lower case: the per-law node is ``fara_<name>``)."""
    label: str
    """How tables, figures and reports name it (``'SMC'``)."""
    summary: str
    """One line for ``--help``: what it is, with its equation (``'conventional sliding-mode
    control, eq 29'``)."""
    uses_observer: bool
    """True if its torque takes the observer's estimate (tau_ob of eq 17); the studies give a
    law without it the estimate as a variant (ablation), and take it away from one with it."""
    gains: type
    """Its gains: a frozen dataclass of :func:`fara_common.parameters.param` fields, each with
    its default, unit, range and description (the ROS parameters ``<name>.<field>``). The
    tuning study searches every field within its declared range (log scale for a quantity with
    a unit, linear for an exponent; :mod:`fara_studies.tuning.space`)."""
    command: Callable[..., int]
    """Its command kernel (:data:`LAW_SIGNATURE`)."""
    guarded: bool = False
    """True if its command has a singularity guard (the bit mask it returns; the reports count
    how often it acts)."""
    colour: str = 'tab:gray'
    """Its colour in every figure (a Matplotlib colour)."""
    linestyle: str = '-'
    marker: str = 'D'
    gains_source: str = 'not given by the paper'
    """Where its default gains come from (the parameter files' header: ``'Table 2'``)."""
    order: int | None = None
    """Where it comes in tables, figures and the studies' law lists (smaller first); the
    built-in laws take 0 to 3, a law that declares none comes after them, by name."""
    paper_rmse_rad: tuple[float, float, float] | None = None
    """The paper's Table 3 row for this law (E1, E2, E3 in rad), if the paper has one."""
    ablation: dict[str, dict[str, float]] = field(default_factory=dict)
    """Extra gain sets the ablation study also runs, by label (``{'stiff': {'kp': ...}}``)."""
    deviations: tuple[Deviation, ...] = ()
    """Where it departs from the printed paper (its module's docstring derives each)."""

    def __post_init__(self) -> None:
        if not self.name.isidentifier() or self.name != self.name.lower():
            raise DomainError(f'a law name must be a lower-case identifier, got {self.name!r}')
        if not dataclasses.is_dataclass(self.gains):
            raise DomainError(f'{self.name}: gains must be a dataclass of declared parameters')


def gain_array(gains: Any) -> FloatArray:
    """A gains dataclass as the kernel's ``gains`` argument: its fields in order, as floats."""
    return np.array([float(x) for x in astuple(gains)], dtype=np.float64)


@kernel(signature=types.void(LAW_FUNCTION, _ARR, types.float64[:, :], types.float64[:, :],
                             types.float64[:, :], types.float64[:, :], types.float64[:, :],
                             types.boolean[:, :]))
def command_rows(command, gains, e, e_dot, qdd_ref, v, s, guard) -> None:
    """``command`` on each row of ``(rows, joints)`` arrays (a recorded run's errors)."""
    n = e.shape[1]
    for k in range(e.shape[0]):
        mask = command(gains, e[k], e_dot[k], qdd_ref[k], v[k], s[k])
        for j in range(n):
            guard[k, j] = (mask >> j) & 1


PROBE_STATES = ((0.0, 0.0), (1e-3, -1e-3), (-1e-3, 1e-3), (0.1, 0.1))
"""``(e, e_dot)`` (rad, rad/s) at which a law's command must be finite with its gains."""


class Law:
    """A law with its gains: ``spec`` and ``gains`` (an instance of ``spec.gains``).

    Raises DomainError, naming the law, if the command is not finite at one of
    :data:`PROBE_STATES` (on every joint, zero reference acceleration) with these gains: a gain
    whose powers overflow (``kappa1 -> 0`` makes ``kappa1^(-1/rho1)`` infinite) is refused
    where the parameters are set, not at the first step.
    """

    def __init__(self, spec: LawSpec, gains: Any = None) -> None:
        self.spec = spec
        self.gains = spec.gains() if gains is None else gains
        self.gain_values = gain_array(self.gains)
        zero = np.zeros(3)
        for e, e_dot in PROBE_STATES:
            out = self.command(np.full(3, e), np.full(3, e_dot), zero)
            if not (np.isfinite(out.v).all() and np.isfinite(out.s).all()):
                raise DomainError(f'{spec.name}: the command is not finite at e = {e} rad, '
                                  f'e_dot = {e_dot} rad/s with these gains')

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def uses_observer(self) -> bool:
        return self.spec.uses_observer

    def command(self, e: FloatArray, e_dot: FloatArray, qdd_ref: FloatArray) -> LawOutput:
        """The command for one step (vectors of one value per joint) or for each row of
        ``(rows, joints)`` arrays."""
        e, e_dot, qdd_ref = (np.ascontiguousarray(x, dtype=np.float64)
                             for x in (e, e_dot, qdd_ref))
        if e.ndim == 1:
            v, s = np.empty_like(e), np.empty_like(e)
            mask = self.spec.command(self.gain_values, e, e_dot, qdd_ref, v, s)
            return LawOutput(v, s, np.array([(mask >> j) & 1 for j in range(e.shape[0])],
                                            dtype=bool))
        v, s = np.empty_like(e), np.empty_like(e)
        guard = np.empty(e.shape, dtype=bool)
        command_rows(self.spec.command, self.gain_values, e, e_dot, qdd_ref, v, s, guard)
        return LawOutput(v, s, guard)
