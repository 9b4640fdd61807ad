"""One control step, common to every law: reference, error, the law, torque, saturation, compiled.

    q_d, qd_d, qdd_d at t                                    (eq 28)
    e = q - q_d,  e_dot = qd - qd_d                          (Section 3.3)
    v = law(e, e_dot, qdd_d)                                 (rad/s^2)
    tau_raw = M_c(q) v + C_c(q, qd) qd + G_c(q)              (RNEA on the nominal model)
              + psi_hat   if the law uses the observer       (tau_ob = -V^+ y3_hat, N m;
                                                           off only for ablation)
    tau = clip(tau_raw, -tau_max, tau_max)                   (actuator saturation, counted)

If the step produces a non-finite value (the law should not; this is the last line of defence
so that no NaN ever reaches an actuator) the step returns the previous torque and counts it.

:func:`control_step` is the step; its whole state (the law, its gains, the reference, the
limits, the last torque, what the step produced and the counters) is one record
(:func:`controller_dtype`). The law is held by the addresses of its compiled command
(:func:`law_address`), so one compiled step serves every law, a user's included.
"""

from __future__ import annotations

from math import isfinite

from numba import types
from numba.core import cgutils
from numba.experimental.function_type import _get_jit_address, _get_wrapper_address
from numba.extending import intrinsic
import numpy as np

from fara_common.compiled import kernel
from fara_common.model.dynamics import rnea
from fara_common.trajectory import reference_at
from fara_controller.laws.law_kernel import LAW_FUNCTION, LAW_SIGNATURE

MAX_GAINS = 32
"""Most gains a law may declare."""


def controller_dtype(n: int) -> np.dtype:
    """The control step's state, one record (module docstring)."""
    f8, i8 = np.float64, np.int64
    return np.dtype([
        ('law', i8, (2,)),              # addresses of the law's command (law_address)
        ('gains', f8, (MAX_GAINS,)),    # its gains, in its gains dataclass's order
        ('n_gains', i8),
        ('amplitude', f8, (n,)), ('omega', f8, (n,)),  # reference of eq 28 (rad, rad/s)
        ('limits', f8, (n,)),           # saturation (N m)
        ('add_estimate', np.bool_),     # tau_ob = psi_hat added
        ('last_tau', f8, (n,)),         # the last torque commanded (N m)
        # what the last step produced
        ('q_ref', f8, (n,)), ('qd_ref', f8, (n,)), ('qdd_ref', f8, (n,)),
        ('e', f8, (n,)), ('e_dot', f8, (n,)), ('v', f8, (n,)), ('s', f8, (n,)),
        ('tau_raw', f8, (n,)), ('tau', f8, (n,)),
        ('guard', i8), ('saturated', i8), ('non_finite', np.bool_),  # joint bit masks
        # counters
        ('steps', i8), ('guard_count', i8, (n,)), ('saturated_count', i8, (n,)),
        ('non_finite_steps', i8),
    ], align=True)


def law_address(command: object) -> np.ndarray:
    """The addresses by which a kernel calls the law ``command`` (a kernel of
    :data:`LAW_SIGNATURE`): numba's C wrapper and its native entry point, as numba's own
    first-class function values hold them. The caller keeps ``command`` alive (every law's is a
    module global). Uses two helpers of ``numba.experimental.function_type`` (a test pins
    them)."""
    return np.array([_get_wrapper_address(command, LAW_SIGNATURE),
                     _get_jit_address(command, LAW_SIGNATURE)], dtype=np.int64)


@intrinsic
def _law_function(typingctx, c_address, jit_address):
    """The first-class function value of a law from its two addresses (:func:`law_address`)."""

    def codegen(context, builder, signature, args):
        value = cgutils.create_struct_proxy(LAW_FUNCTION)(context, builder)
        void_ptr = context.get_value_type(types.voidptr)
        value.c_addr = builder.inttoptr(args[0], void_ptr)
        value.py_addr = void_ptr(None)
        value.jit_addr = builder.inttoptr(args[1], void_ptr)
        return value._getvalue()

    return LAW_FUNCTION(types.int64, types.int64), codegen


@kernel
def control_step(dyn, controller, q, qd, t_s: float, psi_hat) -> int:
    """The step of the module docstring for measured ``q`` (rad), ``qd`` (rad/s) at reference
    time ``t_s`` (s), with the observer's estimate ``psi_hat`` (N m; ignored unless
    ``add_estimate``); its results are left in the record. Returns the guard mask in bits
    0..n-1 and the saturation mask in bits n..2n-1 (as the record holds them)."""
    c = controller[0]
    n = q.shape[0]
    reference_at(c.amplitude, c.omega, t_s, c.q_ref, c.qd_ref, c.qdd_ref)
    for j in range(n):
        c.e[j] = q[j] - c.q_ref[j]
        c.e_dot[j] = qd[j] - c.qd_ref[j]
    law = _law_function(c.law[0], c.law[1])
    c.guard = law(c.gains[:c.n_gains], c.e, c.e_dot, c.qdd_ref, c.v, c.s)
    rnea(dyn, q, qd, c.v, True, c.tau_raw)
    finite = True
    for j in range(n):
        if c.add_estimate:
            c.tau_raw[j] += psi_hat[j]
        finite = finite and isfinite(c.tau_raw[j])
    c.steps += 1
    c.non_finite = not finite
    if not finite:
        c.non_finite_steps += 1
        for j in range(n):
            c.tau_raw[j] = c.last_tau[j]
    c.saturated = 0
    for j in range(n):
        x, m = c.tau_raw[j], c.limits[j]
        if x > m:
            x = m
        elif x < -m:
            x = -m
        if x != c.tau_raw[j]:
            c.saturated |= 1 << j
            c.saturated_count[j] += 1
        if (c.guard >> j) & 1:
            c.guard_count[j] += 1
        c.tau[j] = x
        c.last_tau[j] = x
    return c.guard | (c.saturated << n)
