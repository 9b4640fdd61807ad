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

Steps 1 and 4 are :class:`fara_sim.nodes.plant_core.PlantCore` (a step that would leave a
non-finite state is refused and counted, the ground-truth lumped uncertainty is its
``truth_nm``), steps 2 and 3 :class:`fara_observer.core.ObserverCore` and
:class:`fara_controller.core.ControllerCore`: the same objects the ROS nodes run (stamps
t_k = k h in integer ns, deduplication, resets, time origin), so the step order is written
once.

Loop delays (``estimate_delay_steps`` d_e, ``command_delay_steps`` d_c, integers >= 0)
reproduce what realtime does to this order: the controller at sample k gets the estimate of
sample k - d_e (``newest`` pairing, as the realtime controller node; none before sample d_e)
and the plant holds tau_(k-d_c) over [t_k, t_(k+1)] (zero before). The realtime suite is
d_e = 1 (the controller answers state k before the observer's estimate k arrives) and
d_c = 1 (the plant applies the newest command at its next deadline); d_e = d_c = 0 is
lockstep. ``controller_velocity = 'observer'`` (studies only; the nodes have no such option)
gives the controller the observer's y2_hat_k instead of the measured velocity.
``observer_if_used = True`` (studies only) does not run the observer on a step where nothing
reads its estimate (decided per step: the law has no observer term or it is off, the velocity
is the measured one, no parameter set is staged): the commands and states are the same bits,
the recorded ``psi_hat_nm`` is NaN on those steps, and such a step costs ~9 us less. An
observer needed again later (a staged law that uses it) re-initialises on its first sample
(the gap handling of :class:`~fara_observer.core.ObserverCore`).

No ROS import here.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
import time

import numpy as np

from fara_common.errors import DomainError
from fara_common.mathutil import FloatArray
from fara_common.model.robot import N_JOINTS, RobotModel
from fara_controller.config import ControllerSetup
from fara_controller.core import EXACT, NEWEST, ControllerCore
from fara_observer.config import ObserverCoreConfig, ObserverSetup
from fara_observer.core import ObserverCore
from fara_observer.observer import ObserverGains
from fara_sim.nodes.plant_core import PlantCore
from fara_sim.plant.config import PlantConfig
from fara_sim.plant.node_config import PlantNodeConfig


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
    """Observer estimate psi_hat_k of the lumped uncertainty torque (N m); NaN on the steps
    where ``observer_if_used`` did not run the observer."""
    guard_active: FloatArray
    saturated: FloatArray
    non_finite_steps: int
    wall_time_s: float
    stale_estimate_steps: int = 0
    """Steps whose observer term was dropped (estimate older than max_estimate_age_s)."""
    refused_steps: int = 0
    """Plant steps refused (they would have left a non-finite state). The plant cannot go on
    from there (a lockstep ROS run stalls at that state): the rows after it are NaN."""
    psi_nm: FloatArray | None = None
    """Ground-truth lumped uncertainty psi_k (N m) at each state, as the plant node publishes
    it on /disturbance_truth (``run(truth=True)``; NaN where not finite), else None."""


class ClosedLoop:
    """Plant + observer core + controller core, stepped in the documented order.

    ``observer`` is the gains (default input handling) or a whole :class:`ObserverSetup`;
    ``estimate_delay_steps`` and ``command_delay_steps`` are the loop delays of the module
    docstring (0, 0: lockstep).
    """

    def __init__(
        self, plant: PlantConfig, observer: ObserverGains | ObserverSetup,
        controller: ControllerSetup, estimate_delay_steps: int = 0,
        command_delay_steps: int = 0, controller_velocity: str = 'measured',
        observer_if_used: bool = False,
    ) -> None:
        if isinstance(observer, ObserverGains):
            observer = ObserverSetup(observer, ObserverCoreConfig())
        if min(estimate_delay_steps, command_delay_steps) < 0:
            raise DomainError('loop delays must be >= 0 steps')
        if controller_velocity not in ('measured', 'observer'):
            raise DomainError(f'controller_velocity must be measured or observer, got '
                             f'{controller_velocity!r}')
        self.velocity_from_observer = controller_velocity == 'observer'
        self.nominal = RobotModel()
        self.plant_config = plant
        self.plant_core = PlantCore(plant, PlantNodeConfig(), self.nominal)
        self.plant = self.plant_core.plant
        self.observer = ObserverCore(self.nominal, observer.gains, observer.core,
                                     observer.stamps)
        pairing = NEWEST if estimate_delay_steps else EXACT
        self.core = ControllerCore(controller, self.nominal, pairing)
        self.controller = self.core.controller
        self.estimate_delay_steps = int(estimate_delay_steps)
        self.observer_if_used = bool(observer_if_used)
        self.command_delay_steps = int(command_delay_steps)

    def run(
        self, duration_s: float, progress: Callable[[float], None] | None = None,
        final_state: bool = False, truth: bool = False,
    ) -> RunRecord:
        """Run N = ``round(duration_s / h)`` control steps; ``progress(t_s)`` is called every
        0.1 s. ``final_state``: also record state N (observer and controller step on it, its
        command not applied), as a lockstep ROS run records states 0..N (``fara offline`` and
        ``fara analyze`` of such a bag then use the same samples). ``truth``: also record the
        ground-truth lumped uncertainty at each state (one more model evaluation per step)."""
        plant_core, obs, core = self.plant_core, self.observer, self.core
        plant = plant_core.plant
        truths: list[FloatArray] = []
        nan3 = np.full(N_JOINTS, np.nan)
        n = int(round(duration_s / plant.dt_s))
        rows: list[tuple] = []  # one tuple per step: the cheapest per-step record
        every = max(1, int(round(0.1 / plant.dt_s)))
        d_e, d_c = self.estimate_delay_steps, self.command_delay_steps
        estimates: deque[tuple[int, FloatArray]] = deque()
        commands: deque[FloatArray] = deque([np.zeros(N_JOINTS)] * d_c)
        ctl = self.controller
        lean = self.observer_if_used and not self.velocity_from_observer
        unobserved = np.full(N_JOINTS, np.nan)  # the record's psi_hat when it is not run
        start = time.perf_counter()
        for k in range(n + 1 if final_state else n):
            plant = plant_core.plant
            ns = plant.time_ns
            if truth:
                psi = plant_core.truth_nm()
                truths.append(nan3 if psi is None else psi)
            q_true, qd_true = plant.q, plant.qd
            q, qd = plant.q_meas, plant.qd_meas
            # decided per step: a staged law that reads the estimate starts the observer, which
            # initialises on its first sample (its gap reset)
            if not lean or ctl.reads_estimate or core.staged:
                obs.update(ns, q, qd, plant.applied_torque_nm)
                psi_hat = obs.psi_hat_nm
            else:
                psi_hat = unobserved  # the law ignores it
            if d_e:
                estimates.append((ns, psi_hat))
                if len(estimates) > d_e:
                    core.on_estimate(*estimates.popleft())
            else:
                core.on_estimate(ns, psi_hat)
            core.on_state(ns, q, obs.y2_hat if self.velocity_from_observer else qd)
            out = core.step()
            assert out is not None  # one fresh state per sample: every pairing acts on it
            r, step = out.ref, out.step
            stepped = True
            if k == n:
                pass  # the final state: recorded, its command not applied
            elif d_c:
                commands.append(step.tau_nm)
                stepped = plant_core.step(commands.popleft())
            else:
                stepped = plant_core.step(step.tau_nm)
            tk = ns / 1e9
            rows.append((tk, q_true, qd_true, r.q, r.qd, step.tau_nm, psi_hat,
                         step.guard_active, step.saturated))
            if progress is not None and k % every == 0:
                progress(tk)
            if not stepped:  # refused (non-finite): a lockstep run stalls here; no valid state
                self._pad(rows, truths if truth else None, k + 1, n + 1 if final_state else n,
                          ns - k * plant.dt_ns, plant.dt_ns)
                break
        wall = time.perf_counter() - start
        if rows:
            t_s, *vectors = zip(*rows)
            t_s = np.array(t_s)
            columns = [np.concatenate(c).reshape(-1, N_JOINTS) for c in vectors]  # ~2x np.array
        else:
            t_s, columns = np.empty(0), [np.empty((0, N_JOINTS)) for _ in range(8)]
        q, qd, qr, qdr, tau, psi, guard, sat = columns
        return RunRecord(
            ctl.law.name, t_s, q, qd, qr, qdr, tau, psi, guard.astype(bool), sat.astype(bool),
            ctl.counters.non_finite, wall, core.stale_estimate_steps,
            plant_core.non_finite_states,
            np.array(truths).reshape(-1, N_JOINTS) if truth else None,
        )

    @staticmethod
    def _pad(rows: list[tuple], truths: list[FloatArray] | None, start: int, end: int,
             t0_ns: int, dt_ns: int) -> None:
        """Rows ``start..end-1`` after a refused plant step: their times, NaN everywhere else
        (the plant has no valid state past a refusal; the metrics see a run that failed)."""
        nan3, no = np.full(N_JOINTS, np.nan), np.zeros(N_JOINTS, dtype=bool)
        for k in range(start, end):
            rows.append(((t0_ns + k * dt_ns) / 1e9, nan3, nan3, nan3, nan3, nan3, nan3, no, no))
            if truths is not None:
                truths.append(nan3)
