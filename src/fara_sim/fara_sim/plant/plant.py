"""The simulated "true" arm: eq 2 integrated with fixed-step RK4 and zero-order-hold torque.

Reading of the paper's "Euler ... ODE5 0.001 s": the controller runs at a fixed period h (1 ms),
the torque is held constant over each period (zero-order hold), and the continuous plant is
integrated across the period by classical RK4 with ``substeps`` equal sub-steps (RK4 or finer).
Torque is clipped to the actuator limits before it is applied; the clipped value is what the
plant reports as applied (``JointState.effort``). The equations and the step are the compiled
functions of :mod:`fara_sim.plant.step`; this class holds their record and says what it means.

Time is kept as an integer step count so that ``t_k = t0 + k h`` is exact and matches the
nanosecond stamps of the ROS nodes.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cache

import numpy as np

from fara_common.compiled import entry_point, vector
from fara_common.errors import DomainError
from fara_common.mathutil import FloatArray, as_vector, require_positive
from fara_common.model.dynamics import dynamics_dtype
from fara_common.model.robot import N_JOINTS, RobotModel
from fara_common.units import NS_PER_S
from fara_sim.plant import step as kernels
from fara_sim.plant.sensor import Encoder
from fara_sim.plant.uncertainty import Disturbance, Friction


class Plant:
    """Fixed-step simulation of the true arm with friction and disturbance.

    Args:
        true_model: rigid-body model of the real arm (may carry a mass/inertia error).
        nominal_model: the model the controller and observer use; only used to report the
            ground-truth lumped uncertainty psi of eq 3.
        friction, disturbance: the unknown torques of Section 4.1.
        q0_rad, qd0_rad_s: initial state.
        dt_s: control period h (s); the zero-order-hold interval.
        substeps: RK4 steps per period (>= 1).
        torque_limits_nm: per-joint actuator limit (N m); defaults to the URDF effort limits.
        encoder_bits: 0 for ideal sensing (the paper's assumption), else the resolution of
            the position encoders; see :mod:`fara_sim.plant.sensor`.
        noise_rad, noise_seed: Gaussian position noise (standard deviation, rad) before the
            encoder, drawn from ``numpy.random.default_rng(noise_seed)`` one row per sample
            (the sensing study; 0: none).

    ``q``, ``qd`` are the true state; ``q_meas``, ``qd_meas`` what the sensors report (equal
    under ideal sensing). Every one of them, and ``applied_torque_nm``, is a copy.
    """

    def __init__(
        self,
        true_model: RobotModel,
        nominal_model: RobotModel,
        friction: Friction,
        disturbance: Disturbance,
        q0_rad: Sequence[float] = (0.0, 0.0, 0.0),
        qd0_rad_s: Sequence[float] = (0.0, 0.0, 0.0),
        dt_s: float = 1e-3,
        substeps: int = 1,
        torque_limits_nm: Sequence[float] | None = None,
        encoder_bits: int = 0,
        noise_rad: float = 0.0,
        noise_seed: int = 0,
    ) -> None:
        self.true_model = true_model
        self.nominal_model = nominal_model
        _plant_step(), _lumped_truth()  # compiled (or loaded) now, not at the first step
        self.record = np.zeros(1, kernels.plant_dtype(N_JOINTS))
        self._rec = self.record[0]
        dt_ns = int(round(require_positive('dt_s', dt_s) * NS_PER_S))
        if dt_ns <= 0 or abs(dt_ns / NS_PER_S - dt_s) > 1e-12:
            raise DomainError(f'dt_s must be a whole number of nanoseconds, got {dt_s}')
        if int(substeps) < 1:
            raise DomainError(f'substeps must be >= 1, got {substeps}')
        if not (noise_rad >= 0.0 and np.isfinite(noise_rad)):
            raise DomainError(f'noise_rad must be >= 0, got {noise_rad}')
        self._rec['dt_ns'] = dt_ns
        self._rec['substeps'] = int(substeps)
        self._dt_ns = dt_ns  # fixed for the plant's life
        self._count = self.record['step_count']  # a view: [0] is the count
        self._views = {name: self._rec[name] for name in (
            'q', 'qd', 'q_meas', 'qd_meas', 'applied')}  # views into the record, made once
        self.friction = friction
        self.disturbance = disturbance
        self.torque_limits_nm = (true_model.effort_limits if torque_limits_nm is None
                                 else torque_limits_nm)
        self.encoder = Encoder(encoder_bits, self.dt_s)
        self.noise_rad = float(noise_rad)
        self._rng = np.random.default_rng(noise_seed)
        self._rec['quantum'] = self.encoder.quantum_rad
        self._rec['differenced'] = bool(self.encoder.bits) or self.noise_rad > 0.0
        self._no_noise = np.zeros(N_JOINTS)
        self.reset(q0_rad, qd0_rad_s)

    # --- configuration, written into the record ----------------------------------------------
    @property
    def friction(self) -> Friction:
        return self._friction

    @friction.setter
    def friction(self, friction: Friction) -> None:
        self._friction = friction
        self._rec['coulomb'] = as_vector(friction.coulomb_nm, N_JOINTS, 'coulomb_nm')
        self._rec['viscous'] = as_vector(friction.viscous_nms, N_JOINTS, 'viscous_nms')

    @property
    def disturbance(self) -> Disturbance:
        return self._disturbance

    @disturbance.setter
    def disturbance(self, disturbance: Disturbance) -> None:
        self._disturbance = disturbance
        self._rec['amplitude'] = as_vector(disturbance.amplitude_nm, N_JOINTS, 'amplitude_nm')
        self._rec['omega'] = float(disturbance.omega_rad_s)

    @property
    def torque_limits_nm(self) -> FloatArray:
        """Per-joint actuator limits (N m), > 0."""
        return self._rec['limits'].copy()

    @torque_limits_nm.setter
    def torque_limits_nm(self, limits_nm: Sequence[float]) -> None:
        lim = as_vector(limits_nm, N_JOINTS, 'torque_limits_nm')
        if np.any(lim <= 0):
            raise DomainError('torque limits must be > 0')
        self._rec['limits'] = lim

    # --- state ---------------------------------------------------------------------------------
    def reset(self, q0_rad: Sequence[float], qd0_rad_s: Sequence[float]) -> None:
        """Put the arm at ``(q0, qd0)`` at step 0 with zero applied torque, and read the
        sensors (the noise generator restarts)."""
        r = self._rec
        r['q'] = as_vector(q0_rad, N_JOINTS, 'q0_rad')
        r['qd'] = as_vector(qd0_rad_s, N_JOINTS, 'qd0_rad_s')
        r['step_count'] = 0
        r['applied'] = 0.0
        kernels.measure(r, self._noise(), True)

    def _noise(self) -> FloatArray:
        """The next sample's position noise (rad)."""
        if not self.noise_rad:
            return self._no_noise
        return self.noise_rad * self._rng.standard_normal(N_JOINTS)

    def noise_rows(self, rows: int) -> FloatArray:
        """The next ``rows`` samples' position noise, ``(rows, joints)`` (rad): what as many
        :meth:`step` calls would draw (zeros without noise)."""
        if not self.noise_rad:
            return np.zeros((rows, N_JOINTS))
        return self.noise_rad * self._rng.standard_normal((rows, N_JOINTS))

    def continue_from(self, other: Plant) -> None:
        """Take ``other``'s state, time, applied torque and last sensor reading (a plant
        reconfigured mid-run: differencing continues from the current position)."""
        for name in ('q', 'qd', 'q_meas', 'qd_meas', 'q_prev', 'applied', 'step_count'):
            self._rec[name] = other._rec[name]

    @property
    def q(self) -> FloatArray:
        """True joint position (rad)."""
        return self._views['q'].copy()

    @property
    def qd(self) -> FloatArray:
        """True joint velocity (rad/s)."""
        return self._views['qd'].copy()

    @property
    def q_meas(self) -> FloatArray:
        """Measured joint position (rad)."""
        return self._views['q_meas'].copy()

    @property
    def qd_meas(self) -> FloatArray:
        """Measured joint velocity (rad/s)."""
        return self._views['qd_meas'].copy()

    @property
    def applied_torque_nm(self) -> FloatArray:
        """Torque held over the last period (N m), after the clip."""
        return self._views['applied'].copy()

    @property
    def step_count(self) -> int:
        """Periods integrated since step 0."""
        return int(self._count[0])

    @property
    def dt_ns(self) -> int:
        """Control period h (ns)."""
        return self._dt_ns

    @property
    def substeps(self) -> int:
        """RK4 steps per period."""
        return int(self._rec['substeps'])

    @property
    def dt_s(self) -> float:
        """Control period h (s)."""
        return self.dt_ns / NS_PER_S

    @property
    def time_ns(self) -> int:
        """Simulated time of the current state (ns)."""
        return self.step_count * self.dt_ns

    @property
    def time_s(self) -> float:
        """Simulated time of the current state (s)."""
        return self.time_ns / NS_PER_S

    # --- the step --------------------------------------------------------------------------------
    def step(self, tau_nm: FloatArray) -> bool:
        """Hold ``tau_nm`` (N m, 3 values, clipped to the limits) for one period and integrate
        (:func:`fara_sim.plant.step.plant_step`); False, nothing changed, if that would leave a
        non-finite state."""
        try:
            tau = vector(tau_nm, N_JOINTS)
        except ValueError:
            raise ValueError(f'a torque has {N_JOINTS} values, got {tau_nm!r}') from None
        return bool(_plant_step()(self.true_model.dynamics, self.record, tau, self._noise()))

    def lumped_disturbance_nm(self) -> FloatArray:
        """Ground-truth lumped uncertainty psi of eq 3 (N m) at the current state
        (:func:`fara_sim.plant.step.lumped_truth`)."""
        out = np.empty(N_JOINTS)
        _lumped_truth()(self.true_model.dynamics, self.nominal_model.dynamics, self.record, out)
        return out


@cache
def _plant_step():  # noqa: ANN202 (numba's entry point)
    """:func:`~fara_sim.plant.step.plant_step` for this arm's records and vectors."""
    z = np.zeros(N_JOINTS)
    return entry_point(kernels.plant_step, np.zeros(1, dynamics_dtype(N_JOINTS)),
                       np.zeros(1, kernels.plant_dtype(N_JOINTS)), z, z)


@cache
def _lumped_truth():  # noqa: ANN202 (numba's entry point)
    """:func:`~fara_sim.plant.step.lumped_truth` for this arm's records."""
    dyn = np.zeros(1, dynamics_dtype(N_JOINTS))
    return entry_point(kernels.lumped_truth, dyn, dyn,
                       np.zeros(1, kernels.plant_dtype(N_JOINTS)), np.zeros(N_JOINTS))
