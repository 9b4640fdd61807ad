"""The recorder's declared parameters and the topics it records (no ROS import)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from fara_common.contract import LATCHED, RECORDED, TOPIC_TYPES
from fara_common.errors import DomainError
from fara_common.parameters import ParamSpec, build, check_fields, param, reject_unknown, specs

MAX_TOPICS = 64
"""Most topics one recorder records (the suite has 8)."""
LATCHED_TOPICS = frozenset(t.name for t in RECORDED if t.qos == LATCHED)
"""Topics published transient local (docs/interfaces.md)."""
HOLD_SETTLE_S = 0.5
"""``joint_states_last``: how long every other subscription must have had its publisher before
/joint_states is subscribed (s). The recorder sees a publisher when it discovers the writer;
the writer sends to the recorder only once it has discovered the recorder's reader, on its own
schedule, which the recorder cannot see (a controller that had not yet seen the recorder's
/reference reader lost the bag its first 45 references, found as a flaky test with four
processes). The margin makes that unlikely, not impossible: ``fara run`` still refuses a
lockstep bag with a step missing (:mod:`fara_analysis.integrity`)."""


def topic_type(entry: str) -> tuple[str, str]:
    """``'/joint_states'`` -> (name, type of docs/interfaces.md); ``'/x:pkg/msg/T'`` -> (/x, T)."""
    name, sep, msgtype = entry.partition(':')
    name = name.strip()
    if not name.startswith('/') or len(name) < 2:
        raise DomainError(f'topics: {entry!r} is not an absolute topic name like /joint_states')
    if sep:
        msgtype = msgtype.strip()
        parts = msgtype.split('/')
        if len(parts) != 3 or parts[1] != 'msg' or not all(parts):
            raise DomainError(f'topics: {entry!r}: the type must look like pkg/msg/Type')
        return name, msgtype
    if name not in TOPIC_TYPES:
        raise DomainError(f'topics: {name} is not a topic of docs/interfaces.md; give its type '
                          f'as {name}:pkg/msg/Type')
    return name, TOPIC_TYPES[name]


@dataclass(frozen=True)
class RecorderConfig:
    """Parameters of ``fara_recorder`` (all read-only: they fix the bag at start-up)."""

    bag_path: str = param(
        '', 'output bag directory (rosbag2, MCAP storage); required, must not exist yet',
        read_only=True)
    topics: list[str] = param(
        list(TOPIC_TYPES), "topics to record: the suite's (types of docs/interfaces.md) or "
        'NAME:pkg/msg/Type', length=(1, MAX_TOPICS), read_only=True)
    log_time: str = param(
        'receive', 'log time of each message: receive = system clock when the recorder takes '
        'it; clock = node clock in the callback (sim time with use_sim_time: it moves with '
        '/clock, every clock_period_s of the plant; fara run sets that to dt_s then)',
        choices=('receive', 'clock'), read_only=True)
    compression: str = param('none', 'MCAP chunk compression', choices=('none', 'zstd'),
                             read_only=True)
    queue_depth: int = param(
        10000, 'history depth of each subscription: messages held while the writer catches up '
        '(0 = keep all)', low=0, high=1_000_000, read_only=True)
    flush_period_s: float = param(
        1.0, 'the open MCAP chunk is written out at least this often, bounding what a killed '
        'recorder loses (0: only when it reaches 1 MiB)', unit='s', low=0.0, high=3600.0,
        read_only=True)
    joint_states_last: bool = param(
        False, "subscribe /joint_states only once every other recorded topic of the suite has "
        f"had a matched publisher for {HOLD_SETTLE_S:g} s (fara run sets it in lockstep: the "
        "plant's step 0 waits for this subscription, so no topic loses its start; the wait is "
        "for the publishers' own discovery of the recorder)", read_only=True)

    def __post_init__(self) -> None:
        check_fields(self)
        if not self.bag_path.strip():
            raise DomainError('bag_path is required: the output bag directory, e.g. '
                              '-p bag_path:=runs/proposed')
        names = [topic_type(e)[0] for e in self.topics]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise DomainError(f'topics: {", ".join(dup)} listed more than once')

    def topic_types(self) -> dict[str, str]:
        """``{topic: type}`` of the topics to record."""
        return dict(topic_type(e) for e in self.topics)


def recorder_specs() -> list[ParamSpec]:
    """Every parameter of the recorder."""
    return specs(RecorderConfig)


def recorder_config(values: Mapping[str, Any]) -> RecorderConfig:
    """Validated :class:`RecorderConfig` from flat parameter values (DomainError if invalid)."""
    reject_unknown(values, recorder_specs(), 'recorder')
    return build(RecorderConfig, values)
