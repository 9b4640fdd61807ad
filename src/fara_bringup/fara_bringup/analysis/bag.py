"""The suite's rosbag2 bags (MCAP storage) as NumPy arrays: :func:`read_bag` and
:func:`write_run_bag`.

Reading
-------
:func:`read_bag` takes a bag directory (``metadata.yaml`` + ``*.mcap``) or a bare ``.mcap`` file.
It collects the serialized messages of the suite's topics (docs/interfaces.md) per topic with
:mod:`rosbags` and decodes each topic in one vectorised pass: the messages of a topic share one
CDR layout (same joint names, same sequence lengths), so one message is walked to find the byte
offsets of the stamp and of the float64 sequences, every message of that layout is checked to
carry the same non-numeric bytes, and the numbers are read for all of them at once with
:func:`numpy.frombuffer`. The walked message is also decoded by the ``rosbags`` typestore
(``Stores.ROS2_JAZZY``) and the two results are compared, so the fast path never silently
disagrees with the reference deserializer. Messages of another layout are decoded one by one.
No per-message object is kept.

A bag cut short (the recorder was killed: no ``metadata.yaml``, or an MCAP without its summary
and footer) still yields every complete message it holds, read with the ``mcap`` stream reader
when ``rosbags`` refuses the file; :attr:`RunData.warnings` says so. Input that is not a bag
raises :class:`~fara_bringup.errors.BagError` with one clear message.

Times
-----
``t_s`` are the header stamps (the simulated ``/clock`` time in lockstep, the wall time in
realtime) in s. Stamps of a simulated run start near 0 and are used as they are; wall-clock
stamps (after 1970-01-12) are shifted so that the first ``/joint_states`` stamp is 0
(:attr:`RunData.time_origin_ns`). ``log_time_ns`` are the bag's log times (ns): for bags of
``fara_recorder`` the middleware's reception time on the system clock, or the recorder's node
clock, as ``metadata.yaml`` custom data ``fara.log_time`` records
(:attr:`RunData.log_time_source`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
import struct
from typing import Any, NamedTuple

import numpy as np

from fara_bringup.errors import BagError
from fara_common import JOINT_NAMES
from fara_common.mathutil import FloatArray

TOPIC_TYPES: dict[str, str] = {
    '/joint_states': 'sensor_msgs/msg/JointState',
    '/effort_controller/commands': 'std_msgs/msg/Float64MultiArray',
    '/disturbance_estimate': 'sensor_msgs/msg/JointState',
    '/disturbance_truth': 'sensor_msgs/msg/JointState',
    '/reference': 'sensor_msgs/msg/JointState',
    '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
    '/robot_description': 'std_msgs/msg/String',
    '/clock': 'rosgraph_msgs/msg/Clock',
}
"""The suite's topics and their types (docs/interfaces.md), in the contract's order."""

JOINT_STATE_TOPICS = ('/joint_states', '/reference', '/disturbance_estimate', '/disturbance_truth')
COMMAND_TOPIC = '/effort_controller/commands'
LOG_TIME_KEY = 'fara.log_time'
"""``custom_data`` key of ``metadata.yaml`` with the recorder's log-time source."""

MCAP_MAGIC = b'\x89MCAP0\r\n'
_WALL_CLOCK_NS = 10**15
"""Stamps at or above this (about 11.6 days after the epoch) are taken as wall-clock time."""
_MAX_TEMPLATES = 8
"""Layouts per message length decoded vectorised; messages beyond that are decoded singly."""

IntArray = np.ndarray


# --- results -------------------------------------------------------------------------------
@dataclass(frozen=True)
class JointSeries:
    """One ``sensor_msgs/JointState`` topic, sorted by stamp, one row per distinct stamp."""

    topic: str
    stamp_ns: IntArray
    """Header stamps (ns), strictly increasing."""
    t_s: FloatArray
    """Header stamps in s, relative to :attr:`RunData.time_origin_ns`."""
    log_time_ns: IntArray
    """Log time of each message in the bag (ns)."""
    position: FloatArray
    """(K, 3), joints in the order joint1..3 (NaN where a message had no positions)."""
    velocity: FloatArray
    effort: FloatArray

    def __len__(self) -> int:
        return int(self.stamp_ns.size)


@dataclass(frozen=True)
class CommandSeries:
    """``/effort_controller/commands``: torques in arrival (log time) order; no stamp."""

    log_time_ns: IntArray
    tau_nm: FloatArray
    """(K, 3) torques (N m)."""

    def __len__(self) -> int:
        return int(self.log_time_ns.size)


@dataclass(frozen=True)
class Diagnostics:
    """Last values seen on ``/diagnostics`` (the counters are cumulative, so the last message
    holds the run's totals up to 100 ms before its end)."""

    controller: str | None = None
    steps: int | None = None
    """Control steps the controller counted (its own ``steps``; the plant reports its own)."""
    guard_active_steps: tuple[int, ...] | None = None
    saturated_steps: tuple[int, ...] | None = None
    non_finite_steps: int | None = None
    rejected_commands: int | None = None
    timeouts: int | None = None
    mode: str | None = None
    raw: Mapping[str, Mapping[str, str]] = field(default_factory=dict)
    """Last key/values of every status, by status name."""


