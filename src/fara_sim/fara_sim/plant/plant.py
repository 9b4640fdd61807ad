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

from collections.abc import Callable, Sequence
from math import sin

import numpy as np
from numpy import array

from fara_common.errors import DomainError
from fara_common.mathutil import FloatArray, as_vector, clip_floats, require_positive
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
        self.torque_limits_nm = limits
        self.encoder = Encoder(encoder_bits, self.dt_s)
        self._accel_of: tuple[object, object, object] | None = None
        self._accel: Accel | None = None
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

    @property
    def torque_limits_nm(self) -> FloatArray:
        """Per-joint actuator limits (N m), > 0."""
        return self._torque_limits_nm

    @torque_limits_nm.setter
    def torque_limits_nm(self, limits_nm: Sequence[float]) -> None:
        lim = as_vector(limits_nm, N_JOINTS, 'torque_limits_nm')
        if np.any(lim <= 0):
            raise DomainError('torque limits must be > 0')
        self._torque_limits_nm, self._limits = lim, lim.tolist()

    def saturate(self, tau_nm: FloatArray) -> FloatArray:
        """Clip a torque command (3 values, or one for every joint) to the actuator limits
        (N m); anything else raises ValueError."""
        tau = np.asarray(tau_nm, dtype=float)
        if tau.shape != (N_JOINTS,):
            tau = np.broadcast_to(tau, (N_JOINTS,))
        return array(clip_floats(tau.tolist(), self._limits))

    def acceleration(
        self, q: FloatArray, qd: FloatArray, t_s: float, tau: FloatArray
    ) -> FloatArray:
        """True joint acceleration (rad/s^2) of eq 2 under applied torque ``tau`` (N m)."""
        ext = tau - self.friction.torque(qd) - self.disturbance.torque(t_s)
        return self.true_model.forward_dynamics(q, qd, ext)

    def _accel_function(self) -> Accel:
        """:meth:`acceleration` on floats for :func:`_rk4`, built once per friction,
        disturbance and true model (the objects: replacing one rebuilds it): ``tau - F_f(v) -
        delta(t)`` (Section 4.1) joint by joint, the same operations in the same order as the
        NumPy expressions, so the same bits (a test compares them); only ABA sees arrays."""
        friction, disturbance, model = src = (self.friction, self.disturbance, self.true_model)
        cached = self._accel_of
        if cached is not None and self._accel is not None and all(
                a is b for a, b in zip(cached, src)):
            return self._accel
        fc0, fc1, fc2 = as_vector(friction.coulomb_nm, N_JOINTS, 'coulomb_nm').tolist()
        fv0, fv1, fv2 = as_vector(friction.viscous_nms, N_JOINTS, 'viscous_nms').tolist()
        a0, a1, a2 = as_vector(disturbance.amplitude_nm, N_JOINTS, 'amplitude_nm').tolist()
        w = float(disturbance.omega_rad_s)
        fd = model.forward_dynamics

        def accel(q: Vec3, v: Vec3, t_s: float, tau: Vec3) -> list[float]:
            v0, v1, v2 = v
            t0, t1, t2 = tau
            s = sin(w * t_s)
            return fd(array(q), array(v), array((
                t0 - (fc0 * ((v0 > 0.0) - (v0 < 0.0)) + fv0 * v0) - a0 * s,
                t1 - (fc1 * ((v1 > 0.0) - (v1 < 0.0)) + fv1 * v1) - a1 * s,
                t2 - (fc2 * ((v2 > 0.0) - (v2 < 0.0)) + fv2 * v2) - a2 * s,
            ))).tolist()

        self._accel_of, self._accel = src, accel
        return accel

    def step(self, tau_nm: FloatArray) -> None:
        """Hold ``tau_nm`` (clipped to the limits) for one period and integrate with RK4.

        Classical RK4 on ``x = (q, qd)``, ``x' = (qd, qdd(q, qd, t, tau))``, written out so that
        the position stages reuse the velocity stages (k_iq = v_i): see :func:`_rk4`.
        """
        tau = self.saturate(tau_nm)
        taus = tau.tolist()
        h = self.dt_s / self.substeps
        t = self.time_s
        q, qd = self.q.tolist(), self.qd.tolist()
        accel = self._accel_function()
        for i in range(self.substeps):
            q, qd = _rk4(accel, q, qd, t + i * h, h, taus)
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
        accel = self._accel_function()  # acceleration() on floats, the same bits (tested)
        qdd = array(accel(self.q.tolist(), self.qd.tolist(), self.time_s, tau.tolist()))
        return tau - self.nominal_model.inverse_dynamics(self.q, self.qd, qdd)


Vec3 = tuple[float, float, float]
Accel = Callable[[Vec3, Vec3, float, Vec3], Sequence[float]]


def _rk4(accel: Accel, q: Sequence[float], qd: Sequence[float], t: float, h: float,
         tau: Vec3) -> tuple[Vec3, Vec3]:
    """One classical RK4 step of length ``h`` from ``(q, qd)`` at time ``t`` under the held
    torque ``tau``, with ``accel(q, v, t, tau)`` the joint acceleration; the position stages
    reuse the velocity stages (k_iq = v_i). Written out for the three joints on floats: the
    plant's hot path (~5 us a step less than list comprehensions, the same operations in the
    same order)."""
    hh, h6 = 0.5 * h, h / 6.0
    x0, x1, x2 = q
    u0, u1, u2 = qd
    a10, a11, a12 = accel((x0, x1, x2), (u0, u1, u2), t, tau)
    v20, v21, v22 = u0 + hh * a10, u1 + hh * a11, u2 + hh * a12
    a20, a21, a22 = accel((x0 + hh * u0, x1 + hh * u1, x2 + hh * u2), (v20, v21, v22), t + hh,
                          tau)
    v30, v31, v32 = u0 + hh * a20, u1 + hh * a21, u2 + hh * a22
    a30, a31, a32 = accel((x0 + hh * v20, x1 + hh * v21, x2 + hh * v22), (v30, v31, v32),
                          t + hh, tau)
    v40, v41, v42 = u0 + h * a30, u1 + h * a31, u2 + h * a32
    a40, a41, a42 = accel((x0 + h * v30, x1 + h * v31, x2 + h * v32), (v40, v41, v42), t + h,
                          tau)
    return (
        (x0 + h6 * (u0 + 2.0 * (v20 + v30) + v40),
         x1 + h6 * (u1 + 2.0 * (v21 + v31) + v41),
         x2 + h6 * (u2 + 2.0 * (v22 + v32) + v42)),
        (u0 + h6 * (a10 + 2.0 * (a20 + a30) + a40),
         u1 + h6 * (a11 + 2.0 * (a21 + a31) + a41),
         u2 + h6 * (a12 + 2.0 * (a22 + a32) + a42)),
    )
