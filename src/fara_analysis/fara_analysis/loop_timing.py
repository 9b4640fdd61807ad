"""How well a run kept up with its states: figures from a bag's stamps and log times.

* acted-on fraction: states of ``/joint_states`` that got a ``/reference`` with their stamp
  (the controller publishes ``/reference`` k, stamped t_k, with the command for state k);
* state-to-command latency: ``log(/reference k) - log(/joint_states k)`` over the states acted
  on, both log times taken by the recorder (so the path from the plant to the recorder cancels;
  with ``log_time: receive`` they are system-clock reception times), p50, p99 and max in ms;
* largest stall: the largest interval between consecutive ``/joint_states`` log times (ms) and
  the time (stamp, s) of the state that ended it. In realtime the stamps stay one period apart
  even when the plant falls behind (it stretches simulated time), so a stall shows only in the
  log times;
* the time the plant fell behind: its ``/diagnostics`` counters ``stretches``, ``stretched_s``
  (simulated time given up, s) and ``max_late_ms``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from fara_analysis.bag import RunData, align


def loop_timing(run: RunData) -> dict[str, Any]:
    """The figures of the module docstring as a dict (None where the bag lacks the topic)."""
    js, ref, d = run.joint_states, run.reference, run.diagnostics
    out: dict[str, Any] = {
        'states': len(js),
        'states_acted_on': None, 'acted_on_fraction': None,
        'latency_ms_p50': None, 'latency_ms_p99': None, 'latency_ms_max': None,
        'latency_source': f'log times ({run.log_time_source})',
        'largest_stall_ms': None, 'largest_stall_at_s': None,
        'plant_stretches': d.stretches, 'plant_stretched_s': d.stretched_s,
        'plant_max_late_ms': d.max_late_ms,
    }
    if ref is not None:
        ia, ib = align(js, ref)
        out['states_acted_on'] = int(ia.size)
        out['acted_on_fraction'] = ia.size / len(js)
        if ia.size:
            lat = (ref.log_time_ns[ib] - js.log_time_ns[ia]) * 1e-6
            p50, p99 = np.percentile(lat, [50, 99])
            out.update(latency_ms_p50=float(p50), latency_ms_p99=float(p99),
                       latency_ms_max=float(lat.max()))
    if len(js) >= 2:
        order = np.argsort(js.log_time_ns, kind='stable')
        gaps = np.diff(js.log_time_ns[order])
        i = int(np.argmax(gaps))
        out['largest_stall_ms'] = float(gaps[i] * 1e-6)
        out['largest_stall_at_s'] = float(js.t_s[order[i + 1]])
    return out


def fell_behind_text(s: dict[str, Any], mode: str | None) -> str:
    """``4 times, 0.012 simulated s given up, max late 3.1 ms``; ``n/a (lockstep)`` for a
    lockstep plant, which waits for every command and so never falls behind."""
    if s['plant_stretches'] is None:
        return 'n/a (lockstep)' if mode == 'lockstep' else 'not recorded'
    late = '-' if s['plant_max_late_ms'] is None else format(s['plant_max_late_ms'], '.3g')
    given = '-' if s['plant_stretched_s'] is None else format(s['plant_stretched_s'], '.3f')
    return f"{s['plant_stretches']:d} times, {given} simulated s given up, max late {late} ms"


def format_loop_timing(s: dict[str, Any], mode: str | None = None) -> str:
    """One line of :func:`loop_timing`'s figures (``mode``: the plant's, for what a lockstep
    plant does not have)."""
    def f(v: Any, fmt: str) -> str:
        return '-' if v is None else format(v, fmt)

    acted = '-' if s['acted_on_fraction'] is None else \
        f"{100 * s['acted_on_fraction']:.2f} % of {s['states']} states"
    return (f"  loop: acted on {acted}; state-to-command latency p50 "
            f"{f(s['latency_ms_p50'], '.3f')}, p99 {f(s['latency_ms_p99'], '.3f')}, max "
            f"{f(s['latency_ms_max'], '.3f')} ms ({s['latency_source']}); largest stall "
            f"{f(s['largest_stall_ms'], '.3g')} ms "
            f"(at t = {f(s['largest_stall_at_s'], '.3f')} s); "
            f"plant fell behind: {fell_behind_text(s, mode)}")
