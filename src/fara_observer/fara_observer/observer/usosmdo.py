"""USOSMDO, the uniform second-order sliding-mode disturbance observer (eq 9).

Model (eq 7-8), per joint, with the nominal model: ``y1 = q``, ``y2 = qd`` and

    y2' = V(y1) tau + H(y1, y2) + y3,   V = M_c^-1,  H = -M_c^-1 (C_c qd + G_c),
    y3 = -M_c^-1 psi   (rad/s^2; psi is the lumped uncertainty torque of eq 3, N m).

Observer, as implemented (``e = y2 - y2_hat``, rad/s):

    y2_hat' = V(y1) tau + H(y1, y2) + y3_hat + xi1 Psi1(e)
    y3_hat' = + xi2 Psi2(e)
    Psi1(e) = sig(e)^(1/2) + gamma sig(e)^(3/2)
    Psi2(e) = 1/2 sign(e) + 2 gamma e + 3/2 gamma^2 sig(e)^2

Deviation from the printed paper: eq 9 prints ``y3_hat' = -xi2 Psi2(e)``. With that sign the
error dynamics are ``e' = -xi1 Psi1(e) + (y3 - y3_hat)``, ``(y3 - y3_hat)' = +xi2 Psi2(e) + y3'``,
which is Lemma 3's system with the wrong sign on Pi2: the estimate diverges (a test shows it
within a fraction of a second). With ``+xi2`` and ``x0 = e``, ``x1 = y3 - y3_hat`` the error
obeys exactly eq 6 of Lemma 3 (``x0' = -xi1 Psi(x0) + x1``, ``x1' = -xi2 Psi_x1(x0) + y3'``),
so it converges in fixed time when (xi1, xi2) lie in Lemma 3's set for ``|y3'| <= d_max``.

Discretisation: explicit Euler over the sample interval ``dt`` (forward from sample k-1 to k)
using the torque actually applied over that interval, which the plant reports as
``JointState.effort`` at sample k. The ``sign(e)`` term makes ``y3_hat`` chatter by about
``xi2 dt / 2`` (rad/s^2) per step; average over a few ms to read its slow error.

A sample is taken by :func:`take_sample`, compiled (:mod:`fara_common.compiled`), which also
decides what an interval does to the observer: longer than ``max_gap`` re-initialises it
(``y2_hat = qd_k``, ``y3_hat = y3_hat0``); longer than the nominal period is integrated in
``n = ceil(dt / period)`` equal sub-steps, sub-step j with q, qd interpolated linearly between
samples k-1 and k (the last one is sample k itself) and the same torque (the plant held one
torque over the interval), unless more than ``max_substeps`` would be needed (re-initialised);
an estimate ``psi_hat = -M_c(q_k) y3_hat`` that is non-finite or beyond the bound on a joint, or a
non-finite ``y2_hat``, re-initialises it on sample k (so no such value is ever published).
The whole observer state is one record (:func:`observer_dtype`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
import math

import numpy as np

from fara_common.compiled import entry_point, kernel, vector
from fara_common.kernel_math import sig, sign
from fara_common.limits import OBSERVER_GAIN_MAX
from fara_common.mathutil import FloatArray, as_vector
from fara_common.model.dynamics import crba, dynamics_dtype, forward_dynamics
from fara_common.model.robot import N_JOINTS, RobotModel
from fara_common.parameters import check_fields, param
from fara_common.units import NS_PER_S


@dataclass(frozen=True)
class ObserverGains:
    """Observer gains of eq 9 (Table 2 defaults)."""

    xi1: float = param(
        3.0, 'USOSMDO gain xi1 of eq 9', unit='(rad/s)^(1/2)/s', gt=0.0, high=OBSERVER_GAIN_MAX
    )
    xi2: float = param(
        40.0, 'USOSMDO gain xi2 of eq 9', unit='rad/s^3', gt=0.0, high=OBSERVER_GAIN_MAX
    )
    gamma: float = param(
        2.0 * math.sqrt(20.0), 'USOSMDO weight gamma of eq 9 (Table 2: 2 sqrt(20))',
        unit='(rad/s)^-1', gt=0.0, high=OBSERVER_GAIN_MAX,
    )

    def __post_init__(self) -> None:
        check_fields(self)


NEW, GAP_RESET, SUBSTEP_RESET, FIRST = 0, 1, 2, 3
"""What :func:`take_sample` did with the interval (its result, plus :data:`BOUND_RESET`): an
Euler update, a re-initialisation for a gap or for too many sub-steps, the first sample."""
BOUND_RESET = 4
"""Added to the result: the estimate broke the bound and the observer re-initialised."""


def observer_dtype(n: int) -> np.dtype:
    """The observer's state, gains and input handling, one record."""
    f8, i8 = np.float64, np.int64
    return np.dtype([
        ('xi1', f8), ('xi2', f8), ('gamma', f8),  # gains of eq 9
        ('sign', f8),                             # +1; -1 only to show the printed eq 9
        ('y2_hat', f8, (n,)), ('y3_hat', f8, (n,)), ('y3_hat0', f8, (n,)),  # rad/s, rad/s^2
        ('q', f8, (n,)), ('qd', f8, (n,)), ('e', f8, (n,)),  # last sample, e = qd - y2_hat
        ('psi_hat', f8, (n,)),                    # -M_c(q) y3_hat (N m)
        ('rejected_nm', f8, (n,)),                # the last estimate that broke the bound
        ('period_ns', i8), ('max_gap_ns', i8), ('max_substeps', i8), ('bound_nm', f8),
        ('substeps', i8),                         # sub-steps taken beyond one per sample
        # scratch
        ('acc', f8, (n,)), ('q0', f8, (n,)), ('qd0', f8, (n,)), ('qi', f8, (n,)),
        ('qdi', f8, (n,)), ('M', f8, (n, n)),
    ], align=True)


