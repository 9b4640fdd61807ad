"""The simulated "true" arm: eq 2 integrated with fixed-step RK4 and zero-order-hold torque.

    (M_c + M_Delta) qdd + (C_c + C_Delta) qd + (G_c + G_Delta) + F_f(qd) + delta(t) = tau  (eq 2)

Reading of the paper's "Euler ... ODE5 0.001 s": the controller runs at a fixed period h (1 ms),
the torque is held constant over each period (zero-order hold), and the continuous plant is
integrated across the period by classical RK4 with ``substeps`` equal sub-steps (RK4 or finer).
Torque is clipped to the actuator limits before it is applied; the clipped value is what the
plant reports as applied (``JointState.effort``).

Time is kept as an integer step count so that ``t_k = t0 + k h`` is exact and matches the
nanosecond stamps of the ROS nodes.
"""

from __future__ import annotations

from collections.abc import Sequence
from math import sin

import numpy as np
from numpy import array

from fara_common.errors import DomainError
from fara_common.mathutil import FloatArray, as_vector, require_positive
from fara_common.model.robot import N_JOINTS, RobotModel
from fara_sim.plant.sensor import Encoder
from fara_sim.plant.uncertainty import Disturbance, Friction

NS_PER_S = 1_000_000_000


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

    ``q``, ``qd`` are the true state; ``q_meas``, ``qd_meas`` what the sensors report (the
    same objects under ideal sensing).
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
    ) -> None:
        self.true_model = true_model
        self.nominal_model = nominal_model
        self.friction = friction
        self.disturbance = disturbance
        self.dt_ns = int(round(require_positive('dt_s', dt_s) * NS_PER_S))
        if self.dt_ns <= 0 or abs(self.dt_ns / NS_PER_S - dt_s) > 1e-12:
            raise DomainError(f'dt_s must be a whole number of nanoseconds, got {dt_s}')
        if int(substeps) < 1:
            raise DomainError(f'substeps must be >= 1, got {substeps}')
        self.substeps = int(substeps)
        limits = true_model.effort_limits if torque_limits_nm is None else torque_limits_nm
        self.torque_limits_nm = as_vector(limits, N_JOINTS, 'torque_limits_nm')
        if np.any(self.torque_limits_nm <= 0):
            raise DomainError('torque limits must be > 0')
        self.encoder = Encoder(encoder_bits, self.dt_s)
        self._coefficients_of: tuple[object, object] | None = None
        self.reset(q0_rad, qd0_rad_s)

    def reset(self, q0_rad: Sequence[float], qd0_rad_s: Sequence[float]) -> None:
        """Put the arm at ``(q0, qd0)`` at step 0 with zero applied torque."""
        self.q = as_vector(q0_rad, N_JOINTS, 'q0_rad')
        self.qd = as_vector(qd0_rad_s, N_JOINTS, 'qd0_rad_s')
        self.step_count = 0
        self.applied_torque_nm = np.zeros(N_JOINTS)
        self.q_meas, self.qd_meas = self.encoder.reset(self.q, self.qd)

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

    def saturate(self, tau_nm: FloatArray) -> FloatArray:
        """Clip a torque command to the actuator limits (N m)."""
        lim = self.torque_limits_nm
        return np.minimum(np.maximum(tau_nm, -lim), lim)

    def acceleration(
        self, q: FloatArray, qd: FloatArray, t_s: float, tau: FloatArray
    ) -> FloatArray:
        """True joint acceleration (rad/s^2) of eq 2 under applied torque ``tau`` (N m)."""
        ext = tau - self.friction.torque(qd) - self.disturbance.torque(t_s)
        return self.true_model.forward_dynamics(q, qd, ext)

    def _coefficients(self) -> tuple[list[float], list[float], list[float], float]:
        """F_f and delta coefficients as floats (f_c, f_v, a per joint; w), for step()."""
        src = (self.friction, self.disturbance)
        if self._coefficients_of != src:
            self._coefficients_of = src
            self._coef = (
                as_vector(self.friction.coulomb_nm, N_JOINTS, 'coulomb_nm').tolist(),
                as_vector(self.friction.viscous_nms, N_JOINTS, 'viscous_nms').tolist(),
                as_vector(self.disturbance.amplitude_nm, N_JOINTS, 'amplitude_nm').tolist(),
                float(self.disturbance.omega_rad_s),
            )
        return self._coef

    def step(self, tau_nm: FloatArray) -> None:
        """Hold ``tau_nm`` (clipped to the limits) for one period and integrate with RK4.

        Classical RK4 on ``x = (q, qd)``, ``x' = (qd, qdd(q, qd, t, tau))``, written out so that
        the position stages reuse the velocity stages (k_iq = v_i).

        Hot path: the stage arithmetic and the external torque of :meth:`acceleration`
        (``tau - F_f(v) - delta(t)``, Section 4.1) are evaluated joint by joint on floats, with
        the same operations in the same order as the NumPy expressions, so the same bits (a
        test compares them with RK4 over :meth:`acceleration`); only ABA sees arrays.
        """
        tau = self.saturate(np.asarray(tau_nm, dtype=float))
        h = self.dt_s / self.substeps
        hh, h6 = 0.5 * h, h / 6.0
        t = self.time_s
        fc, fv, amp, w = self._coefficients()
        fd = self.true_model.forward_dynamics
        taus = tau.tolist()

        def accel(q: list[float], v: list[float], t_s: float) -> list[float]:
            sin_t = sin(w * t_s)
            ext = [tj - (cj * ((vj > 0.0) - (vj < 0.0)) + bj * vj) - aj * sin_t
                   for tj, cj, bj, vj, aj in zip(taus, fc, fv, v, amp)]
            return fd(array(q), array(v), array(ext)).tolist()

        q, qd = self.q.tolist(), self.qd.tolist()
        for i in range(self.substeps):
            ti = t + i * h
            a1 = accel(q, qd, ti)
            v2 = [x + hh * a for x, a in zip(qd, a1)]
            a2 = accel([x + hh * v for x, v in zip(q, qd)], v2, ti + hh)
            v3 = [x + hh * a for x, a in zip(qd, a2)]
            a3 = accel([x + hh * v for x, v in zip(q, v2)], v3, ti + hh)
            v4 = [x + h * a for x, a in zip(qd, a3)]
            a4 = accel([x + h * v for x, v in zip(q, v3)], v4, ti + h)
            q = [x + h6 * (v1 + 2.0 * (b2 + b3) + b4)
                 for x, v1, b2, b3, b4 in zip(q, qd, v2, v3, v4)]
            qd = [x + h6 * (k1 + 2.0 * (k2 + k3) + k4)
                  for x, k1, k2, k3, k4 in zip(qd, a1, a2, a3, a4)]
        self.q, self.qd = array(q), array(qd)
        self.q_meas, self.qd_meas = self.encoder.measure(self.q, self.qd)
        self.step_count += 1
        self.applied_torque_nm = tau

    def lumped_disturbance_nm(self) -> FloatArray:
        """Ground-truth lumped uncertainty psi of eq 3 (N m) at the current state.

        ``psi = tau - (M_c qdd + C_c qd + G_c)`` with the true acceleration qdd under the torque
        last applied. The observer's y3 of eq 7 is ``-M_c^-1 psi`` (rad/s^2).
        """
        tau = self.applied_torque_nm
        qdd = self.acceleration(self.q, self.qd, self.time_s, tau)
        return tau - self.nominal_model.inverse_dynamics(self.q, self.qd, qdd)