@dataclass(frozen=True)
class RunData:
    """Everything :func:`read_bag` found in one bag."""

    path: Path
    joint_states: JointSeries
    reference: JointSeries | None
    estimate: JointSeries | None
    """``/disturbance_estimate``: effort = psi_hat (N m)."""
    truth: JointSeries | None
    """``/disturbance_truth``: effort = psi (N m)."""
    commands: CommandSeries | None
    clock_ns: IntArray | None
    diagnostics: Diagnostics
    robot_description: str | None
    message_counts: Mapping[str, int]
    """Messages per topic in the bag (including any that could not be decoded)."""
    time_origin_ns: int
    log_time_source: str
    """``receive``, ``clock`` (see ``fara_recorder``) or ``unknown``."""
    warnings: tuple[str, ...] = ()

    # the arrays of the contract, by their names in the paper
    @property
    def t_s(self) -> FloatArray:
        return self.joint_states.t_s

    @property
    def q(self) -> FloatArray:
        return self.joint_states.position

    @property
    def qd(self) -> FloatArray:
        return self.joint_states.velocity

    @property
    def effort(self) -> FloatArray:
        """Torque applied by the plant over [t_(k-1), t_k] (N m)."""
        return self.joint_states.effort

    @property
    def controller(self) -> str | None:
        """Control law named on ``/diagnostics``, if recorded."""
        return self.diagnostics.controller

    @property
    def name(self) -> str:
        """Short name of the bag (its directory or file stem)."""
        p = self.path
        return p.stem if p.suffix == '.mcap' else p.name


def align(a: JointSeries, b: JointSeries) -> tuple[IntArray, IntArray]:
    """Indices ``(ia, ib)`` of the samples of ``a`` and ``b`` with equal stamps (step k of the
    contract: every message of step k carries the stamp of ``/joint_states`` k)."""
    _, ia, ib = np.intersect1d(a.stamp_ns, b.stamp_ns, assume_unique=True, return_indices=True)
    return ia, ib


# --- CDR layout walking --------------------------------------------------------------------
class _CdrError(ValueError):
    """A message does not have the layout its type requires."""


class _Layout(NamedTuple):
    stamp: int | None
    """Byte offset of header.stamp (sec int32, nanosec uint32), or None."""
    fields: tuple[tuple[int, int], ...]
    """(byte offset, count) of each float64 sequence."""
    end: int
    """Offset just after the last field (less than the length: trailing bytes)."""
    names: tuple[str, ...] | None


_U32 = struct.Struct('<I').unpack_from


def _u32(buf: bytes, pos: int) -> int:
    if pos + 4 > len(buf):
        raise _CdrError(f'message of {len(buf)} bytes ends inside a field at byte {pos}')
    return _U32(buf, pos)[0]


def _align(pos: int, n: int) -> int:
    """CDR alignment, relative to the end of the 4-byte encapsulation header."""
    return pos + (-(pos - 4)) % n


def _string(buf: bytes, pos: int) -> tuple[int, bytes]:
    pos = _align(pos, 4)
    n = _u32(buf, pos)
    end = pos + 4 + n
    if end > len(buf):
        raise _CdrError(f'string of {n} bytes at byte {pos} runs past the end ({len(buf)} bytes)')
    return end, buf[pos + 4:end - 1] if n else b''


def _f64_seq(buf: bytes, pos: int) -> tuple[int, int, int]:
    pos = _align(pos, 4)
    n = _u32(buf, pos)
    pos += 4
    if n:
        pos = _align(pos, 8)
    end = pos + 8 * n
    if end > len(buf):
        raise _CdrError(f'sequence of {n} float64 at byte {pos} runs past the end '
                        f'({len(buf)} bytes)')
    return pos, n, end


def _check_encapsulation(buf: bytes, minimum: int) -> None:
    if len(buf) < minimum:
        raise _CdrError(f'message of {len(buf)} bytes is too short')
    if buf[0] != 0 or buf[1] != 1:
        raise _CdrError('not little-endian CDR')


def _layout_joint_state(buf: bytes) -> _Layout:
    _check_encapsulation(buf, 24)
    pos, _ = _string(buf, 12)  # header.frame_id
    pos = _align(pos, 4)
    n = _u32(buf, pos)
    pos += 4
    if 4 * n > len(buf) - pos:
        raise _CdrError(f'{n} joint names cannot fit in {len(buf)} bytes')
    names = []
    for _ in range(n):
        pos, s = _string(buf, pos)
        names.append(s.decode('utf-8', 'replace'))
    fields = []
    for _ in range(3):
        off, k, pos = _f64_seq(buf, pos)
        fields.append((off, k))
    return _Layout(4, tuple(fields), pos, tuple(names))


