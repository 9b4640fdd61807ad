"""A law on the nominal model with saturation: the Python side of
:func:`fara_controller.laws.torque.control_step`, which computes the step (no ROS import)."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache
from typing import NamedTuple

import numpy as np

from fara_common.compiled import entry_point, vector
from fara_common.mathutil import FloatArray, as_vector
from fara_common.model.dynamics import dynamics_dtype
from fara_common.model.robot import N_JOINTS, RobotModel
from fara_common.trajectory import CosineReference, ReferenceSample
from fara_controller.laws.law_kernel import Law
from fara_controller.laws.torque import MAX_GAINS, control_step, controller_dtype, law_address


class ControlStep(NamedTuple):
    """Result of one control step (per joint; arrays of their own)."""

    tau_nm: FloatArray
    """Torque command after saturation (N m)."""
    tau_raw_nm: FloatArray
    """Torque before saturation (N m)."""
    s: FloatArray
    """The law's sliding variable."""
    guard_active: FloatArray
    """Boolean: the law's singularity guard changed the value this step."""
    saturated: FloatArray
    """Boolean: the torque was clipped this step."""


@dataclass
class StepCounters:
    """How often each joint was guarded or saturated, over ``steps`` control steps."""

    steps: int = 0
    guard_active: FloatArray = field(default_factory=lambda: np.zeros(N_JOINTS, dtype=np.int64))
    saturated: FloatArray = field(default_factory=lambda: np.zeros(N_JOINTS, dtype=np.int64))
    non_finite: int = 0


@cache
def _control_step():  # noqa: ANN202 (numba's entry point)
    """:func:`~fara_controller.laws.torque.control_step` for this arm's records and vectors."""
    z = np.zeros(N_JOINTS)
    return entry_point(control_step, np.zeros(1, dynamics_dtype(N_JOINTS)),
                       np.zeros(1, controller_dtype(N_JOINTS)), z, z, 0.0, z)


_MASK = (1 << N_JOINTS) - 1


def _read_only(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


_ADDRESSES: dict[object, np.ndarray] = {}


def _address(law: Law) -> np.ndarray:
    command = law.spec.command
    if command not in _ADDRESSES:  # ~60 us each: once per law and process
        _ADDRESSES[command] = law_address(command)
    return _ADDRESSES[command]


class TrackingController:
    """Applies a :class:`~fara_controller.laws.law_kernel.Law` on the nominal model with torque
    saturation and the reference ``reference`` (eq 28 by default).

    The law can be replaced between two steps (``controller.law = other``); the torque stays
    within the limits whatever the law, so a swap never commands beyond them.
    """

    def __init__(self, model: RobotModel, law: Law, torque_limits_nm: FloatArray,
                 use_observer: bool = True, reference: CosineReference | None = None,
                 observer_term: bool = False) -> None:
        self.model = model
        _control_step()  # compiled (or loaded) now, not at the first step
        self.record = np.zeros(1, controller_dtype(N_JOINTS))
        self._rec = self.record[0]
        self._use_observer = bool(use_observer)
        self._observer_term = bool(observer_term)
        self.law = law
        self._out = tuple(self._rec[name] for name in (  # views into the record, made once
            'q_ref', 'qd_ref', 'qdd_ref', 'tau', 'tau_raw', 's'))
        self.set_torque_limits(torque_limits_nm)
        self.set_reference(reference or CosineReference())
        self._bools = tuple(_read_only(np.array([(m >> j) & 1 for j in range(N_JOINTS)],
                                                dtype=bool)) for m in range(2**N_JOINTS))

    @property
    def law(self) -> Law:
        """The law in use (set it to swap laws from the next step on)."""
        return self._law

    @law.setter
    def law(self, law: Law) -> None:
        values = law.gain_values
        if values.shape[0] > MAX_GAINS:
            raise ValueError(f'law {law.name} declares {values.shape[0]} gains, at most '
                             f'{MAX_GAINS} are supported')
        self._law = law
        r = self._rec
        r['law'] = _address(law)
        r['gains'][:values.shape[0]] = values
        r['n_gains'] = values.shape[0]
        self._update_flag()

    @property
    def use_observer(self) -> bool:
        """False removes the observer term (ablation)."""
        return self._use_observer

    @use_observer.setter
    def use_observer(self, on: bool) -> None:
        self._use_observer = bool(on)
        self._update_flag()

    @property
    def observer_term(self) -> bool:
        """True gives the observer term to a law that does not use it (ablation)."""
        return self._observer_term

    def _update_flag(self) -> None:
        self._rec['add_estimate'] = self.reads_estimate

    @property
    def reads_estimate(self) -> bool:
        """True if the step adds the observer's estimate (the law uses it, or is given it, and
        it is on)."""
        return (self._law.uses_observer or self._observer_term) and self._use_observer

    @property
    def torque_limits_nm(self) -> FloatArray:
        """Saturation per joint (N m)."""
        return self._rec['limits'].copy()

    def set_torque_limits(self, torque_limits_nm: FloatArray) -> None:
        """Saturate at ``torque_limits_nm`` (N m) from the next step on (live reconfiguration)."""
        self._rec['limits'] = as_vector(torque_limits_nm, N_JOINTS, 'torque_limits_nm')

    def set_reference(self, reference: CosineReference) -> None:
        """Track ``reference`` from the next step on."""
        self.reference = reference
        self._rec['amplitude'] = reference.amplitude
        self._rec['omega'] = reference.omega

    @property
    def counters(self) -> StepCounters:
        """The counters since this controller was made (a copy)."""
        r = self._rec
        return StepCounters(int(r['steps']), r['guard_count'].copy(),
                            r['saturated_count'].copy(), int(r['non_finite_steps']))

    def step(self, q: FloatArray, qd: FloatArray, t_s: float, psi_hat_nm: FloatArray
             ) -> tuple[ReferenceSample, ControlStep]:
        """The reference at ``t_s`` (s) and the torque command (N m) for measured ``q`` (rad),
        ``qd`` (rad/s) and the observer's lumped-uncertainty estimate ``psi_hat_nm`` (N m;
        ignored by a law without observer)."""
        n = N_JOINTS
        flags = _control_step()(self.model.dynamics, self.record, vector(q, n),
                                vector(qd, n), float(t_s), vector(psi_hat_nm, n))
        q_ref, qd_ref, qdd_ref, tau, tau_raw, s = (a.copy() for a in self._out)
        bools = self._bools
        return (ReferenceSample(q_ref, qd_ref, qdd_ref),
                ControlStep(tau, tau_raw, s, bools[flags & _MASK], bools[flags >> N_JOINTS]))
