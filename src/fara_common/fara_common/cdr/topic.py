"""Every message of one topic decoded at once: the stamps and float64 sequences of the
fixed-layout types (JointState, Float64MultiArray, Clock), vectorised.

The messages of a topic share one layout (same joint names, same sequence lengths), so the
numbers sit at the same offsets in every message. For the first message of each layout:

1. the walker of its type (the one the nodes parse with) finds its
   :class:`~fara_common.cdr.wire.Layout`;
2. every message of the same length, byte order and structural bytes (``Layout.head``: all but
   padding, stamp and values) has that layout; the numbers of all of them are read at once, one
   NumPy operation per field over the messages as rows of bytes (:mod:`fara_common.cdr.rows`);
3. the first message is also decoded by ``reference``, an independent deserializer (the
   analysis passes ``rosbags``' typestore), and the two readings must agree bit for bit, or the
   whole layout is skipped.

Trailing bytes after the last field (Fast DDS leaves some after a message that ends in an empty
sequence) are ignored and counted. Messages the walker does not take, or of a layout the
reference disagrees with, are skipped and summarised in the warnings; beyond
:data:`MAX_TEMPLATES` layouts of one length, messages are decoded one by one. No per-message
object is kept.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from typing import Any, NamedTuple

import numpy as np

from fara_common import JOINT_NAMES
from fara_common.cdr import clock, joint_state, multi_array
from fara_common.cdr.rows import read_floats, read_times
from fara_common.cdr.wire import Layout
from fara_common.mathutil import FloatArray
from fara_common.units import to_ns

IntArray = np.ndarray
MAX_TEMPLATES = 8
"""Layouts per message length decoded vectorised; messages beyond that are decoded singly."""

Reference = Callable[[bytes, str], Any]
"""An independent deserializer: ``reference(data, msgtype)`` gives the message as an object
with the ROS field names (``header.stamp.sec``, ``position``...), or raises (its message is
the reason the message is skipped)."""


class MessageSpec(NamedTuple):
    layout: Callable[[bytes], Layout | None]
    """The walker of the type."""
    stamp: tuple[str, ...] | None
    """Attribute path of the builtin_interfaces/Time stamp, or None."""
    floats: tuple[str, ...]
    """The float64 sequences, in declaration order (``Layout.fields``)."""


SPECS: dict[str, MessageSpec] = {
    'sensor_msgs/msg/JointState': MessageSpec(joint_state.joint_state_layout,
                                              ('header', 'stamp'), joint_state.FIELDS),
    'std_msgs/msg/Float64MultiArray': MessageSpec(multi_array.multi_array_layout, None,
                                                  multi_array.FIELDS),
    'rosgraph_msgs/msg/Clock': MessageSpec(clock.clock_layout, ('clock',), clock.FIELDS),
}
"""The message types decoded vectorised."""


class Decoded(NamedTuple):
    ok: np.ndarray
    """Messages decoded."""
    stamp_ns: IntArray
    fields: list[FloatArray]
    """(K, 3) per float field, joints in the order joint1..3, NaN where not decoded or empty."""


def columns(layout: Layout, msgtype: str) -> list[list[int] | None] | str:
    """Per float field, the columns holding joint1..3 (None: field empty -> NaN), or the reason
    the layout cannot give them."""
    out: list[list[int] | None] = []
    if msgtype == 'sensor_msgs/msg/JointState':
        names = list(layout.names or ())
        if names[:3] == list(JOINT_NAMES):
            cols = [0, 1, 2]
        elif set(JOINT_NAMES) <= set(names):
            cols = [names.index(j) for j in JOINT_NAMES]
        else:
            return f'joint names {names} do not include {", ".join(JOINT_NAMES)}'
        for fname, (_, n) in zip(SPECS[msgtype].floats, layout.fields, strict=True):
            if n == 0:
                out.append(None)
            elif n != len(names):
                return f'{fname} has {n} values for {len(names)} joint names'
            else:
                out.append(cols)
    else:
        for _, n in layout.fields:
            if n != len(JOINT_NAMES):
                return f'{n} values, expected {len(JOINT_NAMES)} (one per joint)'
            out.append([0, 1, 2])
    return out


def _stamp_of(msg: Any, path: tuple[str, ...]) -> int:
    for attr in path:
        msg = getattr(msg, attr)
    return to_ns(msg.sec, msg.nanosec)


def check(data: bytes, layout: Layout, msgtype: str, reference: Reference) -> str | None:
    """Compare the reading of ``data`` at ``layout`` with ``reference``'s decoding of it, bit
    for bit (NaN payloads included): a reason to skip the layout, or None if they agree."""
    try:
        msg = reference(data, msgtype)
    except Exception as exc:  # noqa: BLE001 - each deserializer raises its own errors
        return str(exc) or type(exc).__name__
    spec = SPECS[msgtype]
    row = np.frombuffer(data, np.uint8)[None, :]
    if spec.stamp is not None and layout.stamp is not None and int(
            read_times(row, layout.stamp, layout.order)[0]) != _stamp_of(msg, spec.stamp):
        return 'decoded stamp disagrees with the reference deserializer'
    for name, (offset, n) in zip(spec.floats, layout.fields, strict=True):
        want = np.asarray(getattr(msg, name), dtype=np.float64)
        if read_floats(row, offset, n, layout.order)[0].tobytes() != want.tobytes():
            return 'decoded values disagree with the reference deserializer'
    return None


def _refusal(data: bytes, msgtype: str, reference: Reference) -> str:
    """Why the walker refused ``data``: the reference's error, if it fails too."""
    try:
        reference(data, msgtype)
    except Exception as exc:  # noqa: BLE001
        return str(exc) or type(exc).__name__
    return ('not the plain CDR the reader takes (another encapsulation, or a string of length '
            '0 or with a NUL inside)')


