"""What the plant node does between messages (no ROS import): command checks, hold, timeouts,
the lockstep protocol, the step itself.

:class:`PlantCore` owns the :class:`~fara_sim.plant.plant.Plant`, the lockstep protocol
(:attr:`PlantCore.lockstep`, :mod:`fara_sim.lockstep`) and the command topic's
publishers as matched (:attr:`PlantCore.sources`, :mod:`fara_sim.command_sources`), and
decides which torque is applied over the next period:

* a command is valid if it has exactly three finite values; an invalid one is counted and the
  last valid torque is kept (zero before the first valid command); :meth:`PlantCore.command`
  takes a command and says whether the lockstep plant steps with it;
* realtime: zero-order hold on the latest valid command; once no valid command arrived for
  longer than ``command_timeout_s`` (and before the first one) the safe torque
  ``clip(G_c(q) - D qd)`` of :mod:`fara_sim.plant.safety` is applied instead;
* a step that would leave a non-finite state (an overflow inside the model, e.g. from a
  parameter value at the edge of its range) is refused: the state is kept, the step counted in
  ``non_finite_states`` and the reason kept in ``last_refusal``. :meth:`PlantCore.step` never
  raises, so no callback of the node does, and the node never publishes NaN.

``/joint_states`` carries what the sensors report (``Plant.q_meas``, ``qd_meas``; the true
state under ideal sensing), ``/disturbance_truth`` the true state.

Not thread-safe by itself: the realtime node serialises access with a lock.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from fara_common.contract import LOCKSTEP, REALTIME
from fara_common.joints import command_vector
from fara_common.mathutil import FloatArray, all_finite
from fara_common.model.robot import N_JOINTS, RobotModel
from fara_sim.command_sources import CommandSources
from fara_sim.lockstep import Command, Lockstep
from fara_sim.plant.config import PlantConfig
from fara_sim.plant.node_config import PlantNodeConfig
from fara_sim.plant.plant import Plant
from fara_sim.plant.safety import safe_torque


class PlantCore:
    """The simulated arm plus the node's command bookkeeping (see module docstring)."""

    def __init__(self, config: PlantConfig, node_config: PlantNodeConfig,
                 nominal: RobotModel | None = None, namespace: str = '/') -> None:
        self.nominal = nominal or RobotModel()
        self.config = config
        self.node_config = node_config
        self.plant: Plant = config.build(self.nominal)
        self.held_nm: FloatArray = np.zeros(N_JOINTS)
        """Last valid command (N m); zero before the first one."""
        self.last_valid_ns: int | None = None
        """Monotonic time (ns) of the last valid command; None before the first one."""
        self.last_valid_step: int | None = None
        """The plant's step count when the last valid command came (realtime timeouts count
        the plant's own steps: a plant that stood still does not blame the controller)."""
        self.rejected_commands = 0
        self.realtime_timeouts = 0
        """Realtime: times the safe torque was entered for want of a valid command."""
        self.non_finite_states = 0
        self.last_refusal: str | None = None
        """Why the last refused step was refused (None before the first)."""
        self.timed_out = node_config.mode == REALTIME
        """Realtime: the safe torque is applied (from the start until the first command)."""
        self.sources = CommandSources(node_config.command_sources, namespace)
        self.lockstep = Lockstep(self.sources)
        self.pending_nm: FloatArray | None = None
        """Lockstep: a valid command that came while the graph was catching up (see
        :meth:`settle`); None when there is none."""
        self._foreign_before = 0
        """``sources.foreign`` when the last command was taken uncontested."""
        self._clock_window: tuple[int, int] | None = None
        """(period ns, window index ``stamp // period``) of the last /clock sent."""

    def clock_due(self, stamp_ns: int) -> bool:
        """Lockstep: True if the state stamped ``stamp_ns`` is the first of its window of
        ``clock_period_s`` (``stamp_ns // period`` differs from that of the last /clock), so
        /clock goes out with it; the state re-published after a timeout never is. After
        ``clock_period_s`` changed, the next state opens a window."""
        period = round(self.node_config.clock_period_s * 1e9)
        window = (period, stamp_ns // period)
        if window == self._clock_window:
            return False
        self._clock_window = window
        return True

    @property
    def is_lockstep(self) -> bool:
        return self.node_config.mode == LOCKSTEP

    @property
    def timeouts(self) -> int:
        """Command timeouts: lockstep states re-published, realtime safe-torque entries."""
        return self.lockstep.timeouts + self.realtime_timeouts

    # --- commands ---------------------------------------------------------------------
    def accept(self, data: Sequence[float], now_ns: int) -> bool:
        """Take a command; True if valid (then it is held), False if rejected (counted)."""
        tau = command_vector(data, N_JOINTS)
        if isinstance(tau, str):
            self.rejected_commands += 1
            return False
        self.held_nm = tau
        self.last_valid_ns = now_ns
        self.last_valid_step = self.plant.step_count
        return True

    def command(self, data: Sequence[float] | None, now_ns: int) -> Command:
        """Take a command (None: bytes of no Float64MultiArray, rejected like a bad command)
        at monotonic ``now_ns``; what the lockstep plant does with it (realtime: ``hold``, the
        loop applies the held torque at its next tick). A command while the command topic is
        contested is held in realtime (the plant drives on, as a robot would: the run fails on
        the foreign publisher), dropped in lockstep."""
        if self.is_lockstep and self.sources.contested:
            tau = command_vector([] if data is None else data, N_JOINTS)
            action = self.lockstep.on_command(not isinstance(tau, str), self.node_config,
                                              self.plant.time_ns)
            if action == 'pending':
                self.pending_nm = np.asarray(tau)
            elif action == 'rejected':
                self.rejected_commands += 1
            return action
        valid = self.accept([] if data is None else data, now_ns)
        if not self.is_lockstep:
            return 'hold' if valid else 'rejected'
        self._foreign_before = self.sources.foreign
        return self.lockstep.on_command(valid, self.node_config, self.plant.time_ns)

    def settle(self, now_ns: int) -> Command | None:
        """Decide a pending command once the graph has caught up (call after the sources were
        updated); None while it still waits or when there is none. It is taken (``step`` or
        ``hold``) only if every publisher matched on the command topic is now a followed
        controller and none that was not came and went meanwhile (``sources.foreign`` as
        before the command): then it can only have come from one. Otherwise it is dropped and
        counted as contested."""
        if self.pending_nm is None or (self.sources.contested and self.sources.catching_up):
            return None
        tau, self.pending_nm = self.pending_nm, None
        if self.sources.contested or self.sources.foreign != self._foreign_before:
            self.lockstep.contested_commands += 1
            return 'contested'
        self.accept(tau, now_ns)
        return self.lockstep.on_command(True, self.node_config, self.plant.time_ns)

    def safe_torque_nm(self) -> FloatArray:
        """Safe torque at the current measured state (N m)."""
        p = self.plant
        return safe_torque(
            self.nominal, p.q_meas, p.qd_meas, self.node_config.safe_damping_nms,
            p.torque_limits_nm,
        )

    def realtime_torque(self) -> tuple[FloatArray, bool | None]:
        """Torque to hold over the next period in realtime mode.

        No valid command (yet), or none for more than ``command_timeout_s`` of the plant's own
        time (its steps of ``dt_s``: while the plant itself stands still, the controller is
        not late), is a timeout: the safe torque. Returns ``(tau, change)`` where ``change`` is
        True on entering the timed-out state, False on leaving it and None otherwise.
        """
        timeout_ns = int(self.node_config.command_timeout_s * 1e9)
        since = self.last_valid_step
        late = since is None or (self.plant.step_count - since) * self.plant.dt_ns > timeout_ns
        change = None
        if late != self.timed_out:
            change = late
            self.realtime_timeouts += late
        self.timed_out = late
        return (self.safe_torque_nm() if late else self.held_nm), change

    # --- stepping ---------------------------------------------------------------------
    def step(self, tau_nm: FloatArray) -> bool:
        """Integrate one period under ``tau_nm``; False (state kept, counted) if the step would
        leave a non-finite state."""
        if self.plant.step(tau_nm):
            return True
        self.last_refusal = 'non-finite state'
        self.non_finite_states += 1
        return False

    def truth_nm(self) -> FloatArray | None:
        """Ground-truth lumped uncertainty psi (N m) at the current state; None where it is not
        finite (then nothing is published)."""
        psi = self.plant.lumped_disturbance_nm()
        return psi if all_finite(psi) else None

    def reconfigure(self, config: PlantConfig) -> None:
        """Swap in a new arm configuration, keeping the state, the time and the applied torque."""
        new = config.build(self.nominal)
        new.continue_from(self.plant)
        self.plant, self.config = new, config
