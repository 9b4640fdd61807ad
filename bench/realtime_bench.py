"""The realtime part of bench/ros_bench.py: the suite against the machine's floor, and a soak.

:func:`measure` runs ``fara run --mode realtime --processes`` (plant, observer, controller,
recorder as four processes; ``composed``: observer and controller in one, ``fara_control``)
for one law while, in the same run, two more processes watch:

* the floor (bench/floor.c, compiled with gcc at bench time): it only sleeps to absolute 1 ms
  deadlines, so its periods are what this machine, under its present load, does to a thread
  that wants to wake every millisecond; once on the normal scheduler (the floor)
  and once in SCHED_FIFO at priority 50 (the floor of a thread scheduled like the plant's loop
  with ``realtime_priority: 50``);
* an outside subscriber (bench/rt_probe.py, in SCHED_FIFO at the same priority as the second
  floor, so that its receive times measure the suite, not its own scheduling) that notes when
  each ``/joint_states``, ``/reference`` and command arrives.

Both are judged over one window (from 1 s after the first ``/reference`` the probe saw to
0.2 s before the last state) with the same statistics (NumPy percentiles of the intervals
between successive wake-ups or arrivals). Figures, against the realtime goals:

* ``/joint_states`` period p99 at the probe / the floor's p99 (goal <= 1.25), against both
  floors;
* states commanded: states whose stamp came back on ``/reference`` (the controller publishes
  it with each command), at the probe and in the bag (goal >= 99.5 %);
* state-to-command latency at the probe: arrival of ``/reference`` k minus arrival of
  ``/joint_states`` k, p50 / p99 / max (goal p99 <= max(1 ms, floor p99));
* from the bag (``fara analyze``'s metrics): RMSE of eq 31 per joint against Table 3 and the
  ordering SMC > NFTSMC > proposed; the observer's 10 ms-mean error RMS (goal <= 1 N m);
  anything non-finite; the plant's ``stretches`` / ``stretched_s`` / ``max_late_ms``.

:func:`soak` runs the realtime suite for a long time (10 min) and reports each node's resident
memory (``VmRSS`` of ``/proc/<pid>/status``) 10 s after it appeared and at the end, anything
non-finite in the bag and any node that crashed (``fara run`` fails then).
"""

from __future__ import annotations

from dataclasses import dataclass, field
import os
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time
from typing import Any

import numpy as np

from fara_analysis.bag import read_bag
from fara_analysis.metrics import PAPER_TABLE3_RMSE_RAD
from fara_analysis.report import analyze_run
from fara_bringup.bringup import RunError, RunRequest, run
from fara_bringup.domains import lease_domain
from fara_sim.plant.node_config import PlantNodeConfig
import floor as floor_mod
import rt_probe

NODE_NAMES = ('fara_plant', 'fara_observer', 'fara_controller', 'fara_control', 'fara_recorder')
INSTRUMENT_PRIORITY = 50
"""SCHED_FIFO priority of the probe and of the second floor (ros2_control's default)."""
GOAL_PERIOD_RATIO = 1.25
GOAL_COMMANDED = 0.995
GOAL_OBSERVER_NM = 1.0
GOAL_SOAK_GROWTH_MB = 10.0


def pct(x: np.ndarray, q: float) -> float:
    return float(np.percentile(x, q)) if x.size else float('nan')


@dataclass
class RealtimeResult:
    """One realtime run with its floor (ms where not said)."""

    controller: str
    window_s: float
    floor_p50: float
    floor_p99: float
    floor_max: float
    fifo_floor_p99: float
    fifo_floor_max: float
    priority: int
    """SCHED_FIFO priority of the second floor and of the probe."""
    plant_priority: int
    """The plant loop's realtime_priority in this run (0: the normal scheduler)."""
    node_priority: int
    """SCHED_FIFO priority of the observer and controller processes (0: normal scheduler)."""
    composed: bool
    js_p50: float
    js_p99: float
    js_max: float
    states: int
    commanded_probe: float
    commanded_bag: float
    commands_per_state: float
    latency_p50: float
    latency_p99: float
    latency_max: float
    rmse_rad: list[float]
    observer_rms_10ms_nm: list[float] | None
    non_finite: list[str]
    plant: dict[str, str]
    cpu_percent: dict[str, float] = field(default_factory=dict)
    run_error: str | None = None
    """What ``fara run`` failed with (the bag was still written and is measured)."""

    @property
    def period_ratio(self) -> float:
        return self.js_p99 / self.floor_p99

    @property
    def fifo_period_ratio(self) -> float:
        return self.js_p99 / self.fifo_floor_p99

    @property
    def latency_goal(self) -> float:
        return max(1.0, self.floor_p99)


