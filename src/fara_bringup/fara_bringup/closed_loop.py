"""The offline closed loop: plant, observer and controller stepped at the control period.

Step order (the ROS nodes follow it message by message, so a lockstep ROS run reproduces this
loop exactly). For k = 0, 1, ..., N-1, with t_k = k h:

1. the plant provides the measured state (q_k, qd_k) and the torque tau_(k-1) it applied over
   [t_(k-1), t_k]                                               (ROS: /joint_states, stamp t_k)
2. the observer takes sample k and gives psi_hat_k = -M_c(q_k) y3_hat_k (N m)
                                                                (ROS: /disturbance_estimate)
3. the controller samples the reference at t_k and computes tau_k
                                                                (ROS: /effort_controller/commands)
4. the plant holds tau_k over [t_k, t_(k+1)] and integrates.

No ROS import here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
import time

import numpy as np

from fara_common.mathutil import FloatArray
from fara_common.model.robot import N_JOINTS, RobotModel
from fara_controller.config import ControllerSetup
from fara_observer.observer import ObserverGains, Usosmdo
from fara_sim.plant.config import PlantConfig


@dataclass
class RunRecord:
    """Everything a run produced, one row per control step k (times t_k)."""

    controller: str
    t_s: FloatArray
    q_rad: FloatArray
    """True joint position q_k (rad); equal to the measured one under ideal sensing."""
    qd_rad_s: FloatArray
    q_ref_rad: FloatArray
    qd_ref_rad_s: FloatArray
    tau_nm: FloatArray
    """Torque command tau_k (saturated), N m."""
    psi_hat_nm: FloatArray
    """Observer estimate psi_hat_k of the lumped uncertainty torque (N m)."""
    guard_active: FloatArray
    saturated: FloatArray
    non_finite_steps: int
    wall_time_s: float


class ClosedLoop:
    """Plant + USOSMDO + tracking controller, stepped in the documented order."""

    def __init__(
        self, plant: PlantConfig, observer: ObserverGains, controller: ControllerSetup
    ) -> None:
        self.nominal = RobotModel()
        self.plant_config = plant
        self.plant = plant.build(self.nominal)
        self.observer = Usosmdo(self.nominal, observer)
        self.controller = controller.make_controller(self.nominal)
        self.reference = controller.config.reference()

    def run(
        self, duration_s: float, progress: Callable[[float], None] | None = None,
        final_state: bool = False,
    ) -> RunRecord:
        """Run N = ``round(duration_s / h)`` control steps; ``progress(t_s)`` is called every
        0.1 s. ``final_state``: also record state N (observer and controller step on it, its
        command not applied), as a lockstep ROS run records states 0..N (``fara offline`` and
        ``fara analyze`` of such a bag then use the same samples)."""
        plant, obs, ctl, ref = self.plant, self.observer, self.controller, self.reference
        n = int(round(duration_s / plant.dt_s))
        names = ('t', 'q', 'qd', 'qr', 'qdr', 'tau', 'psi', 'guard', 'sat')
        rows: dict[str, list] = {k: [] for k in names}
        add = [rows[k].append for k in names]  # list appends: the cheapest per-step record
        every = max(1, int(round(0.1 / plant.dt_s)))
        dt = plant.dt_s
        start = time.perf_counter()
        for k in range(n + 1 if final_state else n):
            tk = plant.time_s
            q_true, qd_true = plant.q, plant.qd
            q, qd = plant.q_meas, plant.qd_meas
            obs.update(q, qd, plant.applied_torque_nm, dt)
            psi_hat = obs.disturbance_torque_nm()
            r = ref.sample(tk)
            step = ctl.step(q, qd, r, psi_hat)
            if k < n:
                plant.step(step.tau_nm)
            for append, value in zip(add, (tk, q_true, qd_true, r.q, r.qd, step.tau_nm, psi_hat,
                                           step.guard_active, step.saturated)):
                append(value)
            if progress is not None and k % every == 0:
                progress(tk)
        wall = time.perf_counter() - start
        arr = {k: np.array(v) for k, v in rows.items()}
        if not rows['t']:
            for k in names[1:]:
                arr[k] = np.empty((0, N_JOINTS))
        return RunRecord(
            ctl.law.name, arr['t'], arr['q'], arr['qd'], arr['qr'], arr['qdr'], arr['tau'],
            arr['psi'], arr['guard'].astype(bool), arr['sat'].astype(bool),
            ctl.counters.non_finite, wall,
        )

    def true_disturbance(self, record: RunRecord) -> FloatArray:
        """Ground-truth ``psi_k`` per step (N m), as the plant node publishes it: eq 3's lumped
        uncertainty at (q_k, qd_k, t_k) under the torque applied before t_k. Computed after the
        run, outside the timed loop."""
        cfg = self.plant_config
        probe = cfg.build(self.nominal)
        n = record.t_s.size
        truth = np.empty((n, N_JOINTS))
        tau_prev = np.zeros(N_JOINTS)
        for k in range(n):
            q, qd = record.q_rad[k], record.qd_rad_s[k]
            probe.q, probe.qd, probe.step_count = q, qd, k
            probe.applied_torque_nm = tau_prev
            truth[k] = probe.lumped_disturbance_nm()
            tau_prev = record.tau_nm[k]
        return truth