def _layout_multiarray(buf: bytes) -> _Layout:
    _check_encapsulation(buf, 16)
    pos = 4
    ndim = _u32(buf, pos)
    pos += 4
    if 12 * ndim > len(buf) - pos:
        raise _CdrError(f'{ndim} layout dimensions cannot fit in {len(buf)} bytes')
    for _ in range(ndim):
        pos, _ = _string(buf, pos)  # label
        pos = _align(pos, 4)
        _u32(buf, pos + 4)  # size, stride
        pos += 8
    pos = _align(pos, 4)
    _u32(buf, pos)  # data_offset
    off, k, pos = _f64_seq(buf, pos + 4)
    return _Layout(None, ((off, k),), pos, None)


def _layout_clock(buf: bytes) -> _Layout:
    _check_encapsulation(buf, 12)
    return _Layout(4, (), 12, None)


_LAYOUTS: dict[str, Callable[[bytes], _Layout]] = {
    'sensor_msgs/msg/JointState': _layout_joint_state,
    'std_msgs/msg/Float64MultiArray': _layout_multiarray,
    'rosgraph_msgs/msg/Clock': _layout_clock,
}
_FIELD_NAMES: dict[str, tuple[str, ...]] = {
    'sensor_msgs/msg/JointState': ('position', 'velocity', 'effort'),
    'std_msgs/msg/Float64MultiArray': ('data',),
    'rosgraph_msgs/msg/Clock': (),
}


def _typestore() -> Any:
    from rosbags.typesys import Stores, get_typestore

    global _TYPESTORE
    if _TYPESTORE is None:
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


_TYPESTORE: Any = None


def _columns(layout: _Layout, msgtype: str) -> list[list[int] | None]:
    """Per float field, the columns holding joint1..3 (None: field empty -> NaN)."""
    out: list[list[int] | None] = []
    if msgtype == 'sensor_msgs/msg/JointState':
        names = list(layout.names or ())
        if names[:3] == list(JOINT_NAMES):
            cols = [0, 1, 2]
        elif set(JOINT_NAMES) <= set(names):
            cols = [names.index(j) for j in JOINT_NAMES]
        else:
            raise _CdrError(f'joint names {names} do not include {", ".join(JOINT_NAMES)}')
        for fname, (_, n) in zip(_FIELD_NAMES[msgtype], layout.fields, strict=False):
            if n == 0:
                out.append(None)
            elif n != len(names):
                raise _CdrError(f'{fname} has {n} values for {len(names)} joint names')
            else:
                out.append(cols)
    else:
        for _, n in layout.fields:
            if n != len(JOINT_NAMES):
                raise _CdrError(f'{n} values, expected {len(JOINT_NAMES)} (one per joint)')
            out.append([0, 1, 2])
    return out


def _reference_values(msg: Any, msgtype: str) -> tuple[int | None, list[FloatArray]]:
    """Stamp and float fields of a message decoded by rosbags (the cross-check)."""
    if msgtype == 'sensor_msgs/msg/JointState':
        st = msg.header.stamp
        return st.sec * 10**9 + st.nanosec, [np.asarray(getattr(msg, f), float) for f in
                                              _FIELD_NAMES[msgtype]]
    if msgtype == 'rosgraph_msgs/msg/Clock':
        return msg.clock.sec * 10**9 + msg.clock.nanosec, []
    return None, [np.asarray(msg.data, float)]


class _Decoded(NamedTuple):
    ok: np.ndarray
    stamp_ns: IntArray
    fields: list[FloatArray]