def _non_finite(data: Any) -> list[str]:
    bad = []
    for name in ('joint_states', 'reference', 'estimate', 'truth'):
        series = getattr(data, name)
        if series is None:
            continue
        for arr in ('position', 'velocity', 'effort'):
            if not np.isfinite(getattr(series, arr)).all():
                bad.append(f'{series.topic} {arr}')
    if data.commands is not None and not np.isfinite(data.commands.tau_nm).all():
        bad.append('/effort_controller/commands')
    return bad


def _bag_commanded(data: Any) -> float:
    """Fraction of states (stamps) in the window that came back on /reference."""
    js, ref = data.joint_states.stamp_ns.astype(np.int64), data.reference
    if ref is None or ref.stamp_ns.size == 0:
        return 0.0
    rs = ref.stamp_ns.astype(np.int64)
    t0, t1 = rs.min() + 1_000_000_000, js.max() - 200_000_000
    win = js[(js >= t0) & (js <= t1)]
    return float(np.isin(win, rs).mean()) if win.size else float('nan')


class NodePriority:
    """Puts every thread of the observer and controller processes this process started in
    SCHED_FIFO at ``priority`` while it runs (an experiment of the benchmark: what the loop
    does when those nodes are scheduled like the plant's loop; the nodes have no such option)."""

    NAMES = ('fara_observer', 'fara_controller', 'fara_control')

    def __init__(self, priority: int) -> None:
        self.priority = priority
        self.applied: set[int] = set()
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        if priority > 0:
            self._thread.start()

    def _run(self) -> None:
        while not self._done.wait(0.2):
            for name, pid in _children().items():
                if name not in self.NAMES:
                    continue
                try:
                    tids = [int(t.name) for t in Path(f'/proc/{pid}/task').iterdir()]
                except OSError:
                    continue
                for tid in tids:
                    if tid in self.applied:
                        continue
                    try:
                        os.sched_setscheduler(tid, os.SCHED_FIFO,
                                              os.sched_param(self.priority))
                        self.applied.add(tid)
                    except OSError:
                        pass

    def stop(self) -> None:
        self._done.set()
        if self._thread.is_alive():
            self._thread.join()


