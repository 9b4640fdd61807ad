"""The suite's rosbag2 bags (MCAP storage) as NumPy arrays: :func:`read_bag`.

Reading
-------
:func:`read_bag` takes a bag directory (``metadata.yaml`` + ``*.mcap``) or a bare ``.mcap`` file.
It collects the serialized messages of the suite's topics (docs/interfaces.md) per topic with
:mod:`rosbags` and decodes each topic in one vectorised pass (:func:`fara_common.cdr.decode_topic`,
the CDR walkers the nodes read with): the messages of a topic share one CDR layout (same joint
names, same sequence lengths), so one message is walked to find the byte offsets of the stamp
and of the float64 sequences, every message of that layout is checked to carry the same
non-numeric bytes, and the numbers are read for all of them at once with
:func:`numpy.frombuffer`. The walked message is also decoded by the ``rosbags`` typestore
(``Stores.ROS2_JAZZY``, :mod:`fara_common.cdr.reference`) and the two results are
compared bit for bit, so the fast path never silently disagrees with the reference
deserializer. No per-message object is kept.

A bag cut short (the recorder was killed: no ``metadata.yaml``, or an MCAP without its summary
and footer) still yields every complete message it holds, read with the ``mcap`` stream reader
when ``rosbags`` refuses the file; :attr:`RunData.warnings` says so. Input that is not a bag
raises :class:`~fara_analysis.errors.BagError` with one clear message.

Times
-----
``t_s`` are the header stamps (the simulated ``/clock`` time in lockstep, the wall time in
realtime) in s. Stamps of a simulated run start near 0 and are used as they are; wall-clock
stamps (after 1970-01-12) are shifted so that the first ``/joint_states`` stamp is 0
(:attr:`RunData.time_origin_ns`). ``log_time_ns`` are the bag's log times (ns): for bags of
``fara_recorder`` the system clock when the recorder's callback takes the message, or the
recorder's node clock, as ``metadata.yaml`` custom data ``fara.log_time`` records
(:attr:`RunData.log_time_source`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
import json
from pathlib import Path

import numpy as np

from fara_analysis.bag_io import Raw, open_bag
from fara_analysis.errors import BagError
from fara_common.cdr import decode_topic
from fara_common.cdr.reference import rosbags_message, typestore
from fara_common.contract import (
    CLOCK,
    COMMANDS,
    DIAGNOSTICS,
    ESTIMATE,
    JOINT_STATE_TOPICS,
    JOINT_STATES,
    LOG_TIME_KEY,
    PUBLISHERS_KEY,
    REFERENCE,
    ROBOT_DESCRIPTION,
    TRUTH,
)
from fara_common.mathutil import FloatArray
from fara_common.units import is_wall_stamp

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
    backwards_stamps: int = 0
    """Messages, in the bag's log-time (arrival) order, whose stamp is below the one before."""
    repeated_stamps: int = 0
    """Messages that repeat an earlier stamp (dropped from the arrays)."""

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
    """The law the run's active controller named; None if none did, or several did (see
    :attr:`controllers`)."""
    controllers: tuple[str, ...] = ()
    """Every law an active controller named on ``/diagnostics``, in the order first seen (more
    than one: a law switched during the run, or the messages of several runs in one bag)."""
    steps: int | None = None
    """Control steps the controller counted (its own ``steps``; the plant reports its own)."""
    guard_active_steps: tuple[int, ...] | None = None
    saturated_steps: tuple[int, ...] | None = None
    non_finite_steps: int | None = None
    rejected_commands: int | None = None
    timeouts: int | None = None
    mode: str | None = None
    stretches: int | None = None
    """Realtime plant: times its loop fell more than one period behind (``stretches``)."""
    stretched_s: float | None = None
    """Realtime plant: simulated time given up in all, s (``stretched_s``)."""
    max_late_ms: float | None = None
    """Realtime plant: largest delay of a step behind its deadline, ms (``max_late_ms``)."""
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
    publishers: Mapping[str, tuple[tuple[str, str], ...]] | None = None
    """Every distinct publisher (node, gid) the recorder saw per topic (``fara.publishers``),
    or None if the bag does not say."""
    clock_backwards: int = 0
    """``/clock`` messages, in arrival order, below the one before."""
    custom: Mapping[str, str] = field(default_factory=dict)
    """The bag's ``metadata.yaml`` custom data (the recorder's account: publishers matched,
    messages lost, log-time source)."""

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
        """Control law named on ``/diagnostics``, if recorded and unambiguous."""
        return self.diagnostics.controller

    @property
    def controllers(self) -> tuple[str, ...]:
        """Every law named on ``/diagnostics`` (see :attr:`Diagnostics.controllers`)."""
        return self.diagnostics.controllers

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


