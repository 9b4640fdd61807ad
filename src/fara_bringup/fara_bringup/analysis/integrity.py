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
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

from fara_bringup.analysis.bag import RunData, read_bag
from fara_bringup.analysis.topics import SINGLE_PUBLISHER_TOPICS, TOPIC_TYPES


def problems(run: RunData) -> list[str]:
    """What makes ``run`` more than one run of one system (empty if nothing)."""
    out: list[str] = []
    for topic, pubs in sorted((run.publishers or {}).items()):
        nodes = [node for node, _ in pubs]
        if topic in SINGLE_PUBLISHER_TOPICS and len(pubs) > 1:
            out.append(f'{topic} had {len(pubs)} publishers ({", ".join(nodes)})')
        elif topic in TOPIC_TYPES:
            twice = sorted(n for n, c in Counter(nodes).items() if c > 1)
            if twice:
                out.append(f'{topic} had two publishers named {", ".join(twice)}')
    for series in (run.joint_states, run.reference, run.estimate, run.truth):
        if series is not None and series.backwards_stamps:
            out.append(f'{series.topic}: {series.backwards_stamps} stamps go backwards in '
                       'arrival order')
    if run.clock_backwards:
        out.append(f'/clock: {run.clock_backwards} stamps go backwards in arrival order')
    n_desc = run.message_counts.get('/robot_description', 0)
    if n_desc > 1:
        out.append(f'/robot_description received {n_desc} times (one plant publishes it once)')
    return out


def bag_problems(path: str | Path) -> list[str]:
    """:func:`problems` of the bag at ``path`` (BagError if it cannot be read)."""
    return problems(read_bag(path))
