"""Is a bag one complete run of one system? The checks ``fara analyze`` flags and ``fara run``
fails on (no NumPy-free shortcuts: the same functions serve both).

One system (:func:`identity_problems`)
    - a topic the contract gives one publisher (the plant's and the observer's) had more than
      one distinct publisher during the recording (``fara.publishers``: every publisher the
      recorder's subscriptions matched, node name and gid); a topic several nodes may publish
      (/diagnostics, the controller's command and /reference) had two publishers with the same
      node name (two systems: two ``fara_controller``);
    - a publisher on the command topic or /reference that is not a fara controller by name in
      the plant's namespace (``ros2 topic pub``, a teleop node, a ``/evil/fara_controller``),
      or one the graph never named;
    - a subscription matched more publishers than the graph named (``fara.matched_publishers``:
      a publisher came and went before the graph could name it);
    - stamps go backwards in arrival (log time) order on a JointState topic or /clock (one
      system's stamps only grow; the lockstep plant may repeat a stamp after a timeout, which
      is not flagged);
    - /robot_description was received more than once (one plant publishes it once);
    - the plant reported a publisher that is not a fara controller on its command topic
      (``foreign_command_publishers`` on /diagnostics), or dropped commands for one.

One complete run
    - the middleware reported no recorded sample lost (``fara.lost_messages``,
      :func:`lost_messages`);
    - lockstep (:func:`lockstep_gaps`), ``N`` steps of ``dt``: each stamped loop topic
      (/joint_states, /disturbance_estimate, /reference) carries exactly the stamps
      ``k dt, k = 0..N`` (none missing, none else), and the commands are as many as the
      references (one each per state acted on; a foreign command makes one more);
    - realtime (:func:`realtime_gaps`): /joint_states (stamps ``t_start + k dt``, contiguous
      even when the plant falls behind: it stretches simulated time) has no missing state
      between its first and last recorded one; its log times have no gap longer than
      :data:`MAX_STALL_S`; the controller answered (a /reference) at least every
      :data:`MAX_UNANSWERED_S` of states once it had started; the plant never fell back to its
      safe torque for want of a command after the first one; ``fara analyze`` also asks for a
      real-time factor (the span of the stamps over that of the log times) of at least
      :data:`MIN_REAL_TIME_FACTOR` (:func:`slow_realtime`; ``fara run`` judges its own
      measured factor against its ``--min-real-time-factor``).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Collection, Iterable, Mapping
import json
from pathlib import Path
from typing import Any

import numpy as np

from fara_common.cdr import stamp_ns
from fara_common.contract import (
    BACKWARDS_KEY,
    CLOCK,
    COMMANDS,
    ESTIMATE,
    JOINT_STATE_TOPICS,
    JOINT_STATES,
    LOCKSTEP,
    LOST_KEY,
    MATCHED_KEY,
    PLANT_NODE,
    PUBLISHERS_KEY,
    REALTIME,
    REFERENCE,
    ROBOT_DESCRIPTION,
    SINGLE_PUBLISHER_TOPICS,
    TOPIC_TYPES,
    is_controller_node,
    known,
    split_name,
)
from fara_common.units import WALL_STAMP_NS

MAX_STALL_S = 1.0
"""Realtime: the longest gap between two /joint_states log times a complete run may have (s):
a run in which the plant or the recorder stood still for longer is no realtime run."""
MAX_UNANSWERED_S = 0.1
"""Realtime: the longest stretch of consecutive states the controller may leave without a
/reference once it has started (s; the plant's default ``command_timeout_s``, after which it
falls back to its safe torque)."""
MIN_REAL_TIME_FACTOR = 0.9
"""Realtime: the least real-time factor (simulated s per wall s) of a complete run. A plant that
cannot keep its deadlines gives them up and simulates less time than the wall clock passes
(``stretched_s``); below this share the run is no realtime run (``fara run
--min-real-time-factor`` sets another for a run)."""
PLANT_STATUS = f'{PLANT_NODE}: loop'
COMMAND_TOPICS = frozenset({COMMANDS.name, REFERENCE.name})
"""Topics only a fara controller may publish."""
LOCKSTEP_STAMPED = (JOINT_STATES.name, ESTIMATE.name, REFERENCE.name)
"""Loop topics that carry the stamp of every lockstep step 0..N (one message per state)."""
CAME_AND_WENT = 'came and went before the graph could name it'
"""How :func:`identity_problems` says a subscription matched more publishers than were named."""
RECORDER_STOOD_STILL = 'the recorder stood still'
"""How :func:`realtime_gaps` says the recorder took nothing while the plant went on (the
publishers it lost meanwhile match it again when it goes on: :data:`CAME_AND_WENT` too)."""


def identity_problems(publishers: Mapping[str, Iterable[str]] | None,
                      matched: Mapping[str, int] | None, backwards: Mapping[str, int],
                      n_description: int, plant: Mapping[str, str] | None = None) -> list[str]:
    """What makes a bag more than one system's (see module docstring); empty if nothing."""
    out: list[str] = []
    named: dict[str, list[str]] = {t: list(nodes) for t, nodes in (publishers or {}).items()}
    plants = [n for n in named.get(JOINT_STATES.name, []) if known(n)]
    namespace = split_name(plants[0])[0] if plants else '/'  # the run's: the plant's
    for topic, nodes in sorted(named.items()):
        if topic in SINGLE_PUBLISHER_TOPICS and len(nodes) > 1:
            out.append(f'{topic} had {len(nodes)} publishers ({", ".join(nodes)})')
        elif topic in TOPIC_TYPES:
            twice = sorted(n for n, c in Counter(nodes).items() if c > 1 and known(n))
            if twice:
                out.append(f'{topic} had two publishers named {", ".join(twice)}')
        if topic in COMMAND_TOPICS:
            foreign = sorted({n for n in nodes
                              if known(n) and not is_controller_node(n, namespace)})
            if foreign:
                out.append(f'{topic} had publishers that are not fara controllers: '
                           f'{", ".join(foreign)}')
            unnamed = sum(1 for n in nodes if not known(n))
            if unnamed:
                out.append(f'{topic} had {unnamed} publisher(s) the graph never named')
    for topic, total in sorted((matched or {}).items()):
        listed = len(named.get(topic, ()))
        if total > listed:
            out.append(f'{topic}: {total} publishers matched the recorder, {listed} named (one '
                       f'{CAME_AND_WENT}, or one matched it again)')
    for topic in (*JOINT_STATE_TOPICS, CLOCK.name):
        if backwards.get(topic):
            out.append(f'{topic}: {backwards[topic]} stamps go backwards in arrival order')
    if n_description > 1:
        out.append(f'{ROBOT_DESCRIPTION.name} received {n_description} times (one plant '
                   'publishes it once)')
    out += plant_problems(plant or {})
    return out


