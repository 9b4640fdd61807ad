"""One control step with its bookkeeping, shared by the node and the offline loop (no ROS).

:class:`ControllerCore` holds the newest state (integer-ns stamp t_k, q_k rad, qd_k rad/s) and
the newest estimates (stamp, psi_hat N m), and :meth:`ControllerCore.step` takes the step of
docs/interfaces.md (step 3) once the pairing allows it:

* ``exact`` (lockstep): only when it holds the state k and the estimate k with the same stamp;
  with the lockstep plant this is the offline loop's order, to the bit;
* ``newest`` (realtime): on every new state at once, with the newest estimate whose stamp is
  not newer than the state's (the previous sample's when the observer has not answered yet).
  Its age ``t_k - t_est`` is reported; an estimate older than ``max_estimate_age_s``, or none
  at all, is not used: the observer term is dropped for that step (``stale_estimate_steps``,
  WARN notice), i.e. the law runs as without observer until a fresh estimate arrives.

Stamps: each state stamp is acted on once. A state with the stamp already acted on is a
duplicate (counted, ignored); an older one within ``stamp_reset_s`` is ignored (counted);
farther back (a replayed bag, a restarted plant) the core re-initialises (time origin,
estimates; ``stamp_restarts``, WARN notice) and acts on it. A state more than
``max_stamp_jump_s`` ahead of the last one held is dropped (``forward_stamps``, WARN notice):
one bad stamp must not restart the reference; only :data:`STAMP_CONFIRM` consecutive states
on that new timeline (each ahead of the previous by at most ``max_stamp_jump_s``) re-initialise
the core on it (``stamp_restarts``). Estimates not newer than the last
state acted on are ignored in exact pairing (the observer re-sends estimate k for a duplicate
state k); in newest pairing an estimate counts if newer than the one held (estimate k
usually arrives after state k was acted on, and serves state k+1).

The reference is sampled at ``t = (t_k - t_0) / 1e9`` s, t_0 the first state acted on (0 in
lockstep; the start of control with wall stamps). A staged parameter set (:meth:`stage`) is
applied at the start of the next step (law swap, gains, limits, reference).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from fara_common.errors import DomainError
from fara_common.mathutil import FloatArray
from fara_common.model.robot import N_JOINTS, RobotModel
from fara_common.stamps import NEW as NEW_STAMP
from fara_common.stamps import RESTART, StampGate
from fara_common.trajectory import ReferenceSample
from fara_common.units import NS_PER_S
from fara_controller.config import ControllerSetup
from fara_controller.laws import ControlStep

EXACT, NEWEST = 'exact', 'newest'


class ControlOutput(NamedTuple):
    """What one step produced."""

    ns: int
    """Stamp t_k of the state acted on (ns)."""
    ref: ReferenceSample
    step: ControlStep
    estimate_age_ns: int | None
    """Age t_k - t_est of the estimate used (ns); None if the observer term was dropped."""


class ControllerCore:
    """Tracking controller with stamps, pairing, staleness and counters (module docstring)."""

    def __init__(self, setup: ControllerSetup, model: RobotModel, pairing: str,
                 observer_term: bool = False) -> None:
        if pairing not in (EXACT, NEWEST):
            raise DomainError(f'pairing must be exact or newest, got {pairing!r}')
        self.pairing = pairing
        self.model = model
        self.setup = setup
        self.observer_term = observer_term
        """The observer's estimate added whatever the law (ablation studies only)."""
        self.controller = setup.make_controller(model, observer_term)
        self.stamps = StampGate(setup.stamps, 'controller')
        self._configure(setup)
        self._pending: ControllerSetup | None = None
        self._zero = np.zeros(N_JOINTS)
        self.steps = 0
        self.duplicates = 0
        self.stale_estimate_steps = 0
        self.dropped: dict[str, int] = {}
        """Messages dropped before reaching the core, per reason (see :meth:`drop`)."""
        self.last_age_ns: int | None = None
        """Age of the estimate used in the last step (ns; None: observer term dropped)."""
        self.max_age_ns = 0
        """Largest estimate age used since :meth:`take_max_age` (ns)."""
        self.notice: tuple[str, str] | None = None
        """``(level, text)`` of the last noteworthy event; the node logs and clears it."""
        self._reinit()

    def _configure(self, setup: ControllerSetup) -> None:
        self.max_estimate_age_ns = int(round(setup.config.max_estimate_age_s * NS_PER_S))
        """Newest pairing: an estimate older than this (ns) is not used."""
        self.stamps.configure(setup.stamps)

    def _reinit(self) -> None:
        self.done_ns: int | None = None
        """Stamp of the last state acted on."""
        self.origin_ns: int | None = None
        self._state_ns: int | None = None
        self._q: FloatArray = self._zero
        self._qd: FloatArray = self._zero
        self._est_ns: int | None = None
        self._psi: FloatArray = self._zero
        self._prev_ns: int | None = None
        self._prev_psi: FloatArray = self._zero
        self.stamps.reset()

    def stage(self, setup: ControllerSetup) -> None:
        """Apply ``setup`` at the start of the next step."""
        self._pending = setup

    @property
    def staged(self) -> bool:
        """True while a parameter set waits for the next step."""
        return self._pending is not None

    def drop(self, reason: str) -> None:
        """Count a message dropped for ``reason`` (by the node's input validation)."""
        self.dropped[reason] = self.dropped.get(reason, 0) + 1

    def take_max_age(self) -> int:
        """The largest estimate age (ns) since the last call, and restart the window."""
        age, self.max_age_ns = self.max_age_ns, 0
        return age

    def on_state(self, ns: int, q: FloatArray, qd: FloatArray) -> bool:
        """Hold state ``ns``; False if it is a duplicate, older or dropped (counted)."""
        held = self._state_ns
        if held is not None and ns == held:
            if ns == self.done_ns:
                self.duplicates += 1
                return False
            return True  # the held state again, not acted on yet: keep the first copy
        gate = self.stamps
        kind = gate.classify(ns, held)
        if gate.notice is not None:
            self.notice, gate.notice = gate.notice, None
        if kind == RESTART:
            self._reinit()
        elif kind != NEW_STAMP:
            return False  # older within stamp_reset_s, or a forward jump not confirmed yet
        self._state_ns, self._q, self._qd = ns, q, qd
        return True

    @property
    def older(self) -> int:
        """States ignored for a stamp a little older than the one held."""
        return self.stamps.older

    @property
    def stamp_restarts(self) -> int:
        """Re-initialisations on a stamp far back or a confirmed new timeline."""
        return self.stamps.stamp_restarts

    @property
    def forward_stamps(self) -> int:
        """States and estimates dropped for a stamp more than ``max_stamp_jump_s`` ahead."""
        return self.stamps.forward_stamps

    def on_estimate(self, ns: int, psi_hat_nm: FloatArray) -> bool:
        """Hold estimate ``ns`` (N m); False if not newer than the one held (or, exact pairing,
        than the last state acted on), or stamped more than ``max_stamp_jump_s`` ahead of the
        newest state (counted in ``forward_stamps``)."""
        done = self.done_ns
        if self.pairing == EXACT and done is not None and ns <= done:
            return False
        held = self._state_ns
        if held is not None and ns - held > self.stamps.jump_ns:
            # One estimate stamped far ahead would make every later, real one look older.
            self.stamps.forward_stamps += 1
            self.notice = ('warn', f'estimate stamped {(ns - held) / 1e9:.3f} s ahead of the '
                           'newest state (> max_stamp_jump_s): dropped')
            return False
        est = self._est_ns
        if est is not None and ns <= est:
            return False
        self._prev_ns, self._prev_psi = est, self._psi
        self._est_ns, self._psi = ns, psi_hat_nm
        return True

    def _newest_estimate(self, ns: int) -> tuple[FloatArray, int | None]:
        """Newest pairing: the estimate to use for state ``ns`` and its age (ns), or zeros and
        None."""
        est_ns, psi = self._est_ns, self._psi
        if est_ns is not None and est_ns > ns:
            est_ns, psi = self._prev_ns, self._prev_psi
        if est_ns is None or ns - est_ns > self.max_estimate_age_ns:
            self.stale_estimate_steps += 1
            age = 'none' if est_ns is None else f'{(ns - est_ns) / 1e6:.1f} ms old'
            self.notice = ('warn', f'estimate {age} (> max_estimate_age_s): observer term '
                           'dropped')
            return self._zero, None
        return psi, ns - est_ns

    def ready(self) -> bool:
        """True if :meth:`step` would act now (:meth:`step` writes this test out; a test
        keeps them in agreement)."""
        ns = self._state_ns
        if ns is None or ns == self.done_ns:
            return False
        return self.pairing == NEWEST or ns == self._est_ns

    def step(self) -> ControlOutput | None:
        """Act on the held state if the pairing allows it (see module docstring)."""
        ns = self._state_ns
        if ns is None or ns == self.done_ns:
            return None
        if self.pairing == EXACT:  # ready() written out: the step runs at 1 kHz
            if ns != self._est_ns:
                return None
            psi, age = self._psi, 0
        else:
            psi, age = self._newest_estimate(ns)
        pending, self._pending = self._pending, None
        if pending is not None:
            self._apply(pending)  # cleared first: a set that fails to apply is not retried
        if self.origin_ns is None:
            self.origin_ns = ns
        ref, step = self.controller.step(self._q, self._qd, (ns - self.origin_ns) / NS_PER_S,
                                         psi)
        self.done_ns = ns
        self.steps += 1
        self.last_age_ns = age
        if age is not None and age > self.max_age_ns:
            self.max_age_ns = age
        return ControlOutput(ns, ref, step, age)

    def apply_staged(self) -> None:
        """Apply a staged parameter set now (the offline loop, before its first step)."""
        pending, self._pending = self._pending, None
        if pending is not None:
            self._apply(pending)

    def settle(self, steps: int, last_ns: int, stale: int, last_age_ns: int | None) -> None:
        """The offline loop took ``steps`` states, the last stamped ``last_ns`` with an estimate
        ``last_age_ns`` old (None: the observer term dropped), ``stale`` of them without the
        observer term: count them and hold that stamp as acted on, as if the states had come
        one by one."""
        if steps <= 0:
            return
        self.steps += steps
        self.stale_estimate_steps += stale
        self.last_age_ns = last_age_ns
        if self.origin_ns is None:
            self.origin_ns = 0
        self.done_ns = self._state_ns = last_ns

    def _apply(self, setup: ControllerSetup) -> None:
        old = self.controller.law.name
        ctl, cfg = self.controller, setup.config
        ctl.law = setup.make_law()
        ctl.use_observer = cfg.use_observer
        ctl.set_torque_limits(cfg.torque_limits_nm)
        ctl.set_reference(cfg.reference())
        self.setup = setup
        self._configure(setup)
        self.notice = ('info', f'controller: {old} -> {ctl.law.name} (applied)')
