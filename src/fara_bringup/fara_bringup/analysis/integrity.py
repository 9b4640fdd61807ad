"""Is a bag one run of one system? The checks ``fara analyze`` flags and ``fara run`` fails on.

A bag mixes systems (two ``fara run`` on one ROS domain, a second plant or controller) or runs
(a replayed bag, a restarted plant) when

- a topic the contract gives one publisher (the plant's and the observer's) had more than one
  distinct publisher on the ROS graph during the recording (``fara.publishers``, the publishers
  the recorder saw, node name and gid), or a topic several nodes may publish (``/diagnostics``,
  the controller's command and ``/reference``: standby controllers of other laws) had two
  publishers with the same node name (two systems: two ``fara_controller``);
- stamps go backwards in arrival (log time) order on ``/joint_states``, ``/reference``,
  ``/disturbance_estimate``, ``/disturbance_truth`` or ``/clock`` (one system's stamps only
  grow; the lockstep plant may repeat a stamp after a timeout, which is not flagged);
- ``/robot_description`` was received more than once (one plant publishes it once, transient
  local).

A lockstep bag is also incomplete (:func:`lockstep_gaps`, ``fara run`` fails on it) when a
stamped loop topic (``/joint_states``, ``/disturbance_estimate``, ``/reference``) lacks the stamp
of a step 0..N, or ``/effort_controller/commands`` holds fewer than N commands (one per state
0..N-1): the start of the run was lost (a subscription matched after step 0 went out).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Collection, Mapping
import json
from pathlib import Path
import struct

from fara_bringup.analysis.bag import RunData, read_bag
from fara_bringup.analysis.bag_io import bag_summary
from fara_bringup.analysis.topics import (
    BACKWARDS_KEY,
    COMMAND_TOPIC,
    PUBLISHERS_KEY,
    SINGLE_PUBLISHER_TOPICS,
    TOPIC_TYPES,
)

_STAMP = struct.Struct('<iI').unpack_from


def problems(run: RunData) -> list[str]:
    """What makes ``run`` more than one run of one system (empty if nothing)."""
    backwards = {series.topic: series.backwards_stamps
                 for series in (run.joint_states, run.reference, run.estimate, run.truth)
                 if series is not None}
    backwards['/clock'] = run.clock_backwards
    publishers = {t: [node for node, _ in pubs] for t, pubs in (run.publishers or {}).items()}
    return _problems(publishers, backwards, run.message_counts.get('/robot_description', 0))


def _problems(publishers: Mapping[str, list[str]], backwards: Mapping[str, int],
              n_description: int) -> list[str]:
    out: list[str] = []
    for topic, nodes in sorted(publishers.items()):
        if topic in SINGLE_PUBLISHER_TOPICS and len(nodes) > 1:
            out.append(f'{topic} had {len(nodes)} publishers ({", ".join(nodes)})')
        elif topic in TOPIC_TYPES:
            twice = sorted(n for n, c in Counter(nodes).items()
                           if c > 1 and '_NODE_NAME_UNKNOWN_' not in n)
            if twice:
                out.append(f'{topic} had two publishers named {", ".join(twice)}')
    for topic in ('/joint_states', '/reference', '/disturbance_estimate', '/disturbance_truth',
                  '/clock'):
        if backwards.get(topic):
            out.append(f'{topic}: {backwards[topic]} stamps go backwards in arrival order')
    if n_description > 1:
        out.append(f'/robot_description received {n_description} times (one plant publishes it '
                   'once)')
    return out


def bag_problems(path: str | Path) -> list[str]:
    """:func:`problems` of the bag at ``path``: from its metadata alone when the recorder wrote
    what it saw (``fara.publishers``, ``fara.stamps_backwards``: ``fara run`` checks its bag in
    milliseconds), else from :func:`~fara_bringup.analysis.bag.read_bag` (BagError if it cannot
    be read)."""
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
            return _problems(pubs, backwards, counts.get('/robot_description', 0))
    return problems(read_bag(path))


LOCKSTEP_STAMPED = ('/joint_states', '/disturbance_estimate', '/reference')
"""Loop topics that carry the stamp of every lockstep step 0..N (one message per state)."""


def lockstep_gaps(path: str | Path, steps: int, dt_ns: int,
                  topics: Collection[str] = (*LOCKSTEP_STAMPED, COMMAND_TOPIC)) -> list[str]:
    """What a lockstep bag of ``steps`` steps of ``dt_ns`` misses among ``topics``: a stamp
    k * dt_ns (k = 0..steps) absent from a stamped loop topic, or fewer than ``steps`` commands
    (empty if complete). Reads only the stamps (bytes 4..12 of the CDR, no deserialization)."""
    from rosbags.rosbag2 import Reader

    stamped = [t for t in LOCKSTEP_STAMPED if t in topics]
    seen: dict[str, set[int]] = {t: set() for t in stamped}
    commands = 0
    with Reader(Path(path)) as reader:
        conns = [c for c in reader.connections if c.topic in seen or c.topic == COMMAND_TOPIC]
        for conn, _, data in reader.messages(connections=conns):
            if conn.topic == COMMAND_TOPIC:
                commands += 1
            elif len(data) >= 12:
                sec, nsec = _STAMP(data, 4)
                seen[conn.topic].add(sec * 1_000_000_000 + nsec)
    out = []
    expected = range(0, (steps + 1) * dt_ns, dt_ns)
    for topic in stamped:
        missing = [k for k, ns in enumerate(expected) if ns not in seen[topic]]
        if missing:
            out.append(f'{topic}: {len(missing)} of the {steps + 1} steps missing (first: step '
                       f'{missing[0]}, t = {expected[missing[0]] / 1e9:.3f} s)')
    if COMMAND_TOPIC in topics and commands < steps:
        out.append(f'{COMMAND_TOPIC}: {commands} commands, the {steps} states 0..N-1 need '
                   f'{steps}')
    return out
