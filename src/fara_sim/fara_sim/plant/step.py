"""The true arm's step, compiled: eq 2 under zero-order-hold torque, RK4, friction, disturbance,
sensing.

    (M_c + M_Delta) qdd + (C_c + C_Delta) qd + (G_c + G_Delta) + F_f(qd) + delta(t) = tau  (eq 2)
    F_f,i(qd) = f_c,i sign(qd_i) + f_v,i qd_i                          (N m, Section 4.1)
    delta_i(t) = a_i sin(w t)                                          (N m, Section 4.1)

The true model (``M_c + M_Delta``, ...) is the nominal one with a per-link mass error
(:class:`fara_common.model.robot.RobotModel`). :func:`plant_step` clips the torque to the
actuator limits, holds it over the control period h, and integrates ``x = (q, qd)``,
``x' = (qd, qdd(q, qd, t, tau))`` with ``substeps`` classical RK4 steps (the position stages
reuse the velocity stages, ``k_iq = v_i``); the clipped torque is what the plant reports as
applied. A step that would leave a non-finite state is refused: nothing changes.

Sensing: ideal (q and qd measured exactly, the paper), or an absolute encoder of ``bits`` bits
per revolution (quantum ``2 pi / 2^bits`` rad) with velocity by backward difference, optionally
with position noise before the quantisation (the sensing study):

    q_m,k  = quantum * round((q_k + n_k) / quantum)       (half to even; no encoder: q_k + n_k)
    qd_m,k = (q_m,k - q_m,(k-1)) / h                      (qd_m,0 = qd_0)

The whole plant is one record (:func:`plant_dtype`); time is its step count times h, in integer
nanoseconds.
"""

from __future__ import annotations

from math import isfinite, sin

import numpy as np

from fara_common.compiled import kernel
from fara_common.kernel_math import sign
from fara_common.model.dynamics import forward_dynamics, rnea
from fara_common.units import NS_PER_S


def plant_dtype(n: int) -> np.dtype:
    """The plant's state, parameters and scratch, one record."""
    f8, i8 = np.float64, np.int64
    return np.dtype([
        ('q', f8, (n,)), ('qd', f8, (n,)),              # true state (rad, rad/s)
        ('q_meas', f8, (n,)), ('qd_meas', f8, (n,)),    # what the sensors report
        ('q_prev', f8, (n,)),                           # last measured position (differencing)
        ('applied', f8, (n,)),                          # torque held over the last period (N m)
        ('step_count', i8), ('dt_ns', i8), ('substeps', i8),
        ('coulomb', f8, (n,)), ('viscous', f8, (n,)),   # friction (N m, N m s/rad)
        ('amplitude', f8, (n,)), ('omega', f8),         # disturbance (N m, rad/s)
        ('limits', f8, (n,)),                           # actuator limits (N m)
        ('quantum', f8), ('differenced', np.bool_),     # encoder (rad); velocity differenced
        # scratch
        ('x', f8, (n,)), ('u', f8, (n,)), ('tau', f8, (n,)), ('ext', f8, (n,)),
        ('xs', f8, (n,)), ('a1', f8, (n,)), ('a2', f8, (n,)), ('a3', f8, (n,)), ('a4', f8, (n,)),
        ('v2', f8, (n,)), ('v3', f8, (n,)), ('v4', f8, (n,)),
    ], align=True)


@kernel
def friction(pl, qd, j: int) -> float:
    """``F_f,j(qd) = f_c,j sign(qd_j) + f_v,j qd_j`` (N m)."""
    return pl.coulomb[j] * sign(qd[j]) + pl.viscous[j] * qd[j]


@kernel
def disturbance(pl, t: float, j: int) -> float:
    """``delta_j(t) = a_j sin(w t)`` (N m)."""
    return pl.amplitude[j] * sin(pl.omega * t)


@kernel
def acceleration(true_dyn, pl, q, qd, t: float, tau, out) -> None:
    """The true joint acceleration (rad/s^2) of eq 2 under ``tau`` (N m) at time ``t`` (s):
    ``qdd = M^-1 (tau - F_f(qd) - delta(t) - C qd - G)`` on the true model, into ``out``."""
    for j in range(q.shape[0]):
        pl.ext[j] = tau[j] - friction(pl, qd, j) - disturbance(pl, t, j)
    forward_dynamics(true_dyn, q, qd, pl.ext, out)