def structure(layout: Layout) -> tuple[IntArray, np.ndarray]:
    """The offsets of the bytes that fix ``layout`` (the encapsulation's first two bytes and
    ``Layout.head``) and their values."""
    offsets = [np.arange(2)] + [np.arange(at, at + len(text)) for at, text in layout.head]
    values = bytes([0, layout.order]) + b''.join(text for _, text in layout.head)
    return np.concatenate(offsets), np.frombuffer(values, np.uint8)


def decode_topic(topic: str, msgtype: str, datas: Sequence[bytes], warns: list[str],
                 reference: Reference) -> Decoded:
    """Decode the stamps and float fields of every message of one fixed-layout topic (see the
    module docstring); undecodable messages are skipped and summarised in ``warns``."""
    spec = SPECS[msgtype]
    nf = len(spec.floats)
    k_all = len(datas)
    ok = np.zeros(k_all, dtype=bool)
    stamps = np.zeros(k_all, dtype=np.int64)
    fields = [np.full((k_all, len(JOINT_NAMES)), np.nan) for _ in range(nf)]
    rejected: dict[str, list[int]] = {}
    trailing = 0

    def reject(reason: str, idx: Iterable[int]) -> None:
        rejected.setdefault(reason, []).extend(int(i) for i in idx)

    def fill(idx: IntArray, rows: np.ndarray, lay: Layout, cols: list[list[int] | None]) -> None:
        if lay.stamp is not None:
            stamps[idx] = read_times(rows, lay.stamp, lay.order)
        for f, ((offset, n), c) in enumerate(zip(lay.fields, cols, strict=True)):
            if c is not None:
                fields[f][idx] = read_floats(rows, offset, n, lay.order)[:, c]
        ok[idx] = True

    def template(data: bytes) -> tuple[Layout, list[list[int] | None]] | str:
        """The layout of ``data`` and its columns, checked against the reference; else the
        reason to skip it (and every message of its layout)."""
        lay = spec.layout(data)
        if lay is None:
            return _refusal(data, msgtype, reference)
        cols = columns(lay, msgtype)
        if isinstance(cols, str):
            return cols
        reason = check(data, lay, msgtype, reference)
        return reason if reason is not None else (lay, cols)

    lengths = np.fromiter(map(len, datas), dtype=np.int64, count=k_all)
    for length in np.unique(lengths):
        pending = np.flatnonzero(lengths == length)
        templates = 0
        while pending.size:
            if templates == MAX_TEMPLATES:  # too many layouts of one length: one by one
                for i in pending:
                    data = bytes(datas[i])
                    found = template(data)
                    if isinstance(found, str):
                        reject(found, [i])
                        continue
                    fill(np.array([i]), np.frombuffer(data, np.uint8)[None, :], *found)
                    trailing += found[0].end < length
                break
            templates += 1
            first = bytes(datas[pending[0]])
            lay = spec.layout(first)
            if lay is None:
                reject(_refusal(first, msgtype, reference), [pending[0]])
                pending = pending[1:]
                continue
            rows = np.frombuffer(b''.join([datas[i] for i in pending]), np.uint8)
            rows = rows.reshape(pending.size, int(length))
            at, want = structure(lay)
            same = np.all(rows[:, at] == want, axis=1)
            group, rows = pending[same], rows[same]
            found = template(first)
            if isinstance(found, str):
                reject(found, group)
            else:
                fill(group, rows, *found)
                if lay.end < length:
                    trailing += group.size
            pending = pending[~same]

    for reason, idx in rejected.items():
        warns.append(
            f'{topic}: skipped {len(idx)} of {k_all} messages that cannot be decoded as '
            f'{msgtype} ({reason}; first at message {min(idx)})'
        )
    if trailing:
        warns.append(
            f'{topic}: {trailing} messages carry bytes after their last field (rosbags rejects '
            'them as a size mismatch; Fast DDS pads messages ending in an empty sequence); '
            'decoded the fields and ignored the extra bytes'
        )
    return Decoded(ok, stamps, fields)