def lost_messages(lost: Mapping[str, int] | None) -> list[str]:
    """Samples the middleware reported lost to the recorder (``fara.lost_messages``)."""
    return [f'{topic}: the middleware reported {n} messages lost to the recorder'
            for topic, n in sorted((lost or {}).items()) if n]


def plant_problems(plant: Mapping[str, str]) -> list[str]:
    """What the plant's last status values (its counters) say about who commanded it."""
    out = []
    foreign = _int(plant.get('foreign_command_publishers'))
    if foreign:
        out.append(f'the plant saw {foreign} publisher(s) on {COMMANDS.name} that are not fara '
                   'controllers')
    dropped = _int(plant.get('contested_commands'))
    if dropped:
        out.append(f'the plant dropped {dropped} commands while such a publisher was matched')
    return out


def _int(text: str | None) -> int:
    try:
        return int(text or 0)
    except ValueError:
        return 0


def lockstep_gaps(stamps: Mapping[str, np.ndarray], counts: Mapping[str, int], steps: int,
                  dt_ns: int) -> list[str]:
    """What a lockstep run of ``steps`` steps of ``dt_ns`` lacks or has too much of, given the
    stamps (ns) of its stamped loop topics that were recorded and the number of messages of
    the command topic and /reference (absent: not recorded); empty if complete."""
    expected = np.arange(steps + 1, dtype=np.int64) * dt_ns
    out = []
    for topic in LOCKSTEP_STAMPED:
        if topic not in stamps:
            continue
        got = np.unique(np.asarray(stamps[topic], dtype=np.int64))
        missing = np.setdiff1d(expected, got, assume_unique=True)
        extra = np.setdiff1d(got, expected, assume_unique=True)
        if missing.size:
            k = int(missing[0] // dt_ns)
            out.append(f'{topic}: {missing.size} of the {steps + 1} steps missing (first: step '
                       f'{k}, t = {missing[0] / 1e9:.3f} s)')
        if extra.size:
            out.append(f'{topic}: {extra.size} stamps that are no step of this run (first: t '
                       f'= {extra[0] / 1e9:.6f} s)')
    commands = counts.get(COMMANDS.name)
    if commands is not None:
        references = counts.get(REFERENCE.name)
        if references is not None:
            if commands != references:
                out.append(f'{COMMANDS.name}: {commands} commands for {references} references '
                           '(one each per state acted on)')
        elif commands < steps:
            out.append(f'{COMMANDS.name}: {commands} commands, the {steps} states 0..N-1 need '
                       f'{steps}')
    return out


def realtime_gaps(js_stamp: np.ndarray, js_log: np.ndarray, ref_stamp: np.ndarray | None,
                  dt_ns: int, plant: Mapping[str, str] | None = None,
                  est_stamp: np.ndarray | None = None) -> list[str]:
    """What a realtime run lost (see module docstring): ``js_stamp``/``js_log`` the stamps and
    log times (ns) of /joint_states, ``ref_stamp`` and ``est_stamp`` those of /reference and
    /disturbance_estimate (None: not recorded)."""
    out = []
    stamps = np.unique(np.asarray(js_stamp, dtype=np.int64))
    if stamps.size >= 2:
        steps = np.diff(stamps)
        lost = int(np.sum(np.maximum(steps // dt_ns - 1, 0)))
        if lost:
            i = int(np.argmax(steps))
            out.append(f'{JOINT_STATES.name}: {lost} states lost between the first and the last '
                       f'recorded (largest gap {steps[i] / 1e9:.3f} s, after t = '
                       f'{(stamps[i] - stamps[0]) / 1e9:.3f} s)')
    order = np.argsort(np.asarray(js_log, dtype=np.int64), kind='stable')
    logs = np.asarray(js_log, dtype=np.int64)[order]
    if logs.size >= 2:
        gaps = np.diff(logs)
        i = int(np.argmax(gaps))
        if gaps[i] > MAX_STALL_S * 1e9:
            # the stamps across the gap: a plant that stood still went on with the next state
            # (stamps contiguous), a recorder that stood still missed what the plant published
            arrived = np.asarray(js_stamp, dtype=np.int64)[order]
            skipped = int((arrived[i + 1] - arrived[i]) // dt_ns) - 1
            who = (f'{RECORDER_STOOD_STILL} (or lost its publishers) while the plant went on: '
                   f'{skipped} states of that time are not in the bag' if skipped > 0 else
                   'the plant stood still (its next state followed on)')
            out.append(f'{JOINT_STATES.name}: nothing recorded for {gaps[i] / 1e9:.3f} s (> '
                       f'{MAX_STALL_S:g} s): {who}')
    for answers, who, what in ((ref_stamp, 'the controller', REFERENCE.name),
                               (est_stamp, 'the observer', ESTIMATE.name)):
        if answers is None or not stamps.size:
            continue
        answered = np.isin(stamps, np.asarray(answers, dtype=np.int64))
        if answered.any():
            first = int(np.argmax(answered))
            run = _longest_false(answered[first:])
            if run * dt_ns > MAX_UNANSWERED_S * 1e9:
                out.append(f'{what}: {who} left {run} consecutive states '
                           f'({run * dt_ns / 1e9:.3f} s > {MAX_UNANSWERED_S:g} s) unanswered')
    if plant and _int(plant.get('timeouts')):
        out.append(f'the plant fell back to its safe torque {plant["timeouts"]} time(s): no '
                   'valid command for command_timeout_s')
    return out


def slow_realtime(sim_s: float, wall_s: float, min_factor: float,
                  stretched_s: float | None = None) -> str | None:
    """The problem of a realtime run that simulated ``sim_s`` in ``wall_s`` of wall time, if its
    real-time factor is below ``min_factor`` (None otherwise, or without wall time)."""
    if not wall_s > 0 or not min_factor > 0:
        return None
    factor = sim_s / wall_s
    if factor >= min_factor:
        return None
    gave = f', {stretched_s:.3f} s of deadlines given up' if stretched_s else ''
    return (f'real-time factor {factor:.2f} < {min_factor:g}: {sim_s:.3f} s simulated in '
            f'{wall_s:.3f} s of wall time{gave} (the plant could not keep its deadlines: too '
            'busy a machine for a realtime run)')


def bag_real_time_factor(js_stamp: np.ndarray, js_log: np.ndarray) -> tuple[float, float]:
    """(simulated s, wall s) of a realtime bag's /joint_states: the span of its stamps (the
    plant's ``t_start + k dt``) and of their log times (the recorder's wall clock)."""
    stamps = np.asarray(js_stamp, dtype=np.int64)
    logs = np.asarray(js_log, dtype=np.int64)
    if stamps.size < 2:
        return 0.0, 0.0
    return (float(stamps.max() - stamps.min()) / 1e9, float(logs.max() - logs.min()) / 1e9)


def _longest_false(flags: np.ndarray) -> int:
    """Length of the longest run of False in ``flags``."""
    if flags.all():
        return 0
    edges = np.flatnonzero(np.diff(np.concatenate(([1], flags.astype(np.int8), [1]))))
    return int(np.max(edges[1::2] - edges[::2]))


# --- on a bag as read for the analysis ----------------------------------------------------
def problems(run: Any) -> list[str]:
    """Every problem of :class:`~fara_analysis.bag.RunData` ``run`` (empty if it is one
    complete run of one system); the completeness checks as the plant's mode says."""
    out = run_identity_problems(run)
    plant = run.diagnostics.raw.get(PLANT_STATUS, {})
    out += lost_messages(_json((getattr(run, 'custom', {}) or {}).get(LOST_KEY)))
    js = run.joint_states
    dt_ns = _period_ns(js.stamp_ns)
    if dt_ns is None:
        return out
    if run.diagnostics.mode == LOCKSTEP:
        stamps = {s.topic: s.stamp_ns for s in (js, run.estimate, run.reference)
                  if s is not None}
        # N from the stamps on the grid of simulated time (a foreign wall-clock stamp, say
        # 1.8e18 ns, is one that is no step of the run, not a run of 1.8e15 steps)
        grid = js.stamp_ns[(js.stamp_ns < WALL_STAMP_NS) & (js.stamp_ns % dt_ns == 0)]
        steps = int(grid.max() // dt_ns) if grid.size else 0
        counts = {t: run.message_counts[t] for t in (COMMANDS.name, REFERENCE.name)
                  if t in run.message_counts}
        out += lockstep_gaps(stamps, counts, steps, dt_ns)
    elif run.diagnostics.mode == REALTIME:
        out += realtime_gaps(js.stamp_ns, js.log_time_ns,
                             None if run.reference is None else run.reference.stamp_ns, dt_ns,
                             plant, None if run.estimate is None else run.estimate.stamp_ns)
        if run.log_time_source != 'unknown':  # fara_recorder's: wall clock in realtime
            slow = slow_realtime(*bag_real_time_factor(js.stamp_ns, js.log_time_ns),
                                 MIN_REAL_TIME_FACTOR, run.diagnostics.stretched_s)
            if slow is not None:
                out.append(slow)
    return out


def run_identity_problems(run: Any) -> list[str]:
    """:func:`identity_problems` of a bag as read for the analysis."""
    backwards = {series.topic: series.backwards_stamps
                 for series in (run.joint_states, run.reference, run.estimate, run.truth)
                 if series is not None}
    backwards[CLOCK.name] = run.clock_backwards
    publishers = {t: [node for node, _ in pubs] for t, pubs in (run.publishers or {}).items()}
    custom = getattr(run, 'custom', {}) or {}
    return identity_problems(publishers, _json(custom.get(MATCHED_KEY)), backwards,
                             run.message_counts.get(ROBOT_DESCRIPTION.name, 0),
                             run.diagnostics.raw.get(PLANT_STATUS, {}))


def _period_ns(stamps: np.ndarray) -> int | None:
    """The most common interval between stamps (the control period), ns."""
    d = np.diff(np.unique(stamps))
    if d.size == 0:
        return None
    values, counts = np.unique(d, return_counts=True)
    return int(values[np.argmax(counts)])


def _json(text: str | None) -> dict[str, int] | None:
    if text is None:
        return None
    try:
        return {str(t): int(n) for t, n in json.loads(text).items()}
    except (ValueError, TypeError, AttributeError):
        return None


# --- on a bag fara run has just closed ------------------------------------------------------
def bag_identity_problems(path: str | Path, plant: Mapping[str, str] | None = None) -> list[str]:
    """:func:`identity_problems` of the bag at ``path``: from its metadata alone when the
    recorder wrote its account (``fara.publishers``, ``fara.stamps_backwards``: ``fara run``
    checks its bag in milliseconds), else from the messages (BagError if it cannot be read).
    ``plant``: the plant's counters as ``fara run`` saw them."""
    from fara_analysis.bag_io import bag_summary

    summary = bag_summary(Path(path)) if Path(path).is_dir() else None
    if summary is not None:
        custom, counts = summary
        try:
            pubs = {t: [str(p['node']) for p in v]
                    for t, v in json.loads(custom[PUBLISHERS_KEY]).items()}
            backwards = {str(t): int(n) for t, n in json.loads(custom[BACKWARDS_KEY]).items()}
        except (KeyError, ValueError, TypeError, AttributeError):
            pass
        else:
            return identity_problems(pubs, _json(custom.get(MATCHED_KEY)), backwards,
                                     counts.get(ROBOT_DESCRIPTION.name, 0), plant)
    from fara_analysis.bag import read_bag

    found = run_identity_problems(read_bag(path)) + plant_problems(plant or {})
    return list(dict.fromkeys(found))


def bag_problems(path: str | Path, mode: str, dt_ns: int, steps: int | None,
                 topics: Collection[str], plant: Mapping[str, str] | None = None) -> list[str]:
    """Is the bag ``fara run`` made one complete run (the identity is
    :func:`bag_identity_problems`'s)? :func:`lost_messages` from its metadata, and
    :func:`lockstep_gaps` (``steps``: the run's N) or :func:`realtime_gaps` from its stamps,
    read without deserializing (:func:`fara_common.cdr.stamp_ns`) for the loop ``topics`` it
    recorded."""
    from rosbags.rosbag2 import Reader

    from fara_analysis.bag_io import bag_summary

    summary = bag_summary(Path(path)) if Path(path).is_dir() else None
    out = lost_messages(_json(summary[0].get(LOST_KEY)) if summary else None)
    wanted = [t for t in LOCKSTEP_STAMPED if t in topics]
    stamps: dict[str, list[int]] = {t: [] for t in wanted}
    logs: list[int] = []
    commands = 0
    with Reader(Path(path)) as reader:
        conns = [c for c in reader.connections if c.topic in stamps or c.topic == COMMANDS.name]
        for conn, log_ns, data in reader.messages(connections=conns):
            if conn.topic == COMMANDS.name:
                commands += 1
            elif (ns := stamp_ns(data)) is not None:
                stamps[conn.topic].append(ns)
                if conn.topic == JOINT_STATES.name:
                    logs.append(log_ns)
    arrays = {t: np.asarray(v, dtype=np.int64) for t, v in stamps.items()}
    if mode == LOCKSTEP and steps is not None:
        found = {COMMANDS.name: commands, REFERENCE.name: len(stamps.get(REFERENCE.name, []))}
        out += lockstep_gaps(arrays, {t: n for t, n in found.items() if t in topics}, steps,
                             dt_ns)
    elif mode == REALTIME and JOINT_STATES.name in arrays:
        out += realtime_gaps(arrays[JOINT_STATES.name], np.asarray(logs, dtype=np.int64),
                             arrays.get(REFERENCE.name), dt_ns, plant, arrays.get(ESTIMATE.name))
    return out


__all__ = ['CAME_AND_WENT', 'LOCKSTEP_STAMPED', 'MAX_STALL_S', 'MAX_UNANSWERED_S',
           'MIN_REAL_TIME_FACTOR', 'RECORDER_STOOD_STILL', 'bag_identity_problems',
           'bag_problems', 'bag_real_time_factor', 'identity_problems', 'lockstep_gaps',
           'lost_messages', 'plant_problems', 'problems', 'realtime_gaps', 'slow_realtime']