@kernel
def psi1(e: float, gamma: float) -> float:
    """Psi1(e) = sig(e)^(1/2) + gamma sig(e)^(3/2) (eq 9)."""
    return sig(e, 0.5) + gamma * sig(e, 1.5)


@kernel
def psi2(e: float, gamma: float) -> float:
    """Psi2(e) = 1/2 sign(e) + 2 gamma e + 3/2 gamma^2 sig(e)^2 (eq 9)."""
    return 0.5 * sign(e) + 2.0 * gamma * e + 1.5 * gamma * gamma * sig(e, 2.0)


@kernel
def _start(ob, q, qd) -> None:
    """Re-initialise on sample (q, qd): ``y2_hat = qd``, ``y3_hat = y3_hat0``, ``e = 0``."""
    for j in range(q.shape[0]):
        ob.y2_hat[j] = qd[j]
        ob.y3_hat[j] = ob.y3_hat0[j]
        ob.q[j], ob.qd[j] = q[j], qd[j]
        ob.e[j] = 0.0


@kernel
def euler_step(dyn, ob, q, qd, tau, h: float) -> None:
    """One explicit Euler step of eq 9 from the last sample to (q, qd) over ``h`` s, under the
    torque ``tau`` (N m) held over it:

        y2_hat += h (V(y1) tau + H(y1, y2) + y3_hat + xi1 Psi1(e))    (at the last sample)
        y3_hat += h xi2 Psi2(e)

    then the sample (q, qd) is kept and ``e = qd - y2_hat``."""
    forward_dynamics(dyn, ob.q, ob.qd, tau, ob.acc)  # V(y1) tau + H(y1, y2), rad/s^2
    k2 = h * ob.sign * ob.xi2
    for j in range(q.shape[0]):
        e = ob.e[j]
        y3 = ob.y3_hat[j]
        ob.y2_hat[j] += h * (ob.acc[j] + y3 + ob.xi1 * psi1(e, ob.gamma))
        ob.y3_hat[j] = y3 + k2 * psi2(e, ob.gamma)
    for j in range(q.shape[0]):
        ob.q[j], ob.qd[j] = q[j], qd[j]
        ob.e[j] = qd[j] - ob.y2_hat[j]


