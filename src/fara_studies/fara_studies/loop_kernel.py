"""The offline closed loop's steps, compiled: the step order of :mod:`fara_studies.closed_loop`
over many steps in one call.

Each step k calls the kernels the ROS nodes call, in the nodes' order (docs/interfaces.md):

1. the plant's measured state (q_k, qd_k) and the torque tau_(k-1) it applied;
2. :func:`fara_observer.observer.usosmdo.take_sample` on sample k (interval h; the first
   sample initialises it), giving psi_hat_k;
3. :func:`fara_controller.laws.torque.control_step` at ``t_k`` with the estimate the pairing
   gives: psi_hat_k (lockstep), or psi_hat_(k-d_e) while it is no older than the controller's
   ``max_estimate_age`` (realtime's ``newest`` pairing: none, or too old, drops the observer
   term for the step, counted);
4. :func:`fara_sim.plant.step.plant_step` under tau_k (or tau_(k-d_c), zero before), with the
   sample's position noise row.

What only a ROS message can bring (duplicate, old or far-ahead stamps, a missing effort, a
parameter set) is the nodes' cores' business: here every state is new and in order, every
effort finite, and the configuration fixed for the call. The loop's own state (delay lines,
counters, the next step) is one record (:func:`loop_dtype`), so a run can be taken in slices
(progress, or a parameter set applied, between them) and gives the same bits as in one call.
An observer that did not run for a while (nothing read it) takes its next sample as the
observer node would, after the whole interval (a gap re-initialises it).
"""

from __future__ import annotations

import numpy as np

from fara_common.compiled import kernel
from fara_controller.laws.torque import control_step
from fara_observer.observer.usosmdo import BOUND_RESET, GAP_RESET, SUBSTEP_RESET, take_sample
from fara_sim.plant.step import lumped_truth, plant_step

MAX_DELAY = 1000
"""Longest loop delay, in steps, either way."""
REFUSED = -1
"""What :func:`run_steps` returns when the plant refused a step (a non-finite state)."""


def loop_dtype(n: int) -> np.dtype:
    """The loop's state and options, one record."""
    f8, i8, b1 = np.float64, np.int64, np.bool_
    return np.dtype([
        ('k', i8),                         # the next step
        ('steps', i8),                     # N: steps whose command is applied
        ('final_state', b1),               # also record state N (its command not applied)
        ('run_observer', b1),              # False: nothing reads the estimate (NaN recorded)
        ('velocity_from_observer', b1),    # the controller gets y2_hat instead of qd
        ('truth', b1),                     # record the ground-truth psi at each state
        ('estimate_delay', i8), ('command_delay', i8),
        ('max_estimate_age_ns', i8),
        ('origin_ns', i8),                 # t_0 of the reference: the first state's stamp
        ('observer_last_ns', i8),          # the observer's last sample (-1: none yet)
        ('est_ns', i8, (MAX_DELAY,)), ('est_psi', f8, (MAX_DELAY, n)),  # delay lines (rings)
        ('cmd', f8, (MAX_DELAY, n)),
        # counters
        ('stale_estimate_steps', i8), ('refused_steps', i8), ('observer_samples', i8),
        ('gap_resets', i8), ('substep_resets', i8), ('bound_resets', i8),
        # scratch
        ('q', f8, (n,)), ('qd', f8, (n,)), ('applied', f8, (n,)), ('psi', f8, (n,)),
        ('psi_used', f8, (n,)),
    ], align=True)


@kernel
def run_steps(true_dyn, nominal_dyn, plant, observer, controller, loop, until: int,
              noise, t_out, q_out, qd_out, q_ref_out, qd_ref_out, tau_out, psi_out, guard_out,
              sat_out, truth_out) -> int:
    """Steps ``loop.k .. until - 1`` (module docstring), one row each of the ``*_out`` arrays;
    returns the next step, or :data:`REFUSED` if the plant refused one (its row is written,
    the loop stops there). ``noise`` holds one row of position noise per plant step (rad)."""
    lp = loop[0]
    pl = plant[0]
    ob = observer[0]
    ct = controller[0]
    n = pl.q.shape[0]
    dt_ns = pl.dt_ns
    d_e, d_c = lp.estimate_delay, lp.command_delay
    while lp.k < until:
        k = lp.k
        ns = pl.step_count * dt_ns
        if lp.truth:
            lumped_truth(true_dyn, nominal_dyn, plant, truth_out[k])
        for j in range(n):  # the message the plant publishes: the sensors and the torque held
            lp.q[j], lp.qd[j], lp.applied[j] = pl.q_meas[j], pl.qd_meas[j], pl.applied[j]
            q_out[k, j], qd_out[k, j] = pl.q[j], pl.qd[j]
        if lp.run_observer:
            last = lp.observer_last_ns
            what = take_sample(nominal_dyn, observer, -1 if last < 0 else ns - last, lp.q,
                               lp.qd, lp.applied)
            lp.observer_last_ns = ns
            lp.observer_samples += 1
            lp.bound_resets += (what & BOUND_RESET) != 0
            lp.gap_resets += (what & ~BOUND_RESET) == GAP_RESET
            lp.substep_resets += (what & ~BOUND_RESET) == SUBSTEP_RESET
            for j in range(n):
                lp.psi[j] = ob.psi_hat[j]
        else:
            for j in range(n):
                lp.psi[j] = np.nan
        for j in range(n):
            psi_out[k, j] = lp.psi[j]
            lp.psi_used[j] = lp.psi[j]
        if d_e:  # newest pairing: the estimate of sample k - d_e, if fresh enough
            slot = k % d_e
            fresh = k >= d_e and ns - lp.est_ns[slot] <= lp.max_estimate_age_ns
            if not fresh:
                lp.stale_estimate_steps += 1
            for j in range(n):
                lp.psi_used[j] = lp.est_psi[slot, j] if fresh else 0.0
                lp.est_psi[slot, j] = lp.psi[j]
            lp.est_ns[slot] = ns
        if lp.velocity_from_observer:
            for j in range(n):
                lp.qd[j] = ob.y2_hat[j]
        if k == 0:
            lp.origin_ns = ns
        control_step(nominal_dyn, controller, lp.q, lp.qd, (ns - lp.origin_ns) / 1e9,
                     lp.psi_used)
        t_out[k] = ns / 1e9
        for j in range(n):
            q_ref_out[k, j], qd_ref_out[k, j] = ct.q_ref[j], ct.qd_ref[j]
            tau_out[k, j] = ct.tau[j]
            guard_out[k, j] = (ct.guard >> j) & 1
            sat_out[k, j] = (ct.saturated >> j) & 1
        lp.k = k + 1
        if k == lp.steps:
            continue  # the final state: recorded, its command not applied
        if d_c:
            slot = k % d_c
            for j in range(n):
                x = lp.cmd[slot, j] if k >= d_c else 0.0
                lp.cmd[slot, j] = ct.tau[j]
                lp.applied[j] = x
            stepped = plant_step(true_dyn, plant, lp.applied, noise[k])
        else:
            stepped = plant_step(true_dyn, plant, ct.tau, noise[k])
        if not stepped:
            lp.refused_steps += 1
            return REFUSED
    return lp.k
