"""One observer step with its bookkeeping, shared by the node and the offline loop (no ROS).

:meth:`ObserverCore.update` takes state sample k (integer-ns stamp ``t_k``, q_k rad, qd_k
rad/s, the effort tau_(k-1) applied over [t_(k-1), t_k] in N m) and decides, in this order:

1.-3. the stamp against the last one, as :class:`fara_common.stamps.StampGate` judges it: a
   duplicate (the lockstep plant re-publishing for a late joiner) gives :data:`REPEAT`, the
   last estimate is to be re-sent unchanged (counted); an older stamp within
   ``stamp_reset_s`` and a forward jump beyond ``max_stamp_jump_s`` are :data:`IGNORED`
   (counted); a stamp far back (a replayed bag, a restarted plant) or a confirmed new timeline
   re-initialises the observer on it (WARN notice, ``stamp_restarts``);
4. ``t_k - t_last > max_gap_s``, or more than ``max_substeps`` sub-steps of ``period_s``
   needed: the observer re-initialises on it (WARN, ``gap_resets``, ``substep_resets``);
5. otherwise Euler over ``dt = t_k - t_last`` (exactly ``(t_k - t_last) / 1e9`` s, so a
   lockstep run equals the offline loop to the bit), split into ``n = ceil(dt / period_s)``
   equal sub-steps when longer than the nominal period; sub-step j uses q, qd interpolated
   linearly between samples k-1 and k (the last one is sample k itself) and the same effort
   (the plant held one torque over the interval);
6. effort missing, or NaN/Inf on a joint (a robot without effort sensing): the last torque
   commanded on ``effort_controller/commands`` (:meth:`on_command`) is used for that joint;
7. the estimate psi_hat = -M_c(q_k) y3_hat must be finite with ``|psi_hat| <=
   max_estimate_nm`` on every joint and y2_hat finite; otherwise the observer re-initialises
   on sample k (psi_hat = 0, ERROR notice, ``resets``): no non-finite or absurd value is ever
   published.

Re-initialising means y2_hat = qd_k, y3_hat = y3_hat0 (zero): the estimate then converges
again in the observer's fixed time (Lemma 3).
"""

from __future__ import annotations

from math import isfinite

import numpy as np

from fara_common.mathutil import FloatArray
from fara_common.model.robot import N_JOINTS, RobotModel
from fara_common.stamps import DUPLICATE, RESTART, StampConfig, StampGate
from fara_common.stamps import NEW as NEW_STAMP
from fara_common.units import NS_PER_S
from fara_observer.config import ObserverCoreConfig
from fara_observer.observer import ObserverGains, Usosmdo
from fara_observer.observer.usosmdo import BOUND_RESET, GAP_RESET, SUBSTEP_RESET

NEW, REPEAT, IGNORED = 'new', 'repeat', 'ignored'
"""What :meth:`ObserverCore.update` did: a new estimate, re-send the last one, nothing."""