def backwards_count(stamp: IntArray, log_ns: IntArray) -> int:
    """Messages whose stamp is below the previous one in log-time (arrival) order."""
    if not np.all(log_ns[1:] >= log_ns[:-1]):  # rosbags reads in log-time order already
        stamp = stamp[np.argsort(log_ns, kind='stable')]
    return int(np.count_nonzero(stamp[1:] < stamp[:-1]))


def _publishers(custom: Mapping[str, str],
                warns: list[str]) -> dict[str, tuple[tuple[str, str], ...]] | None:
    text = custom.get(PUBLISHERS_KEY)
    if text is None:
        return None
    try:
        data = json.loads(text)
        return {str(t): tuple((str(p['node']), str(p['gid'])) for p in pubs)
                for t, pubs in data.items()}
    except (ValueError, TypeError, KeyError, AttributeError) as exc:
        warns.append(f'metadata.yaml: custom data {PUBLISHERS_KEY} is not readable ({exc})')
        return None


def _joint_series(topic: str, r: Raw, origin: Callable[[IntArray], int] | None,
                  warns: list[str]) -> tuple[JointSeries | None, int]:
    dec = decode_topic(topic, r.msgtype, r.data, warns, rosbags_message)
    log = np.asarray(r.log_ns, dtype=np.int64)[dec.ok]
    stamp = dec.stamp_ns[dec.ok]
    if stamp.size == 0:
        return None, 0
    backwards = backwards_count(stamp, log)
    idx = _sorted_unique(topic, stamp, warns)
    repeated = int(stamp.size - idx.size)
    stamp = stamp[idx]
    t0 = origin(stamp) if origin is not None else 0
    pos, vel, eff = (f[dec.ok][idx] for f in dec.fields)
    series = JointSeries(topic, stamp, (stamp - t0) * 1e-9, log[idx], pos, vel, eff,
                         backwards, repeated)
    return series, t0


def _parse_ints(text: str) -> tuple[int, ...] | None:
    try:
        return tuple(int(float(v)) for v in text.split(',') if v.strip())
    except ValueError:
        return None


def _float(text: str | None) -> float | None:
    try:
        return None if text is None else float(text)
    except ValueError:
        return None


def _diagnostics(r: Raw | None, warns: list[str]) -> Diagnostics:
    if r is None or not r.data:
        return Diagnostics()
    ts = typestore()
    last: dict[str, dict[str, str]] = {}
    laws: dict[str, None] = {}  # ordered set
    bad = 0
    for i in np.argsort(np.asarray(r.log_ns), kind='stable'):
        try:
            msg = ts.deserialize_cdr(r.data[i], r.msgtype)
        except Exception:  # noqa: BLE001
            bad += 1
            continue
        for st in msg.status:
            values = {kv.key: kv.value for kv in st.values}
            last.setdefault(st.name, {}).update(values)
            if 'controller' in values and values.get('activation', 'active') == 'active':
                laws[values['controller']] = None
    if bad:
        warns.append(f'/diagnostics: skipped {bad} messages that cannot be deserialized')
    # controller and plant both report 'steps': take each counter from its own status
    def status_with(*keys: str) -> dict[str, str]:
        found = [v for v in last.values() if any(k in v for k in keys)]
        # standby controller nodes report too: the active one's status is the run's
        return next((v for v in found if v.get('activation') == 'active'), found[0] if found
                    else {})

    ctl = status_with('controller', 'guard_active_steps')
    plant = status_with('rejected_commands', 'timeouts', 'mode')

    def ints(values: Mapping[str, str], key: str) -> tuple[int, ...] | None:
        return _parse_ints(values[key]) if key in values else None

    def one_int(values: Mapping[str, str], key: str) -> int | None:
        v = ints(values, key)
        return int(sum(v)) if v else None

    return Diagnostics(
        controller=ctl.get('controller') if len(laws) <= 1 else None,
        controllers=tuple(laws),
        steps=one_int(ctl, 'steps'),
        guard_active_steps=ints(ctl, 'guard_active_steps'),
        saturated_steps=ints(ctl, 'saturated_steps'),
        non_finite_steps=one_int(ctl, 'non_finite_steps'),
        rejected_commands=one_int(plant, 'rejected_commands'),
        timeouts=one_int(plant, 'timeouts'),
        mode=plant.get('mode'),
        stretches=one_int(plant, 'stretches'),
        stretched_s=_float(plant.get('stretched_s')),
        max_late_ms=_float(plant.get('max_late_ms')),
        raw=last,
    )