def _decode_topic(topic: str, msgtype: str, datas: Sequence[bytes], warns: list[str]) -> _Decoded:
    """Decode the stamps and float fields of every message of one fixed-layout topic."""
    layout_fn = _LAYOUTS[msgtype]
    nf = len(_FIELD_NAMES[msgtype])
    k_all = len(datas)
    ok = np.zeros(k_all, dtype=bool)
    stamps = np.zeros(k_all, dtype=np.int64)
    fields = [np.full((k_all, len(JOINT_NAMES)), np.nan) for _ in range(nf)]
    rejected: dict[str, list[int]] = {}
    trailing = 0
    ts = _typestore()

    def reject(reason: str, idx: Iterable[int]) -> None:
        rejected.setdefault(reason, []).extend(int(i) for i in idx)

    def fill(idx: IntArray, rows: np.ndarray, layout: _Layout,
             cols: list[list[int] | None]) -> None:
        if layout.stamp is not None:
            s = layout.stamp
            sec = np.ascontiguousarray(rows[:, s:s + 4]).view('<i4')[:, 0].astype(np.int64)
            nsec = np.ascontiguousarray(rows[:, s + 4:s + 8]).view('<u4')[:, 0].astype(np.int64)
            stamps[idx] = sec * 10**9 + nsec
        for f, ((off, n), c) in enumerate(zip(layout.fields, cols, strict=False)):
            if c is not None:
                vals = np.ascontiguousarray(rows[:, off:off + 8 * n]).view('<f8')
                fields[f][idx] = vals[:, c]
        ok[idx] = True

    def template_check(buf: bytes, layout: _Layout, cols: list[list[int] | None]) -> str | None:
        """Decode ``buf`` with rosbags and compare; returns a reason to reject or None."""
        try:
            msg = ts.deserialize_cdr(buf, msgtype)
        except Exception as exc:  # noqa: BLE001 - rosbags raises assorted errors
            if layout.end < len(buf):
                return None  # trailing bytes (Fast DDS): rosbags rejects the size, we don't
            return f'rosbags cannot deserialize it: {exc}'
        stamp, ref = _reference_values(msg, msgtype)
        row = np.frombuffer(buf, np.uint8)[None, :]
        got_stamp = None
        if layout.stamp is not None:
            s = layout.stamp
            got_stamp = (int(row[0, s:s + 4].view('<i4')[0]) * 10**9
                         + int(row[0, s + 4:s + 8].view('<u4')[0]))
        if stamp is not None and stamp != got_stamp:
            return 'decoded stamp disagrees with rosbags'
        for (off, n), r in zip(layout.fields, ref, strict=False):
            if not np.array_equal(row[0, off:off + 8 * n].view('<f8'), r, equal_nan=True):
                return 'decoded values disagree with rosbags'
        return None

    lengths = np.fromiter(map(len, datas), dtype=np.int64, count=k_all)
    for length in np.unique(lengths):
        pending = np.flatnonzero(lengths == length)
        templates = 0
        while pending.size:
            if templates == _MAX_TEMPLATES:
                # too many layouts of one length: one by one
                for i in pending:
                    try:
                        lay = layout_fn(datas[i])
                        cols = _columns(lay, msgtype)
                    except _CdrError as exc:
                        reject(str(exc), [i])
                        continue
                    fill(np.array([i]), np.frombuffer(datas[i], np.uint8)[None, :], lay, cols)
                    trailing += lay.end < length
                break
            templates += 1
            first = datas[pending[0]]
            try:
                lay = layout_fn(first)
                cols = _columns(lay, msgtype)
            except _CdrError as exc:
                reason = str(exc)
                try:
                    ts.deserialize_cdr(first, msgtype)
                except Exception as rexc:  # noqa: BLE001
                    reason += f' (rosbags: {rexc})'
                reject(reason, [pending[0]])
                pending = pending[1:]
                continue
            rows = np.frombuffer(b''.join([datas[i] for i in pending]), np.uint8)
            rows = rows.reshape(pending.size, int(length))
            structural = np.ones(int(length), dtype=bool)
            if lay.stamp is not None:
                structural[lay.stamp:lay.stamp + 8] = False
            for off, n in lay.fields:
                structural[off:off + 8 * n] = False
            same = np.all(rows[:, structural] == rows[0, structural], axis=1)
            group, rows = pending[same], rows[same]
            reason = template_check(first, lay, cols)
            if reason is None:
                fill(group, rows, lay, cols)
                if lay.end < length:
                    trailing += group.size
            else:
                reject(reason, group)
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
    return _Decoded(ok, stamps, fields)


# --- opening bags --------------------------------------------------------------------------
class _Raw:
    """Serialized messages of one topic, in the order read."""

    __slots__ = ('msgtype', 'log_ns', 'data')

    def __init__(self, msgtype: str) -> None:
        self.msgtype = msgtype
        self.log_ns: list[int] = []
        self.data: list[bytes] = []


class _Source(NamedTuple):
    raw: dict[str, _Raw]
    custom: dict[str, str]


def _wanted_type(topic: str, msgtype: str, warns: list[str]) -> bool:
    want = TOPIC_TYPES.get(topic)
    if want is None:
        return False
    if msgtype != want:
        warns.append(f'{topic}: has type {msgtype}, expected {want}; ignored')
        return False
    return True


def _read_with_rosbags(path: Path, warns: list[str]) -> _Source:
    from rosbags.rosbag2 import Reader

    raw: dict[str, _Raw] = {}
    with Reader(path) as reader:
        conns = [c for c in reader.connections if _wanted_type(c.topic, c.msgtype, warns)]
        by_id: dict[int, tuple[Any, Any]] = {}
        for c in conns:
            r = raw.setdefault(c.topic, _Raw(c.msgtype))
            by_id[c.id] = (r.log_ns.append, r.data.append)
        if conns:
            for conn, t, data in reader.messages(connections=conns):
                app_t, app_d = by_id[conn.id]
                app_t(t)
                app_d(data)
        meta = getattr(reader.storage, 'metadata', None)
        custom = dict(getattr(meta, 'custom', None) or {})
    return _Source(raw, custom)