@kernel
def estimate(dyn, ob) -> None:
    """``psi_hat = -M_c(q) y3_hat`` (N m) at the last sample, into ``ob.psi_hat``."""
    crba(dyn, ob.q, ob.M)
    n = ob.q.shape[0]
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += ob.M[i, j] * ob.y3_hat[j]
        ob.psi_hat[i] = -acc


@kernel
def _sane(ob) -> bool:
    """|psi_hat| <= bound on every joint (False for NaN) and y2_hat finite."""
    for j in range(ob.q.shape[0]):
        if not abs(ob.psi_hat[j]) <= ob.bound_nm or not math.isfinite(ob.y2_hat[j]):
            return False
    return True


@kernel
def take_sample(dyn, observer, dt_ns: int, q, qd, tau) -> int:
    """Take sample k, ``dt_ns`` after the last one (< 0: none to integrate from), with the
    torque ``tau`` (N m) applied over the interval; returns what it did (:data:`NEW`,
    :data:`GAP_RESET`, :data:`SUBSTEP_RESET`, :data:`FIRST`, plus :data:`BOUND_RESET`) and
    leaves ``psi_hat`` (N m) in the record. See the module docstring."""
    ob = observer[0]
    if dt_ns < 0:
        what = FIRST
    elif dt_ns > ob.max_gap_ns:
        what = GAP_RESET
    elif (dt_ns + ob.period_ns - 1) // ob.period_ns > ob.max_substeps:
        what = SUBSTEP_RESET
    else:
        what = NEW
    if what != NEW:
        _start(ob, q, qd)
    else:
        n = (dt_ns + ob.period_ns - 1) // ob.period_ns
        if n <= 1:
            euler_step(dyn, ob, q, qd, tau, dt_ns / NS_PER_S)
        else:
            ob.substeps += n - 1
            h = dt_ns / n / NS_PER_S
            m = q.shape[0]
            for j in range(m):  # sample k-1, which each sub-step replaces
                ob.q0[j], ob.qd0[j] = ob.q[j], ob.qd[j]
            for i in range(1, n):
                f = i / n
                for j in range(m):
                    ob.qi[j] = ob.q0[j] + f * (q[j] - ob.q0[j])
                    ob.qdi[j] = ob.qd0[j] + f * (qd[j] - ob.qd0[j])
                euler_step(dyn, ob, ob.qi, ob.qdi, tau, h)
            euler_step(dyn, ob, q, qd, tau, h)
    estimate(dyn, ob)
    if not _sane(ob):
        for j in range(q.shape[0]):
            ob.rejected_nm[j] = ob.psi_hat[j]
        _start(ob, q, qd)
        estimate(dyn, ob)
        what += BOUND_RESET
    return what


@cache
def _take_sample():  # noqa: ANN202 (numba's entry point)
    """:func:`take_sample` for this arm's records and vectors."""
    z = np.zeros(N_JOINTS)
    return entry_point(take_sample, np.zeros(1, dynamics_dtype(N_JOINTS)),
                       np.zeros(1, observer_dtype(N_JOINTS)), 0, z, z, z)


