"""After a run, before it reports success: is its bag one complete run of this one system?

:func:`verify` applies :func:`fara_analysis.integrity.bag_problems` (the checks
``fara analyze`` flags a bag on) to the bag the run has just closed, with the plant's own
counters, and raises RunError naming every problem: ``fara run`` exits 2 with that line
instead of reporting success. The line names the cause it can tell: a recorder that stood
still in a realtime run (it missed states; the publishers it lost meanwhile matched it again,
which alone would look like a publisher that came and went) is not "another system".
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from fara_bringup.bringup.request import RunError, RunRequest, control_period_s, recorded_topics


def verify(req: RunRequest, plant: Mapping[str, str] | None = None,
           times: tuple[float, float] | None = None) -> None:
    """Raise RunError if the bag of ``req`` is not one complete run of one system; ``plant``:
    the plant's last status (its counters: foreign command publishers, timeouts; in one
    process also its stretched time);
    ``times``: (simulated s, wall s) the run measured (realtime: its real-time factor must be
    at least ``req.min_real_time_factor``)."""
    from fara_analysis.integrity import (
        CAME_AND_WENT,
        RECORDER_STOOD_STILL,
        bag_identity_problems,
        bag_problems,
        slow_realtime,
    )

    if req.bag is None:
        return
    identity = bag_identity_problems(req.bag, plant)
    dt_ns = round(control_period_s(req) * 1e9)
    steps = -(-round(req.duration_s * 1e9) // dt_ns)  # the lockstep plant stops at t >= duration
    found = bag_problems(req.bag, req.mode, dt_ns, steps if req.lockstep else None,
                         set(recorded_topics(req)), plant)
    if not req.lockstep and times is not None:
        stretched = (plant or {}).get('stretched_s')
        try:
            given_up = float(stretched) if stretched is not None else None
        except ValueError:
            given_up = None
        slow = slow_realtime(*times, req.min_real_time_factor, given_up)
        if slow is not None:
            found.append(slow + ('; a lower --min-real-time-factor accepts it' if
                                 req.min_real_time_factor > 0 else ''))
    missing = f'the bag {req.bag} misses part of the {req.mode} run: {"; ".join(found)}'
    if identity and all(CAME_AND_WENT in p for p in identity) and any(
            RECORDER_STOOD_STILL in p for p in found):
        # the publishers the recorder lost while it stood still matched it again: the cause
        # is the recorder, not a second system
        raise RunError(f'{missing}; and {"; ".join(identity)}: publishers match a recorder '
                       'again when it goes on after standing still')
    if identity:
        also = f'; it also misses part of the run: {"; ".join(found)}' if found else ''
        raise RunError(f'the bag {req.bag} is not one run of one system: {"; ".join(identity)} '
                       '(another system on this ROS domain? use --isolated or another '
                       f'ROS_DOMAIN_ID){also}')
    if found:
        raise RunError(missing)


def bag_message_counts(bag: Path) -> dict[str, int]:
    """Messages per topic of a closed bag (its ``metadata.yaml``, read by rosbags)."""
    from rosbags.rosbag2 import Reader

    counts: dict[str, int] = {}
    with Reader(bag) as reader:
        for conn in reader.connections:
            counts[conn.topic] = counts.get(conn.topic, 0) + conn.msgcount
    return counts