def _read_with_mcap_stream(path: Path, warns: list[str]) -> _Source:
    """Every complete message of an MCAP file up to where it is cut short (``mcap`` package)."""
    from mcap.exceptions import EndOfFile
    from mcap.records import Channel, Chunk, Message, Schema
    from mcap.stream_reader import StreamReader, breakup_chunk

    raw: dict[str, _Raw] = {}
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[Any, Any] | None] = {}
    count = 0
    error: Exception | None = None
    good_until = 0
    size = path.stat().st_size

    def on_record(rec: Any) -> None:
        nonlocal count
        if isinstance(rec, Schema):
            schemas[rec.id] = rec.name
        elif isinstance(rec, Channel):
            if rec.id in channels:
                return
            msgtype = schemas.get(rec.schema_id, '')
            if _wanted_type(rec.topic, msgtype, warns):
                r = raw.setdefault(rec.topic, _Raw(msgtype))
                channels[rec.id] = (r.log_ns.append, r.data.append)
            else:
                channels[rec.id] = None
        elif isinstance(rec, Message):
            target = channels.get(rec.channel_id)
            if target is not None:
                target[0](rec.log_time)
                target[1](rec.data)
                count += 1

    with path.open('rb') as f:
        reader = StreamReader(f, emit_chunks=True)
        try:
            for rec in reader.records:
                if isinstance(rec, Chunk):
                    for sub in breakup_chunk(rec):
                        on_record(sub)
                else:
                    on_record(rec)
                good_until = f.tell()
        except Exception as exc:  # noqa: BLE001 - EndOfFile, struct.error, decompression errors
            error = exc
    if error is not None:
        if not schemas and not channels:
            if isinstance(error, (EndOfFile, struct.error)):
                raise BagError(f'{path}: damaged MCAP: cut short at {size} bytes, before its '
                               'first complete record')
            raise BagError(f'{path}: damaged MCAP before its first complete record '
                           f'({type(error).__name__}: {error})')
        warns.append(
            f'{path.name}: MCAP cut short at {size} bytes (no summary/footer: the recorder was '
            f'killed?); read the {count} complete messages before byte {good_until} with the '
            'mcap stream reader, the rest is lost'
        )
    return _Source(raw, {})


def _read_file(path: Path, warns: list[str]) -> _Source:
    try:
        size = path.stat().st_size
        with path.open('rb') as f:
            head = f.read(8)
            f.seek(max(0, size - 8))
            tail = f.read(8)
    except OSError as exc:
        raise BagError(f'{path}: cannot read: {exc.strerror}') from exc
    if size == 0:
        raise BagError(f'{path}: empty file, not an MCAP bag')
    if head != MCAP_MAGIC:
        raise BagError(f'{path}: not an MCAP file (it does not start with the MCAP magic bytes)')
    if tail == MCAP_MAGIC and path.suffix == '.mcap':
        from rosbags.rosbag2 import ReaderError

        try:
            return _read_with_rosbags(path, warns)
        except (ReaderError, ValueError, KeyError) as exc:
            warns.append(f'{path.name}: rosbags cannot read it ({exc}); trying the mcap reader')
    elif tail != MCAP_MAGIC:
        pass  # cut short: the stream reader says so in its warning
    return _read_with_mcap_stream(path, warns)


def _merge(sources: Iterable[_Source]) -> _Source:
    out: dict[str, _Raw] = {}
    custom: dict[str, str] = {}
    for src in sources:
        custom.update(src.custom)
        for topic, r in src.raw.items():
            if topic not in out:
                out[topic] = r
            else:
                out[topic].log_ns.extend(r.log_ns)
                out[topic].data.extend(r.data)
    return _Source(out, custom)


def _open(path: Path, warns: list[str]) -> _Source:
    if not path.exists():
        raise BagError(f'{path}: no such file or directory')
    if not path.is_dir():
        return _read_file(path, warns)
    mcaps = sorted(path.glob('*.mcap'))
    if (path / 'metadata.yaml').is_file():
        from rosbags.rosbag2 import ReaderError

        try:
            return _read_with_rosbags(path, warns)
        except (ReaderError, FileNotFoundError, ValueError, KeyError) as exc:
            if not mcaps:
                raise BagError(f'{path}: cannot read the bag: {exc}') from exc
            warns.append(f'{path.name}: rosbags cannot read the bag ({exc}); reading '
                         f'{", ".join(p.name for p in mcaps)} directly')
    elif mcaps:
        warns.append(f'{path.name}: no metadata.yaml (the recorder did not close the bag: '
                     f'killed?); reading {", ".join(p.name for p in mcaps)} directly')
    else:
        raise BagError(f'{path}: a directory without metadata.yaml or .mcap file, '
                       'not a rosbag2 bag')
    return _merge(_read_file(p, warns) for p in mcaps)


# --- assembling RunData --------------------------------------------------------------------
def _sorted_unique(topic: str, stamp: IntArray, warns: list[str]) -> IntArray:
    order = np.argsort(stamp, kind='stable')
    s = stamp[order]
    keep = np.ones(s.size, dtype=bool)
    keep[1:] = s[1:] != s[:-1]
    if not keep.all():
        warns.append(f'{topic}: {int((~keep).sum())} messages repeat an earlier stamp; kept the '
                     'first of each stamp')
    return order[keep]


def _joint_series(topic: str, r: _Raw, origin: Callable[[IntArray], int] | None,
                  warns: list[str]) -> tuple[JointSeries | None, int]:
    dec = _decode_topic(topic, r.msgtype, r.data, warns)
    log = np.asarray(r.log_ns, dtype=np.int64)[dec.ok]
    stamp = dec.stamp_ns[dec.ok]
    if stamp.size == 0:
        return None, 0
    idx = _sorted_unique(topic, stamp, warns)
    stamp = stamp[idx]
    t0 = origin(stamp) if origin is not None else 0
    pos, vel, eff = (f[dec.ok][idx] for f in dec.fields)
    series = JointSeries(topic, stamp, (stamp - t0) * 1e-9, log[idx], pos, vel, eff)
    return series, t0