def measure(controller: str, duration_s: float, tmp: Path, floor_exe: Path,
            plant_priority: int | None = None, node_priority: int = 0,
            composed: bool = False) -> RealtimeResult:
    """One realtime run of ``controller`` with the floors and the probe beside it; the plant's
    ``realtime_priority`` is ``plant_priority`` (None: its parameter file's); with
    ``node_priority > 0`` the observer and controller run in SCHED_FIFO at that priority
    (:class:`NodePriority`); ``composed``: the two in one process (``fara_control``)."""
    lease = lease_domain()
    env = dict(os.environ, ROS_DOMAIN_ID=str(lease.domain_id))
    priority = PlantNodeConfig().realtime_priority if plant_priority is None else plant_priority
    tag = f'{controller}_p{priority}'
    probe_out = tmp / f'probe_{tag}.npz'
    probe = subprocess.Popen([sys.executable, str(Path(rt_probe.__file__)), str(probe_out),
                              str(INSTRUMENT_PRIORITY)], env=env)
    overrides = {} if plant_priority is None else {
        'plant': {'realtime_priority': str(plant_priority)}}
    fl = floor_mod.Floor(floor_exe, tmp / f'floor_{tag}.bin')
    fifo = floor_mod.Floor(floor_exe, tmp / f'fifo_floor_{tag}.bin',
                           priority=INSTRUMENT_PRIORITY)
    tag += f'_n{node_priority}' + ('_composed' if composed else '')
    bag = tmp / f'realtime_{tag}'
    nodes = NodePriority(node_priority)
    try:
        time.sleep(2.0)  # the probe is up and subscribed before the plant starts
        try:
            out = run(RunRequest(controller, 'realtime', duration_s, bag, overrides=overrides,
                                 domain_id=lease.domain_id, composed=composed),
                      processes=True)
            cpu = {k: 100 * v / out.wall_time_s for k, v in out.cpu_s.items()}
            run_error = None
        except RunError as exc:  # e.g. the bag's integrity check; the bag is still measured
            cpu, run_error = {}, str(exc)
        probe.send_signal(signal.SIGINT)
        probe.wait(timeout=60)
        wakes = fl.stop()
        fifo_wakes = fifo.stop()
    finally:
        nodes.stop()
        fl.kill()
        fifo.kill()
        if probe.poll() is None:
            probe.kill()
            probe.wait()
        lease.release()
    p = rt_probe.load(probe_out)
    if p.ref_recv.size:
        t0 = int(p.ref_recv.min()) + 1_000_000_000
    else:
        t0 = int(p.js_recv.min()) + 5_000_000_000
    t1 = int(p.js_recv.max()) - 200_000_000
    fp = floor_mod.periods_ms(wakes, t0, t1)
    ffp = floor_mod.periods_ms(fifo_wakes, t0, t1)
    jp = floor_mod.periods_ms(p.js_recv, t0, t1)
    in_win = (p.js_recv >= t0) & (p.js_recv <= t1)
    win_stamps = p.js_stamp[in_win]
    commanded = float(np.isin(win_stamps, p.ref_stamp).mean()) if win_stamps.size else 0.0
    order = np.argsort(p.js_stamp)
    js_sorted = p.js_stamp[order]
    idx = np.searchsorted(js_sorted, p.ref_stamp)
    ok = (idx < js_sorted.size) & (js_sorted[np.minimum(idx, js_sorted.size - 1)] == p.ref_stamp)
    recv_state = p.js_recv[order][idx[ok]]
    ref_recv = p.ref_recv[ok]
    lat_win = (recv_state >= t0) & (recv_state <= t1)
    lat = (ref_recv[lat_win] - recv_state[lat_win]) / 1e6
    n_cmd = int(((p.cmd_recv >= t0) & (p.cmd_recv <= t1)).sum())

    data = read_bag(bag)
    summary = analyze_run(data)
    smooth = summary.get('observer_rms_error_smoothed')
    plant = dict(data.diagnostics.raw.get('fara_plant: loop', {}))
    return RealtimeResult(
        controller=controller, window_s=(t1 - t0) / 1e9,
        floor_p50=pct(fp, 50), floor_p99=pct(fp, 99), floor_max=float(fp.max()),
        fifo_floor_p99=pct(ffp, 99), fifo_floor_max=float(ffp.max()),
        priority=INSTRUMENT_PRIORITY, plant_priority=priority, node_priority=node_priority,
        composed=composed,
        js_p50=pct(jp, 50), js_p99=pct(jp, 99), js_max=float(jp.max()),
        states=int(win_stamps.size), commanded_probe=commanded,
        commanded_bag=_bag_commanded(data),
        commands_per_state=n_cmd / max(1, int(win_stamps.size)),
        latency_p50=pct(lat, 50), latency_p99=pct(lat, 99),
        latency_max=float(lat.max()) if lat.size else float('nan'),
        rmse_rad=list(summary['rmse_rad']),
        observer_rms_10ms_nm=None if smooth is None else list(smooth),
        non_finite=_non_finite(data), plant=plant,
        cpu_percent=cpu, run_error=run_error,
    )


def _verdict(ok: bool) -> str:
    return 'met' if ok else '**missed**'