def _last_string(r: Raw | None) -> str | None:
    if r is None or not r.data:
        return None
    i = int(np.argmax(np.asarray(r.log_ns)))
    try:
        return str(typestore().deserialize_cdr(r.data[i], r.msgtype).data)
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
    src = open_bag(p, warns)
    raw = src.raw
    counts = {t: len(r.data) for t, r in raw.items()}
    js_raw = raw.get(JOINT_STATES.name)
    if js_raw is None or not js_raw.data:
        present = ', '.join(f'{t} ({n})' for t, n in counts.items() if n) or 'none'
        note = f'; {warns[-1]}' if warns else ''
        raise BagError(f'{p}: no {JOINT_STATES.name} messages (suite topics in the bag: '
                       f'{present}){note}')

    def origin(stamp: IntArray) -> int:
        return int(stamp[0]) if is_wall_stamp(stamp[0]) else 0

    js, t0 = _joint_series(JOINT_STATES.name, js_raw, origin, warns)
    if js is None:
        raise BagError(f'{p}: none of the {counts[JOINT_STATES.name]} {JOINT_STATES.name} '
                       'messages can be decoded')
    others: dict[str, JointSeries | None] = {}
    for topic in JOINT_STATE_TOPICS[1:]:
        r = raw.get(topic)
        others[topic] = _joint_series(topic, r, lambda _s: t0, warns)[0] if r and r.data else None

    commands = None
    r = raw.get(COMMANDS.name)
    if r is not None and r.data:
        dec = decode_topic(COMMANDS.name, r.msgtype, r.data, warns, rosbags_message)
        log = np.asarray(r.log_ns, dtype=np.int64)[dec.ok]
        order = np.argsort(log, kind='stable')
        commands = CommandSeries(log[order], dec.fields[0][dec.ok][order])

    clock = None
    clock_backwards = 0
    r = raw.get(CLOCK.name)
    if r is not None and r.data:
        dec = decode_topic(CLOCK.name, r.msgtype, r.data, warns, rosbags_message)
        clock_backwards = backwards_count(dec.stamp_ns[dec.ok],
                                          np.asarray(r.log_ns, dtype=np.int64)[dec.ok])
        clock = np.sort(dec.stamp_ns[dec.ok])

    publishers = _publishers(src.custom, warns)
    return RunData(
        path=p,
        joint_states=js,
        reference=others[REFERENCE.name],
        estimate=others[ESTIMATE.name],
        truth=others[TRUTH.name],
        commands=commands,
        clock_ns=clock,
        diagnostics=_diagnostics(raw.get(DIAGNOSTICS.name), warns),
        robot_description=_last_string(raw.get(ROBOT_DESCRIPTION.name)),
        message_counts=counts,
        time_origin_ns=t0,
        log_time_source=src.custom.get(LOG_TIME_KEY, 'unknown'),
        warnings=tuple(warns),
        publishers=publishers,
        clock_backwards=clock_backwards,
        custom=dict(src.custom),
    )