def _parse_ints(text: str) -> tuple[int, ...] | None:
    try:
        return tuple(int(float(v)) for v in text.split(',') if v.strip())
    except ValueError:
        return None


def _diagnostics(r: _Raw | None, warns: list[str]) -> Diagnostics:
    if r is None or not r.data:
        return Diagnostics()
    ts = _typestore()
    last: dict[str, dict[str, str]] = {}
    bad = 0
    for i in np.argsort(np.asarray(r.log_ns), kind='stable'):
        try:
            msg = ts.deserialize_cdr(r.data[i], r.msgtype)
        except Exception:  # noqa: BLE001
            bad += 1
            continue
        for st in msg.status:
            last.setdefault(st.name, {}).update({kv.key: kv.value for kv in st.values})
    if bad:
        warns.append(f'/diagnostics: skipped {bad} messages that cannot be deserialized')
    # controller and plant both report 'steps': take each counter from its own status
    def status_with(*keys: str) -> dict[str, str]:
        for values in last.values():
            if any(k in values for k in keys):
                return values
        return {}

    ctl = status_with('controller', 'guard_active_steps')
    plant = status_with('rejected_commands', 'timeouts', 'mode')

    def ints(values: Mapping[str, str], key: str) -> tuple[int, ...] | None:
        return _parse_ints(values[key]) if key in values else None

    def one_int(values: Mapping[str, str], key: str) -> int | None:
        v = ints(values, key)
        return int(sum(v)) if v else None

    return Diagnostics(
        controller=ctl.get('controller'),
        steps=one_int(ctl, 'steps'),
        guard_active_steps=ints(ctl, 'guard_active_steps'),
        saturated_steps=ints(ctl, 'saturated_steps'),
        non_finite_steps=one_int(ctl, 'non_finite_steps'),
        rejected_commands=one_int(plant, 'rejected_commands'),
        timeouts=one_int(plant, 'timeouts'),
        mode=plant.get('mode'),
        raw=last,
    )


def _last_string(r: _Raw | None) -> str | None:
    if r is None or not r.data:
        return None
    i = int(np.argmax(np.asarray(r.log_ns)))
    try:
        return str(_typestore().deserialize_cdr(r.data[i], r.msgtype).data)
    except Exception:  # noqa: BLE001
        return None


def read_bag(path: str | Path) -> RunData:
    """Read one bag of the suite (see the module docstring).

    Raises:
        BagError: the path is missing, is not a rosbag2/MCAP bag, is damaged before its first
            message, or holds no decodable ``/joint_states`` message.
    """
    p = Path(path)
    warns: list[str] = []
    src = _open(p, warns)
    raw = src.raw
    counts = {t: len(r.data) for t, r in raw.items()}
    js_raw = raw.get('/joint_states')
    if js_raw is None or not js_raw.data:
        present = ', '.join(f'{t} ({n})' for t, n in counts.items() if n) or 'none'
        note = f'; {warns[-1]}' if warns else ''
        raise BagError(f'{p}: no /joint_states messages (suite topics in the bag: '
                       f'{present}){note}')

    def origin(stamp: IntArray) -> int:
        return int(stamp[0]) if stamp[0] >= _WALL_CLOCK_NS else 0

    js, t0 = _joint_series('/joint_states', js_raw, origin, warns)
    if js is None:
        raise BagError(f'{p}: none of the {counts["/joint_states"]} /joint_states messages can be '
                       'decoded')
    others: dict[str, JointSeries | None] = {}
    for topic in JOINT_STATE_TOPICS[1:]:
        r = raw.get(topic)
        others[topic] = _joint_series(topic, r, lambda _s: t0, warns)[0] if r and r.data else None

    commands = None
    r = raw.get(COMMAND_TOPIC)
    if r is not None and r.data:
        dec = _decode_topic(COMMAND_TOPIC, r.msgtype, r.data, warns)
        log = np.asarray(r.log_ns, dtype=np.int64)[dec.ok]
        order = np.argsort(log, kind='stable')
        commands = CommandSeries(log[order], dec.fields[0][dec.ok][order])

    clock = None
    r = raw.get('/clock')
    if r is not None and r.data:
        dec = _decode_topic('/clock', r.msgtype, r.data, warns)
        clock = np.sort(dec.stamp_ns[dec.ok])

    return RunData(
        path=p,
        joint_states=js,
        reference=others['/reference'],
        estimate=others['/disturbance_estimate'],
        truth=others['/disturbance_truth'],
        commands=commands,
        clock_ns=clock,
        diagnostics=_diagnostics(raw.get('/diagnostics'), warns),
        robot_description=_last_string(raw.get('/robot_description')),
        message_counts=counts,
        time_origin_ns=t0,
        log_time_source=src.custom.get(LOG_TIME_KEY, 'unknown'),
        warnings=tuple(warns),
    )