def report(results: list[RealtimeResult]) -> None:
    """Print each run beside its floor, then the goals met or missed."""
    for r in results:
        how = (f'plant loop SCHED_FIFO {r.plant_priority}' if r.plant_priority
               else 'plant loop on the normal scheduler')
        how += (f', observer and controller SCHED_FIFO {r.node_priority}' if r.node_priority
                else '')
        shape = ('3 processes (observer and controller composed: fara_control)' if r.composed
                 else '4 processes')
        print(f'realtime, {r.controller}, {shape}, {how}, window {r.window_s:.1f} s, '
              f'{r.states} states at the probe (SCHED_FIFO {r.priority}):')
        print(f'  floor (C, 1 ms absolute deadlines): period p50 {r.floor_p50:.3f} p99 '
              f'{r.floor_p99:.3f} max {r.floor_max:.1f} ms; in SCHED_FIFO {r.priority}: p99 '
              f'{r.fifo_floor_p99:.3f} max {r.fifo_floor_max:.1f} ms')
        print(f'  /joint_states at the probe:          period p50 {r.js_p50:.3f} p99 '
              f'{r.js_p99:.3f} max {r.js_max:.1f} ms')
        print(f'  period p99 = {r.period_ratio:.2f} x floor (goal <= {GOAL_PERIOD_RATIO}: '
              f'{_verdict(r.period_ratio <= GOAL_PERIOD_RATIO)}), {r.fifo_period_ratio:.2f} x '
              f'the SCHED_FIFO floor '
              f'({_verdict(r.fifo_period_ratio <= GOAL_PERIOD_RATIO)})')
        ok = min(r.commanded_probe, r.commanded_bag) >= GOAL_COMMANDED
        print(f'  states commanded: {100 * r.commanded_probe:.2f} % at the probe, '
              f'{100 * r.commanded_bag:.2f} % in the bag ({r.commands_per_state:.3f} commands '
              f'per state) (goal >= {100 * GOAL_COMMANDED:.1f} %: {_verdict(ok)})')
        print(f'  state -> command latency: p50 {r.latency_p50:.3f} p99 {r.latency_p99:.3f} max '
              f'{r.latency_max:.1f} ms (goal p99 <= {r.latency_goal:.3f} ms: '
              f'{_verdict(r.latency_p99 <= r.latency_goal)})')
        rm = ', '.join(f'{v:.3g}' for v in r.rmse_rad)
        paper = PAPER_TABLE3_RMSE_RAD.get(r.controller)
        line = f'  RMSE eq 31 [2 s, end]: {rm} rad'
        if paper is not None:
            ratios = ', '.join(f'{v / q:.2f}' for v, q in zip(r.rmse_rad, paper))
            ok = all(v <= q for v, q in zip(r.rmse_rad, paper))
            line += f' = {ratios} x Table 3 (goal <= 1: {_verdict(ok)})'
        print(line)
        if r.observer_rms_10ms_nm is not None:
            ob = ', '.join(f'{v:.3g}' for v in r.observer_rms_10ms_nm)
            ok = max(r.observer_rms_10ms_nm) <= GOAL_OBSERVER_NM
            print(f'  observer error, 10 ms mean, RMS: {ob} N m (goal <= {GOAL_OBSERVER_NM}: '
                  f'{_verdict(ok)})')
        keys = ('loop_priority', 'stretches', 'stretched_s', 'max_late_ms', 'timeouts',
                'non_finite_states')
        print('  plant: ' + ', '.join(f'{k} {r.plant.get(k, "?")}' for k in keys)
              + f'; non-finite in the bag: {", ".join(r.non_finite) or "none"}')
        if r.cpu_percent:
            print('  CPU per node (% of one core): ' + ', '.join(
                f'{k} {v:.0f}' for k, v in r.cpu_percent.items()))
        if r.run_error:
            print(f'  fara run failed: {r.run_error}')
    for key in sorted({(r.plant_priority, r.node_priority, r.composed) for r in results}):
        by = {r.controller: r.rmse_rad for r in results
              if (r.plant_priority, r.node_priority, r.composed) == key}
        if all(c in by for c in ('smc', 'nftsmc', 'proposed')):
            ok = all(s > n > p for s, n, p in zip(by['smc'], by['nftsmc'], by['proposed']))
            print(f'ordering SMC > NFTSMC > proposed on every joint in realtime (plant, node '
                  f'priority {key[:2]}{", composed" if key[2] else ""}): {_verdict(ok)}')