class Usosmdo:
    """The USOSMDO of eq 9 on a nominal model, its state in one record (:attr:`record`).

    Args:
        model: the nominal model (V = M_c^-1, H of eq 7).
        gains: observer gains.
        y3_hat0: initial disturbance estimate (rad/s^2); zero by default.
        sign: +1 (the correct, Lemma 3 form) or -1 (the paper's printed form, kept only so a
            test can show that it diverges).

    How an interval is taken (period, gap, sub-steps, bound) is set by :meth:`configure`; the
    defaults take every interval in one Euler step and re-initialise on nothing.
    """

    def __init__(self, model: RobotModel, gains: ObserverGains | None = None,
                 y3_hat0: FloatArray | float = 0.0, sign: float = 1.0) -> None:
        self.model = model
        _take_sample()  # compiled (or loaded) now, not at the first sample
        self.record = np.zeros(1, observer_dtype(N_JOINTS))
        self._rec = self.record[0]
        self._views = {name: self._rec[name] for name in (  # views into the record, made once
            'y2_hat', 'y3_hat', 'q', 'qd', 'psi_hat', 'rejected_nm')}
        self._rec['sign'] = float(sign)
        self._rec['y3_hat0'] = as_vector(y3_hat0, N_JOINTS, 'y3_hat0')
        self.configure(period_ns=2**62, max_gap_ns=2**62, max_substeps=1, bound_nm=math.inf)
        self.set_gains(gains or ObserverGains())
        self.initialised = False
        self.reset()

    def configure(self, period_ns: int, max_gap_ns: int, max_substeps: int,
                  bound_nm: float) -> None:
        """Sub-steps no longer than ``period_ns``, at most ``max_substeps`` of them, an interval
        beyond ``max_gap_ns`` and an estimate beyond ``bound_nm`` (N m) re-initialise."""
        r = self._rec
        r['period_ns'], r['max_gap_ns'] = int(period_ns), int(max_gap_ns)
        r['max_substeps'], r['bound_nm'] = int(max_substeps), float(bound_nm)

    def set_gains(self, gains: ObserverGains) -> None:
        """Use ``gains`` from the next sample on, keeping the estimate (live reconfiguration)."""
        self.gains = gains
        r = self._rec
        r['xi1'], r['xi2'], r['gamma'] = gains.xi1, gains.xi2, gains.gamma

    def reset(self) -> None:
        """Forget every sample; the next one initialises the estimate."""
        self.initialised = False
        r = self._rec
        r['y2_hat'] = 0.0
        r['y3_hat'] = r['y3_hat0']
        r['psi_hat'] = 0.0

    def take(self, dt_ns: int | None, q: FloatArray, qd: FloatArray, tau: FloatArray) -> int:
        """:func:`take_sample` (``dt_ns`` None: the first sample after :meth:`reset`)."""
        if not self.initialised:
            dt_ns = None
        self.initialised = True
        n = N_JOINTS
        return int(_take_sample()(self.model.dynamics, self.record,
                                  -1 if dt_ns is None else int(dt_ns), vector(q, n),
                                  vector(qd, n), vector(tau, n)))

    def update(self, q: FloatArray, qd: FloatArray, tau_prev: FloatArray, dt: float
               ) -> FloatArray:
        """Take sample k ``dt`` s after the last one (ignored on the first call) with the torque
        ``tau_prev`` (N m) applied in between; returns ``y3_hat`` at sample k (rad/s^2)."""
        self.take(int(round(dt * NS_PER_S)), q, qd, tau_prev)
        return self.y3_hat

    @property
    def y2_hat(self) -> FloatArray:
        """Velocity estimate (rad/s) at the last sample (a copy)."""
        return self._views['y2_hat'].copy()

    @property
    def y3_hat(self) -> FloatArray:
        """Disturbance estimate y3_hat (rad/s^2) at the last sample (a copy)."""
        return self._views['y3_hat'].copy()

    @property
    def sample(self) -> tuple[FloatArray, FloatArray]:
        """``(q, qd)`` of the last sample taken (rad, rad/s; copies)."""
        return self._views['q'].copy(), self._views['qd'].copy()

    @property
    def rejected_nm(self) -> FloatArray:
        """The last estimate (N m) that broke the bound and re-initialised the observer."""
        return self._views['rejected_nm'].copy()

    def disturbance_torque_nm(self) -> FloatArray:
        """Estimated lumped uncertainty torque ``psi_hat = -M_c(q) y3_hat`` (N m) at the last
        sample (a copy)."""
        return self._views['psi_hat'].copy()