# --- writing -------------------------------------------------------------------------------
def _template_rows(msgtype: str, msg: Any, k: int) -> tuple[np.ndarray, _Layout]:
    """``k`` copies of the CDR bytes of ``msg`` and their layout."""
    buf = bytes(_typestore().serialize_cdr(msg, msgtype))
    lay = _LAYOUTS[msgtype](buf)
    return np.tile(np.frombuffer(buf, np.uint8), (k, 1)), lay


def _put_stamps(rows: np.ndarray, lay: _Layout, stamp_ns: IntArray) -> None:
    s = lay.stamp
    assert s is not None
    sec, nsec = np.divmod(stamp_ns, 10**9)
    rows[:, s:s + 4] = sec.astype('<i4').view(np.uint8).reshape(-1, 4)
    rows[:, s + 4:s + 8] = nsec.astype('<u4').view(np.uint8).reshape(-1, 4)


def _put_floats(rows: np.ndarray, lay: _Layout, i: int, values: FloatArray) -> None:
    off, n = lay.fields[i]
    v = np.ascontiguousarray(np.asarray(values, dtype='<f8').reshape(-1, n))
    rows[:, off:off + 8 * n] = v.view(np.uint8).reshape(-1, 8 * n)


def _new(msgtype: str, **fields: Any) -> Any:
    """A rosbags message object of ``msgtype`` (short type names like ``std_msgs/msg/Header``)."""
    return _typestore().types[msgtype](**fields)


def _time(stamp_ns: int = 0) -> Any:
    sec, nsec = divmod(int(stamp_ns), 10**9)
    return _new('builtin_interfaces/msg/Time', sec=sec, nanosec=nsec)


def joint_state_rows(stamp_ns: IntArray, position: FloatArray, velocity: FloatArray,
                     effort: FloatArray) -> np.ndarray:
    """CDR bytes of K ``sensor_msgs/JointState`` messages (names joint1..3), one per row."""
    z = np.zeros(len(JOINT_NAMES))
    msg = _new('sensor_msgs/msg/JointState',
               header=_new('std_msgs/msg/Header', stamp=_time(), frame_id=''),
               name=list(JOINT_NAMES), position=z, velocity=z, effort=z)
    rows, lay = _template_rows('sensor_msgs/msg/JointState', msg, len(stamp_ns))
    _put_stamps(rows, lay, np.asarray(stamp_ns, dtype=np.int64))
    for i, v in enumerate((position, velocity, effort)):
        _put_floats(rows, lay, i, v)
    return rows


def command_rows(tau: FloatArray) -> np.ndarray:
    """CDR bytes of K ``std_msgs/Float64MultiArray`` commands (layout of docs/interfaces.md)."""
    dim = _new('std_msgs/msg/MultiArrayDimension', label='joints', size=3, stride=3)
    msg = _new('std_msgs/msg/Float64MultiArray',
               layout=_new('std_msgs/msg/MultiArrayLayout', dim=[dim], data_offset=0),
               data=np.zeros(3))
    rows, lay = _template_rows('std_msgs/msg/Float64MultiArray', msg, len(tau))
    _put_floats(rows, lay, 0, tau)
    return rows


def clock_rows(stamp_ns: IntArray) -> np.ndarray:
    """CDR bytes of K ``rosgraph_msgs/Clock`` messages."""
    msg = _new('rosgraph_msgs/msg/Clock', clock=_time())
    rows, lay = _template_rows('rosgraph_msgs/msg/Clock', msg, len(stamp_ns))
    _put_stamps(rows, lay, np.asarray(stamp_ns, dtype=np.int64))
    return rows


def diagnostics_message(stamp_ns: int, statuses: Mapping[str, Mapping[str, str]]) -> bytes:
    """CDR bytes of one ``diagnostic_msgs/DiagnosticArray`` with the given statuses."""
    status = [
        _new('diagnostic_msgs/msg/DiagnosticStatus', level=0, name=name, message='',
             hardware_id='fara',
             values=[_new('diagnostic_msgs/msg/KeyValue', key=k, value=str(v))
                     for k, v in values.items()])
        for name, values in statuses.items()
    ]
    msg = _new('diagnostic_msgs/msg/DiagnosticArray',
               header=_new('std_msgs/msg/Header', stamp=_time(stamp_ns), frame_id=''),
               status=status)
    return bytes(_typestore().serialize_cdr(msg, 'diagnostic_msgs/msg/DiagnosticArray'))


def string_message(text: str) -> bytes:
    """CDR bytes of one ``std_msgs/String``."""
    msg = _new('std_msgs/msg/String', data=text)
    return bytes(_typestore().serialize_cdr(msg, 'std_msgs/msg/String'))


