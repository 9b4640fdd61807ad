"""A test-only bag writer: arrays of one run as a rosbag2 bag (MCAP) in the suite's topic layout,
serialised vectorised by the writers of :mod:`fara_common.cdr` (the bytes ``rosbags`` writes).
Used by the tests and bench/analyze_bench.py (which puts this directory on ``sys.path``); not
part of the installed package."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from fara_common import JOINT_NAMES, cdr
from fara_common.cdr.reference import typestore
from fara_common.contract import COMMANDS, TOPIC_TYPES
from fara_common.mathutil import FloatArray

COMMAND_TOPIC = COMMANDS.name

IntArray = np.ndarray


def _new(msgtype: str, **fields: Any) -> Any:
    """A rosbags message object of ``msgtype`` (short type names like ``std_msgs/msg/Header``)."""
    return typestore().types[msgtype](**fields)


def _time(stamp_ns: int = 0) -> Any:
    sec, nsec = divmod(int(stamp_ns), 10**9)
    return _new('builtin_interfaces/msg/Time', sec=sec, nanosec=nsec)


def joint_state_rows(stamp_ns: IntArray, position: FloatArray, velocity: FloatArray,
                     effort: FloatArray) -> np.ndarray:
    """CDR bytes of K ``sensor_msgs/JointState`` messages (names joint1..3), one per row."""
    return cdr.JointStateSerializer(JOINT_NAMES).rows(stamp_ns, position, velocity, effort)


def command_rows(tau: FloatArray) -> np.ndarray:
    """CDR bytes of K ``std_msgs/Float64MultiArray`` commands (layout of docs/interfaces.md)."""
    return cdr.CommandSerializer(len(JOINT_NAMES), 'joints').rows(tau)


def clock_rows(stamp_ns: IntArray) -> np.ndarray:
    """CDR bytes of K ``rosgraph_msgs/Clock`` messages."""
    return cdr.clock_rows(stamp_ns)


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
    return bytes(typestore().serialize_cdr(msg, 'diagnostic_msgs/msg/DiagnosticArray'))


def string_message(text: str) -> bytes:
    """CDR bytes of one ``std_msgs/String``."""
    msg = _new('std_msgs/msg/String', data=text)
    return bytes(typestore().serialize_cdr(msg, 'std_msgs/msg/String'))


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
    plant_status: Mapping[str, str] | None = None,
) -> Path:
    """Write arrays of one run as a rosbag2 bag (MCAP) in the suite's topic layout.

    Step k (stamp ``t_s[k]``) gives ``/clock``, ``/joint_states`` (effort: ``effort`` or, if
    None, ``tau`` of step k-1), ``/disturbance_truth`` (``psi``), ``/disturbance_estimate``
    (``psi_hat``), ``/effort_controller/commands`` and ``/reference`` (``q_d``, ``qd_d``,
    ``tau``), each written when its array is given; ``/diagnostics`` every
    ``diagnostics_every`` steps when ``controller`` is given, with cumulative counters from
    ``guard_active``/``saturated`` (K, 3 booleans) and the plant's (a lockstep plant's, or
    ``plant_status`` over it). Log times: ``log_time_ns`` (K,) for step k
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
    ts = typestore()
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
                         'steps': str(i),  # the plant counts its own steps, one fewer
                         **(plant_status or {})}
                write(conns['/diagnostics'], li + 1000 * (len(views) + 1),
                      diagnostics_message(int(stamp[i]), {'fara_controller': ctl,
                                                          'fara_plant': plant}))
    except BaseException:
        writer.close()
        raise
    writer.close()
    return Path(path)
