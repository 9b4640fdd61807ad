"""What the plant node does between messages, without ROS: command checks, hold, timeouts.

:class:`PlantCore` owns the :class:`~fara_sim.plant.plant.Plant` and decides which torque is
applied over the next period:

* a command is valid if it has exactly three finite values; an invalid one is counted and the
  last valid torque is kept (zero before the first valid command);
* realtime: zero-order hold on the latest valid command; once no valid command arrived for
  longer than ``command_timeout_s`` (and before the first one) the safe torque
  ``clip(G_c(q) - D qd)`` of :mod:`fara_sim.plant.safety` is applied instead;
* a step that would leave a non-finite state, or that raises (a math domain or overflow
  error inside the model, e.g. from a parameter value at the edge of its range), is refused:
  the state is kept, the step counted in ``non_finite_states`` and the reason kept in
  ``last_refusal``. :meth:`PlantCore.step` never raises, so no callback of the node does, and
  the node never publishes NaN.

``/joint_states`` carries what the sensors report (``Plant.q_meas``, ``qd_meas``; the true
state under ideal sensing), ``/disturbance_truth`` the true state.

Not thread-safe by itself: the realtime node serialises access with a lock.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from fara_common.mathutil import FloatArray, all_finite
from fara_common.model.robot import N_JOINTS, RobotModel
from fara_common.ros.messages import finite3
from fara_sim.plant.config import PlantConfig
from fara_sim.plant.node_config import PlantNodeConfig
from fara_sim.plant.plant import Plant
from fara_sim.plant.safety import safe_torque


class PlantCore:
    """The simulated arm plus the node's command bookkeeping (see module docstring)."""

    def __init__(self, config: PlantConfig, node_config: PlantNodeConfig) -> None:
        self.nominal = RobotModel()
        self.config = config
        self.node_config = node_config
        self.plant: Plant = config.build(self.nominal)
        self.held_nm: FloatArray = np.zeros(N_JOINTS)
        """Last valid command (N m); zero before the first one."""
        self.last_valid_ns: int | None = None
        """Monotonic time (ns) of the last valid command; None before the first one."""
        self.rejected_commands = 0
        self.timeouts = 0
        self.non_finite_states = 0
        self.last_refusal: str | None = None
        """Why the last refused step was refused (None before the first)."""
        self.timed_out = node_config.mode == 'realtime'
        """Realtime: the safe torque is applied (from the start until the first command)."""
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

    # --- commands ---------------------------------------------------------------------
    def accept(self, data: Sequence[float], now_ns: int) -> bool:
        """Take a command; True if valid (then it is held), False if rejected (counted)."""
        if not finite3(data):
            self.rejected_commands += 1
            return False
        self.held_nm = np.array(data, dtype=np.float64)
        self.last_valid_ns = now_ns
        return True

    def safe_torque_nm(self) -> FloatArray:
        """Safe torque at the current measured state (N m)."""
        p = self.plant
        return safe_torque(
            self.nominal, p.q_meas, p.qd_meas, self.node_config.safe_damping_nms,
            p.torque_limits_nm,
        )

    def realtime_torque(self, now_ns: int) -> tuple[FloatArray, bool | None]:
        """Torque to hold over the next period in realtime mode at monotonic ``now_ns``.

        Returns ``(tau, change)`` where ``change`` is True on entering the timed-out state,
        False on leaving it and None otherwise.
        """
        timeout_ns = int(self.node_config.command_timeout_s * 1e9)
        late = self.last_valid_ns is None or now_ns - self.last_valid_ns > timeout_ns
        change = None
        if late != self.timed_out:
            change = late
            self.timeouts += late
        self.timed_out = late
        return (self.safe_torque_nm() if late else self.held_nm), change

    # --- stepping ---------------------------------------------------------------------
    def step(self, tau_nm: FloatArray) -> bool:
        """Integrate one period under ``tau_nm``; False (state kept, counted) if the step would
        leave a non-finite state or raised."""
        p = self.plant
        saved = (p.q, p.qd, p.q_meas, p.qd_meas, p.step_count, p.applied_torque_nm)
        try:
            with np.errstate(all='ignore'):  # overflow shows as a non-finite state below
                p.step(tau_nm)
            if all_finite(p.q) and all_finite(p.qd):
                return True
            self.last_refusal = 'non-finite state'
        except (ArithmeticError, ValueError) as exc:  # DomainError is a ValueError
            self.last_refusal = f'{type(exc).__name__}: {exc}'
        p.q, p.qd, p.q_meas, p.qd_meas, p.step_count, p.applied_torque_nm = saved
        p.encoder.reset(p.q, p.qd)  # its only state: the last quantised position
        self.non_finite_states += 1
        return False

    def truth_nm(self) -> FloatArray | None:
        """Ground-truth lumped uncertainty psi (N m) at the current state; None where it is not
        finite or cannot be computed (then nothing is published)."""
        try:
            with np.errstate(all='ignore'):
                psi = self.plant.lumped_disturbance_nm()
        except (ArithmeticError, ValueError):
            return None
        return psi if all_finite(psi) else None

    def reconfigure(self, config: PlantConfig) -> None:
        """Swap in a new arm configuration, keeping the state, the time and the applied torque."""
        old = self.plant
        new = config.build(self.nominal)
        new.q, new.qd, new.step_count = old.q, old.qd, old.step_count
        new.encoder.reset(old.q, old.qd)  # differencing continues from the current position
        new.q_meas, new.qd_meas = old.q_meas, old.qd_meas
        new.applied_torque_nm = old.applied_torque_nm
        self.plant, self.config = new, config