@kernel
def _rk4(true_dyn, pl, t: float, h: float) -> None:
    """One classical RK4 step of length ``h`` from ``(pl.x, pl.u)`` at time ``t`` under the
    held torque ``pl.tau``, in place."""
    n = pl.x.shape[0]
    hh, h6 = 0.5 * h, h / 6.0
    x, u, xs = pl.x, pl.u, pl.xs
    acceleration(true_dyn, pl, x, u, t, pl.tau, pl.a1)
    for j in range(n):
        pl.v2[j] = u[j] + hh * pl.a1[j]
        xs[j] = x[j] + hh * u[j]
    acceleration(true_dyn, pl, xs, pl.v2, t + hh, pl.tau, pl.a2)
    for j in range(n):
        pl.v3[j] = u[j] + hh * pl.a2[j]
        xs[j] = x[j] + hh * pl.v2[j]
    acceleration(true_dyn, pl, xs, pl.v3, t + hh, pl.tau, pl.a3)
    for j in range(n):
        pl.v4[j] = u[j] + h * pl.a3[j]
        xs[j] = x[j] + h * pl.v3[j]
    acceleration(true_dyn, pl, xs, pl.v4, t + h, pl.tau, pl.a4)
    for j in range(n):
        x[j] = x[j] + h6 * (u[j] + 2.0 * (pl.v2[j] + pl.v3[j]) + pl.v4[j])
        u[j] = u[j] + h6 * (pl.a1[j] + 2.0 * (pl.a2[j] + pl.a3[j]) + pl.a4[j])


@kernel
def measure(pl, noise, first: bool) -> None:
    """The sensors' reading of the true state, with position noise ``noise`` (rad; zeros
    without); ``first``: the initial reading (velocity measured exactly)."""
    if not pl.differenced:
        for j in range(pl.q.shape[0]):
            pl.q_meas[j], pl.qd_meas[j] = pl.q[j], pl.qd[j]
        return
    h = pl.dt_ns / NS_PER_S
    for j in range(pl.q.shape[0]):
        x = pl.q[j] + noise[j]
        if pl.quantum > 0.0:
            x = pl.quantum * np.rint(x / pl.quantum)
        pl.qd_meas[j] = pl.qd[j] if first else (x - pl.q_prev[j]) / h
        pl.q_meas[j] = x
        pl.q_prev[j] = x


@kernel
def plant_step(true_dyn, plant, tau, noise) -> bool:
    """Hold ``tau`` (N m, clipped to the limits) over one period and integrate (module
    docstring); then the sensors read the new state with position noise ``noise`` (rad).
    Returns False, changing nothing, if the step would leave a non-finite state."""
    pl = plant[0]
    n = pl.q.shape[0]
    for j in range(n):
        x, m = tau[j], pl.limits[j]
        pl.tau[j] = m if x > m else -m if x < -m else x
        pl.x[j], pl.u[j] = pl.q[j], pl.qd[j]
    h = pl.dt_ns / NS_PER_S / pl.substeps
    t = pl.step_count * pl.dt_ns / NS_PER_S
    for i in range(pl.substeps):
        _rk4(true_dyn, pl, t + i * h, h)
    for j in range(n):
        if not (isfinite(pl.x[j]) and isfinite(pl.u[j])):
            return False
    for j in range(n):
        pl.q[j], pl.qd[j] = pl.x[j], pl.u[j]
        pl.applied[j] = pl.tau[j]
    pl.step_count += 1
    measure(pl, noise, False)
    return True


@kernel
def lumped_truth(true_dyn, nominal_dyn, plant, out) -> None:
    """The ground-truth lumped uncertainty psi of eq 3 (N m) at the current state:
    ``psi = tau - (M_c qdd + C_c qd + G_c)`` with the true acceleration qdd under the torque
    last applied, into ``out``. The observer's y3 of eq 7 is ``-M_c^-1 psi`` (rad/s^2)."""
    pl = plant[0]
    t = pl.step_count * pl.dt_ns / NS_PER_S
    acceleration(true_dyn, pl, pl.q, pl.qd, t, pl.applied, pl.a1)
    rnea(nominal_dyn, pl.q, pl.qd, pl.a1, True, out)
    for j in range(pl.q.shape[0]):
        out[j] = pl.applied[j] - out[j]


@kernel
def safe_torque(nominal_dyn, q, qd, damping, limits, out) -> None:
    """The realtime plant's torque when the controller is silent:
    ``clip(G_c(q) - D qd, -tau_max, tau_max)`` (N m) for the measured ``q`` (rad), ``qd``
    (rad/s) and joint damping ``D`` (N m s/rad), into ``out``: nominal gravity compensation holds
    the arm, the damping brakes it, so a timed-out arm comes to rest near where it was."""
    zero = nominal_dyn[0].zero
    rnea(nominal_dyn, q, zero, zero, True, out)  # G_c(q)
    for j in range(q.shape[0]):
        x = out[j] - damping[j] * qd[j]
        m = limits[j]
        out[j] = m if x > m else -m if x < -m else x