# --- soak ------------------------------------------------------------------------------------
def _children() -> dict[str, int]:
    """Node processes started by this process: name -> pid (from /proc)."""
    me, found = os.getpid(), {}
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / 'stat').read_text()
            comm = (entry / 'comm').read_text().strip()
        except OSError:
            continue
        ppid = int(stat.rsplit(')', 1)[1].split()[1])
        if ppid == me and comm in NODE_NAMES:
            found[comm] = int(entry.name)
    return found


def _rss_mb(pid: int) -> float | None:
    try:
        for line in Path(f'/proc/{pid}/status').read_text().splitlines():
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) / 1024
    except OSError:
        return None
    return None


@dataclass
class SoakResult:
    duration_s: float
    rss_start_mb: dict[str, float]
    rss_end_mb: dict[str, float]
    non_finite: list[str]
    plant: dict[str, str]
    error: str | None


def soak(controller: str, duration_s: float, tmp: Path, plant_priority: int | None = None,
         settle_s: float = 10.0) -> SoakResult:
    """The realtime suite for ``duration_s``, resident memory sampled every second; the plant's
    ``realtime_priority`` is ``plant_priority`` (None: its parameter file's)."""
    lease = lease_domain()
    start: dict[str, float] = {}
    end: dict[str, float] = {}
    seen_at: dict[str, float] = {}
    done = threading.Event()

    def sample() -> None:
        while not done.wait(1.0):
            now = time.monotonic()
            for name, pid in _children().items():
                rss = _rss_mb(pid)
                if rss is None:
                    continue
                seen_at.setdefault(name, now)
                if name not in start and now - seen_at[name] >= settle_s:
                    start[name] = rss
                if name in start:
                    end[name] = rss

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    bag = tmp / f'soak_{controller}'
    error = None
    try:
        overrides = {} if plant_priority is None else {
            'plant': {'realtime_priority': str(plant_priority)}}
        run(RunRequest(controller, 'realtime', duration_s, bag, overrides=overrides,
                       domain_id=lease.domain_id), processes=True)
    except Exception as exc:  # noqa: BLE001 - reported: a crashed node fails the run
        error = f'{type(exc).__name__}: {exc}'
    finally:
        done.set()
        sampler.join()
        lease.release()
    non_finite: list[str] = []
    plant: dict[str, str] = {}
    if bag.exists():
        data = read_bag(bag)
        non_finite = _non_finite(data)
        plant = dict(data.diagnostics.raw.get('fara_plant: loop', {}))
    return SoakResult(duration_s, start, end, non_finite, plant, error)


def report_soak(r: SoakResult) -> None:
    print(f'soak, realtime, 4 processes, {r.duration_s:g} s: resident memory (VmRSS, MB) 10 s '
          f'after each node appeared -> at the end (goal: growth <= {GOAL_SOAK_GROWTH_MB:g} MB):')
    worst = 0.0
    for name in NODE_NAMES:
        if name in r.rss_start_mb:
            a, b = r.rss_start_mb[name], r.rss_end_mb[name]
            worst = max(worst, b - a)
            print(f'  {name:<16} {a:7.1f} -> {b:7.1f}  ({b - a:+.1f})')
        else:
            print(f'  {name:<16} not sampled')
    print(f'  growth: {_verdict(worst <= GOAL_SOAK_GROWTH_MB)}; non-finite in the bag: '
          f'{", ".join(r.non_finite) or "none"}; crash: {r.error or "none"}')
    keys = ('steps', 'stretches', 'stretched_s', 'max_late_ms', 'timeouts', 'non_finite_states',
            'loop')
    print('  plant at the end: ' + ', '.join(f'{k} {r.plant.get(k, "?")}' for k in keys))