class ObserverCore:
    """The USOSMDO with stamps, deduplication, gap handling and resets (module docstring)."""

    def __init__(
        self, model: RobotModel, gains: ObserverGains, config: ObserverCoreConfig | None = None,
        stamps: StampConfig | None = None,
    ) -> None:
        self.observer = Usosmdo(model, gains)
        self.stamps = StampGate(stamps or StampConfig(), 'observer')
        self.configure(config or ObserverCoreConfig())
        self.last_ns: int | None = None
        self.psi_hat_nm: FloatArray = np.zeros(N_JOINTS)
        """Last estimate psi_hat (N m)."""
        self.q_rad: FloatArray = np.zeros(N_JOINTS)
        """q of the last estimate's sample (rad)."""
        self.last_command_nm: FloatArray = np.zeros(N_JOINTS)
        """Last torque seen on the command topic (N m), the fallback for a missing effort."""
        self.estimates = 0
        self.duplicates = 0
        self.gap_resets = 0
        self.substep_resets = 0
        """Intervals that would need more than ``max_substeps`` sub-steps (re-initialised)."""
        self.resets = 0
        self.effort_from_command = 0
        self.effort_streak = 0
        """States in a row whose effort was complete (finite on every joint); 0 after one
        that needed the command fallback."""
        self.dropped: dict[str, int] = {}
        """Messages dropped before reaching the core, per reason (see :meth:`drop`)."""
        self.notice: tuple[str, str] | None = None
        """``(level, text)`` of the last noteworthy event ('warn' or 'error'); the node logs
        and clears it."""

    def configure(self, config: ObserverCoreConfig, stamps: StampConfig | None = None) -> None:
        """Use ``config`` (and ``stamps``, if given) from the next sample on."""
        self.config = config
        if stamps is not None:
            self.stamps.configure(stamps)
        self.observer.configure(int(round(config.period_s * NS_PER_S)),
                                int(round(config.max_gap_s * NS_PER_S)), config.max_substeps,
                                config.max_estimate_nm)

    @property
    def older(self) -> int:
        """Samples ignored for a stamp a little older than the last one."""
        return self.stamps.older

    @property
    def stamp_restarts(self) -> int:
        """Re-initialisations on a stamp far back or a confirmed new timeline."""
        return self.stamps.stamp_restarts

    @property
    def forward_stamps(self) -> int:
        """Samples dropped for a stamp more than ``max_stamp_jump_s`` ahead."""
        return self.stamps.forward_stamps

    def set_gains(self, gains: ObserverGains) -> None:
        """New gains from the next sample on, keeping the estimate."""
        self.observer.set_gains(gains)

    def restart(self) -> None:
        """Forget the last sample: the next one re-initialises the observer."""
        self.last_ns = None

    def drop(self, reason: str) -> None:
        """Count a message dropped for ``reason`` (by the node's input validation)."""
        self.dropped[reason] = self.dropped.get(reason, 0) + 1

    def on_command(self, tau_nm: FloatArray) -> None:
        """Remember the last commanded torque (N m, model order, finite)."""
        self.last_command_nm = tau_nm

    def update(
        self, ns: int, q: FloatArray, qd: FloatArray, effort: FloatArray | None
    ) -> str:
        """Take sample ``ns``; returns :data:`NEW`, :data:`REPEAT` or :data:`IGNORED`."""
        gate = self.stamps
        kind = gate.classify(ns, self.last_ns)
        if gate.notice is not None:
            self.notice, gate.notice = gate.notice, None
        if kind == DUPLICATE:
            self.duplicates += 1
            return REPEAT
        if kind not in (NEW_STAMP, RESTART):
            return IGNORED  # older, or a forward jump not confirmed yet
        last = self.last_ns if kind == NEW_STAMP else None
        tau = self._effort(effort)
        what = self.observer.take(None if last is None else ns - last, q, qd, tau)
        kind_of = what & ~BOUND_RESET
        if kind_of == GAP_RESET:
            self.gap_resets += 1
            self.notice = ('warn', f'{(ns - last) / 1e9:.3f} s since the last state '
                           f'(> max_gap_s): observer re-initialised')
        elif kind_of == SUBSTEP_RESET:
            self.substep_resets += 1
            self.notice = ('warn', f'{(ns - last) / 1e9:.3f} s since the last state needs '
                           'more than max_substeps sub-steps: observer re-initialised')
        if what & BOUND_RESET:
            self.resets += 1
            self.notice = ('error', f'estimate {self.observer.rejected_nm.tolist()} N m '
                           'non-finite or beyond max_estimate_nm: observer re-initialised')
        self.last_ns = ns
        self.psi_hat_nm = self.observer.disturbance_torque_nm()
        self.q_rad = q
        self.estimates += 1
        return NEW

    @property
    def y2_hat(self) -> FloatArray:
        """The observer's velocity estimate y2_hat (rad/s) of the last sample."""
        return self.observer.y2_hat

    @property
    def substeps(self) -> int:
        """Sub-steps taken beyond one per sample (intervals longer than ``period_s``)."""
        return int(self.observer.record[0]['substeps'])

    def _effort(self, effort: FloatArray | None) -> FloatArray:
        if effort is not None and all(map(isfinite, effort.tolist())):
            self.effort_streak += 1
            return effort
        self.effort_from_command += 1
        self.effort_streak = 0
        if effort is None:
            return self.last_command_nm
        return np.where(np.isfinite(effort), effort, self.last_command_nm)
