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

The steps are the compiled kernels the ROS nodes call (the plant's
:func:`~fara_sim.plant.step.plant_step`, the observer's
:func:`~fara_observer.observer.usosmdo.take_sample`, the controller's
:func:`~fara_controller.laws.torque.control_step`), on the records of the same objects the nodes
run (:class:`fara_sim.core.PlantCore`, :class:`fara_observer.core.ObserverCore`,
:class:`fara_controller.core.ControllerCore`), stepped in this order by one compiled loop,
:func:`fara_studies.loop_kernel.run_steps`: a lockstep ROS run and this loop compute the same
bits (a test runs both). A plant step that would leave a non-finite state is refused and
counted.

Loop delays (``estimate_delay_steps`` d_e, ``command_delay_steps`` d_c, integers >= 0)
reproduce what realtime does to this order: the controller at sample k gets the estimate of
sample k - d_e (``newest`` pairing, as the realtime controller node; none before sample d_e)
and the plant holds tau_(k-d_c) over [t_k, t_(k+1)] (zero before). The realtime suite is
d_e = 1 (the controller answers state k before the observer's estimate k arrives) and
d_c = 1 (the plant applies the newest command at its next deadline); d_e = d_c = 0 is
lockstep. ``controller_velocity = 'observer'`` (studies only; the nodes have no such option)
gives the controller the observer's y2_hat_k instead of the measured velocity.
``observer_if_used = True`` (studies only) does not run the observer when nothing reads its
estimate (the law has no observer term or it is off, and the velocity is the measured one): the
commands and states are the same bits, and the recorded ``psi_hat_nm`` is NaN.

No ROS import here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
import time

import numpy as np

from fara_common.errors import DomainError
from fara_common.mathutil import FloatArray
from fara_common.model.robot import N_JOINTS, RobotModel
from fara_controller.config import ControllerSetup
from fara_controller.core import EXACT, NEWEST, ControllerCore
from fara_controller.laws import TrackingController
from fara_observer.config import ObserverCoreConfig, ObserverSetup
from fara_observer.core import ObserverCore
from fara_observer.observer import ObserverGains
from fara_sim.core import PlantCore
from fara_sim.plant.config import PlantConfig
from fara_sim.plant.node_config import PlantNodeConfig
from fara_sim.plant.plant import Plant
from fara_studies import loop_kernel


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
    docstring (0, 0: lockstep); ``noise_rad`` and ``noise_seed`` add seeded Gaussian position
    noise before the encoder (the sensing study); ``observer_term`` gives the observer's
    estimate to a law that does not use it (ablation).
    """

    def __init__(
        self, plant: PlantConfig, observer: ObserverGains | ObserverSetup,
        controller: ControllerSetup, estimate_delay_steps: int = 0,
        command_delay_steps: int = 0, controller_velocity: str = 'measured',
        observer_if_used: bool = False, noise_rad: float = 0.0, noise_seed: int = 0,
        observer_term: bool = False,
    ) -> None:
        if isinstance(observer, ObserverGains):
            observer = ObserverSetup(observer, ObserverCoreConfig())
        delays = (int(estimate_delay_steps), int(command_delay_steps))
        if min(delays) < 0 or max(delays) > loop_kernel.MAX_DELAY:
            raise DomainError(f'loop delays must be 0 to {loop_kernel.MAX_DELAY} steps, got '
                              f'{estimate_delay_steps} and {command_delay_steps}')
        if controller_velocity not in ('measured', 'observer'):
            raise DomainError(f'controller_velocity must be measured or observer, got '
                             f'{controller_velocity!r}')
        self.velocity_from_observer = controller_velocity == 'observer'
        self.nominal = RobotModel()
        self.plant_config = plant
        self.plant_core = PlantCore(plant, PlantNodeConfig(), self.nominal)
        if noise_rad:
            self.plant_core.plant = plant.build_noisy(self.nominal, noise_rad, noise_seed)
        self.observer = ObserverCore(self.nominal, observer.gains, observer.core,
                                     observer.stamps)
        self.estimate_delay_steps, self.command_delay_steps = delays
        self.core = ControllerCore(controller, self.nominal,
                                   NEWEST if self.estimate_delay_steps else EXACT,
                                   observer_term=observer_term)
        self.observer_if_used = bool(observer_if_used)

    @property
    def plant(self) -> Plant:
        """The simulated arm."""
        return self.plant_core.plant

    @property
    def controller(self) -> TrackingController:
        """The tracking controller (law, gains, limits)."""
        return self.core.controller

    def run(
        self, duration_s: float, progress: Callable[[float], None] | None = None,
        final_state: bool = False, truth: bool = False,
    ) -> RunRecord:
        """Run N = ``round(duration_s / h)`` control steps; ``progress(t_s)`` is called every
        0.1 s. ``final_state``: also record state N (observer and controller step on it, its
        command not applied), as a lockstep ROS run records states 0..N (``fara offline`` and
        ``fara analyze`` of such a bag then use the same samples). ``truth``: also record the
        ground-truth lumped uncertainty at each state (one more model evaluation per step)."""
        plant, core, obs = self.plant, self.core, self.observer
        start_ns = plant.time_ns
        ctl = core.controller
        n = int(round(duration_s / plant.dt_s))
        rows = n + 1 if final_state else n
        lp = np.zeros(1, loop_kernel.loop_dtype(N_JOINTS))
        r = lp[0]
        r['steps'], r['final_state'], r['truth'] = n, final_state, truth
        r['velocity_from_observer'] = self.velocity_from_observer
        r['estimate_delay'], r['command_delay'] = (self.estimate_delay_steps,
                                                   self.command_delay_steps)
        r['observer_last_ns'] = -1
        t = np.zeros(rows)
        q, qd, q_ref, qd_ref, tau, psi, truths = (np.full((rows, N_JOINTS), np.nan)
                                                  for _ in range(7))
        guard, sat = (np.zeros((rows, N_JOINTS), dtype=bool) for _ in range(2))
        noise = plant.noise_rows(n)
        every = max(1, int(round(0.1 / plant.dt_s)))
        start = time.perf_counter()
        k = 0
        while 0 <= k < rows:
            self._apply_staged(r)
            until = min(rows, k + every) if progress is not None else rows
            k = loop_kernel.run_steps(
                plant.true_model.dynamics, self.nominal.dynamics, plant.record,
                obs.observer.record, ctl.record, lp, until, noise, t, q, qd, q_ref, qd_ref,
                tau, psi, guard, sat, truths)
            if progress is not None:
                progress(t[int(r['k']) - 1])  # a parameter set staged here applies next step
        wall = time.perf_counter() - start
        done = int(r['k'])
        if k == loop_kernel.REFUSED:  # a lockstep run stalls here; no valid state after it
            self.plant_core.non_finite_states += 1
            self.plant_core.last_refusal = 'non-finite state'
            t[done:] = (start_ns + np.arange(done, rows) * plant.dt_ns) / 1e9
        self._settle_cores(r, done, start_ns)
        if truth:
            truths[~np.isfinite(truths).all(axis=1)] = np.nan
        return RunRecord(
            ctl.law.name, t, q, qd, q_ref, qd_ref, tau, psi, guard, sat,
            ctl.counters.non_finite, wall, int(r['stale_estimate_steps']),
            int(r['refused_steps']), truths if truth else None,
        )

    def _apply_staged(self, r: np.void) -> None:
        """Apply a staged parameter set (from the next step on) and what it decides here:
        whether the observer runs, how old an estimate may be."""
        core = self.core
        core.apply_staged()
        r['run_observer'] = (not self.observer_if_used or core.controller.reads_estimate
                             or self.velocity_from_observer)
        r['max_estimate_age_ns'] = core.max_estimate_age_ns

    def _settle_cores(self, r: np.void, done: int, start_ns: int) -> None:
        """Leave the observer's and the controller's cores as the steps left them (counters,
        last stamps), as if they had taken the messages one by one."""
        obs, core = self.observer, self.core
        samples = int(r['observer_samples'])
        obs.estimates += samples
        obs.gap_resets += int(r['gap_resets'])
        obs.substep_resets += int(r['substep_resets'])
        obs.resets += int(r['bound_resets'])
        dt_ns = self.plant.dt_ns
        if samples:
            obs.last_ns = int(r['observer_last_ns'])
            obs.observer.initialised = True
            obs.psi_hat_nm = obs.observer.disturbance_torque_nm()
        d_e = self.estimate_delay_steps
        fresh = done - 1 >= d_e and d_e * dt_ns <= core.max_estimate_age_ns
        core.settle(done, start_ns + (done - 1) * dt_ns, int(r['stale_estimate_steps']),
                    d_e * dt_ns if fresh else None)