def write_run_bag(
    path: str | Path,
    t_s: FloatArray,
    q: FloatArray,
    qd: FloatArray,
    *,
    effort: FloatArray | None = None,
    q_d: FloatArray | None = None,
    qd_d: FloatArray | None = None,
    tau: FloatArray | None = None,
    psi_hat: FloatArray | None = None,
    psi: FloatArray | None = None,
    controller: str | None = None,
    guard_active: np.ndarray | None = None,
    saturated: np.ndarray | None = None,
    robot_description: str | None = None,
    clock: bool = True,
    log_time_ns: IntArray | None = None,
    custom_data: Mapping[str, str] | None = None,
    diagnostics_every: int = 100,
) -> Path:
    """Write arrays of one run as a rosbag2 bag (MCAP) in the suite's topic layout.

    Step k (stamp ``t_s[k]``) gives ``/clock``, ``/joint_states`` (effort: ``effort`` or, if
    None, ``tau`` of step k-1), ``/disturbance_truth`` (``psi``), ``/disturbance_estimate``
    (``psi_hat``), ``/effort_controller/commands`` and ``/reference`` (``q_d``, ``qd_d``,
    ``tau``), each written when its array is given; ``/diagnostics`` every
    ``diagnostics_every`` steps when ``controller`` is given, with cumulative counters from
    ``guard_active``/``saturated`` (K, 3 booleans). Log times: ``log_time_ns`` (K,) for step k
    (default: the stamps), plus 1 us per topic in the step order. Used by the tests and the
    benchmark; a fast vectorised serialisation (the CDR bytes of every message are built as one
    array).
    """
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )
    from rosbags.rosbag2 import StoragePlugin, Writer

    t = np.asarray(t_s, dtype=float)
    k = t.size
    stamp = np.round(t * 1e9).astype(np.int64)
    log = stamp if log_time_ns is None else np.asarray(log_time_ns, dtype=np.int64)
    q = np.asarray(q, dtype=float)
    qd = np.asarray(qd, dtype=float)
    zeros = np.zeros_like(q)
    if effort is None:
        effort = zeros if tau is None else np.vstack([zeros[:1], np.asarray(tau)[:-1]])
    streams: list[tuple[str, np.ndarray | None]] = []  # in the step order
    if clock:
        streams.append(('/clock', clock_rows(stamp)))
    streams.append(('/joint_states', joint_state_rows(stamp, q, qd, effort)))
    if psi is not None:
        streams.append(('/disturbance_truth', joint_state_rows(stamp, q, qd, psi)))
    if psi_hat is not None:
        streams.append(('/disturbance_estimate', joint_state_rows(stamp, q, qd, psi_hat)))
    if tau is not None:
        streams.append((COMMAND_TOPIC, command_rows(tau)))
    if q_d is not None:
        qd_ref = zeros if qd_d is None else qd_d
        streams.append(('/reference', joint_state_rows(stamp, q_d, qd_ref,
                                                       zeros if tau is None else tau)))
    ts = _typestore()
    qos_t = QosTime(sec=0, nsec=0)

    def qos(durability: QosDurability) -> list[Qos]:
        return [Qos(QosHistory.KEEP_LAST, 10, QosReliability.RELIABLE, durability, qos_t, qos_t,
                    QosLiveliness.AUTOMATIC, qos_t, False)]

    writer = Writer(Path(path), version=9, storage_plugin=StoragePlugin.MCAP)
    for key, value in (custom_data or {}).items():
        writer.set_custom_data(key, value)
    writer.open()
    try:
        conns = {}
        for topic in TOPIC_TYPES:
            if topic in dict(streams) or (topic == '/diagnostics' and controller) or (
                    topic == '/robot_description' and robot_description is not None):
                durability = (QosDurability.TRANSIENT_LOCAL if topic == '/robot_description'
                              else QosDurability.VOLATILE)
                conns[topic] = writer.add_connection(topic, TOPIC_TYPES[topic], typestore=ts,
                                                     offered_qos_profiles=qos(durability))
        if robot_description is not None:
            writer.write(conns['/robot_description'], int(log[0]),
                         string_message(robot_description))
        guard_c = np.cumsum(guard_active, axis=0) if guard_active is not None else None
        sat_c = np.cumsum(saturated, axis=0) if saturated is not None else None
        views = [(conns[topic], memoryview(rows.reshape(-1)), rows.shape[1], j + 1)
                 for j, (topic, rows) in enumerate(streams)]
        write = writer.write
        for i in range(k):
            li = int(log[i])
            for conn, mv, width, offset in views:
                write(conn, li + 1000 * offset, mv[i * width:(i + 1) * width])
            if controller and (i + 1) % diagnostics_every == 0:
                ctl = {'controller': controller, 'steps': str(i + 1),
                       'guard_active_steps': ','.join(str(int(v)) for v in guard_c[i])
                       if guard_c is not None else '0,0,0',
                       'saturated_steps': ','.join(str(int(v)) for v in sat_c[i])
                       if sat_c is not None else '0,0,0',
                       'non_finite_steps': '0'}
                plant = {'mode': 'lockstep', 'rejected_commands': '0', 'timeouts': '0',
                         'steps': str(i)}  # the plant counts its own steps, one fewer
                write(conns['/diagnostics'], li + 1000 * (len(views) + 1),
                      diagnostics_message(int(stamp[i]), {'fara_controller': ctl,
                                                          'fara_plant': plant}))
    except BaseException:
        writer.close()
        raise
    writer.close()
    return Path(path)
