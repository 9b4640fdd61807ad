"""Topics the recorder derives from what it recorded and writes when it closes the bag, for
viewers (Foxglove, RViz, PlotJuggler):

``/tf`` (``tf2_msgs/msg/TFMessage``)
    the links' transforms at every 10 ms of ``/joint_states`` (the first state of each 10 ms),
    from the measured positions by the model's forward kinematics
    (:mod:`fara_bringup.analysis.tf`), stamped like that state, log time = its log time;
``/tf_static``
    the fixed joints (link3 -> tool), once, at the first state;
``/tracking_error`` (``sensor_msgs/msg/JointState``)
    per state acted on: position e = q - q_d (rad), velocity qd - qd_d (rad/s), effort the
    torque command tau (N m), stamped t_k, log time = that of ``/reference`` k; q is the true
    position of ``/disturbance_truth`` where recorded (as ``fara analyze`` uses it), else the
    measured one of ``/joint_states``.

Computed from the serialized messages with the vectorised decoding of
:mod:`fara_bringup.analysis.layouts`; nothing is deserialized while recording.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence

import numpy as np

from fara_bringup.analysis.layouts import decode_topic, template_rows, typestore
from fara_bringup.analysis.tf import LinkTransforms, decimate, tf_rows
from fara_common import JOINT_NAMES

JOINT_STATE = 'sensor_msgs/msg/JointState'
DERIVED_TYPES = {'/tf': 'tf2_msgs/msg/TFMessage', '/tf_static': 'tf2_msgs/msg/TFMessage',
                 '/tracking_error': JOINT_STATE}
SOURCES = ('/joint_states', '/reference', '/disturbance_truth')
"""Recorded topics the derived ones are computed from (kept by the recorder until it closes)."""

Kept = Mapping[str, tuple[Sequence[int], Sequence[bytes]]]
"""topic -> (log times ns, serialized messages)."""


def _series(kept: Kept, topic: str) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]] | None:
    """(stamps, log times, [position, velocity, effort]) of a JointState topic, one row per
    distinct stamp (the first received), sorted by stamp."""
    if topic not in kept or not kept[topic][1]:
        return None
    logs, datas = kept[topic]
    dec = decode_topic(topic, JOINT_STATE, datas, [])
    stamp, log = dec.stamp_ns[dec.ok], np.asarray(logs, dtype=np.int64)[dec.ok]
    fields = [f[dec.ok] for f in dec.fields]
    order = np.lexsort((log, stamp))
    stamp = stamp[order]
    first = np.ones(stamp.size, dtype=bool)
    first[1:] = stamp[1:] != stamp[:-1]
    idx = order[first]
    return stamp[first], log[idx], [f[idx] for f in fields]


def joint_state_rows(stamp_ns: np.ndarray, position: np.ndarray, velocity: np.ndarray,
                     effort: np.ndarray) -> np.ndarray:
    """CDR bytes of K JointState messages (joint1..3), one per row (rosbags' serialisation)."""
    ts = typestore()
    T = ts.types  # noqa: N806
    z = np.zeros(len(JOINT_NAMES))
    msg = T[JOINT_STATE](
        header=T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=0, nanosec=0),
                                        frame_id=''),
        name=list(JOINT_NAMES), position=z, velocity=z, effort=z)
    rows, lay = template_rows(msg, JOINT_STATE, len(stamp_ns))
    assert lay.stamp is not None
    sec, nsec = np.divmod(np.asarray(stamp_ns, dtype=np.int64), 10**9)
    rows[:, lay.stamp:lay.stamp + 4] = sec.astype('<i4').view(np.uint8).reshape(-1, 4)
    rows[:, lay.stamp + 4:lay.stamp + 8] = nsec.astype('<u4').view(np.uint8).reshape(-1, 4)
    for (off, n), values in zip(lay.fields, (position, velocity, effort), strict=True):
        v = np.ascontiguousarray(np.asarray(values, dtype='<f8').reshape(-1, n))
        rows[:, off:off + 8 * n] = v.view(np.uint8).reshape(-1, 8 * n)
    return rows


def derived_messages(kept: Kept) -> Iterator[tuple[str, int, bytes, int]]:
    """``(topic, log time ns, CDR bytes, publish time ns)`` of every derived message."""
    js = _series(kept, '/joint_states')
    if js is None:
        return
    stamp, log, (q, _, _) = js
    ok = np.all(np.isfinite(q), axis=1)
    if ok.any():
        kin = LinkTransforms()
        idx = np.flatnonzero(ok)[decimate(stamp[ok])]
        moving = kin.moving()
        rows = tf_rows(stamp[idx], moving, *kin.compute(q[idx], moving))
        fixed = kin.fixed()
        if fixed:
            i0 = idx[0]
            static = tf_rows(stamp[i0:i0 + 1], fixed, *kin.compute(q[i0:i0 + 1], fixed))
            yield '/tf_static', int(log[i0]), static[0].tobytes(), int(stamp[i0])
        for r, i in zip(rows, idx, strict=True):
            yield '/tf', int(log[i]), r.tobytes(), int(stamp[i])
    ref = _series(kept, '/reference')
    if ref is None:
        return
    r_stamp, r_log, (q_d, qd_d, tau) = ref
    truth = _series(kept, '/disturbance_truth')
    base = js
    if truth is not None and np.isin(r_stamp, truth[0]).all():
        base = truth
    b_stamp, _, (bq, bqd, _) = base
    _, ib, ir = np.intersect1d(b_stamp, r_stamp, assume_unique=True, return_indices=True)
    if ir.size == 0:
        return
    rows = joint_state_rows(r_stamp[ir], bq[ib] - q_d[ir], bqd[ib] - qd_d[ir], tau[ir])
    for r, i in zip(rows, ir, strict=True):
        yield '/tracking_error', int(r_log[i]), r.tobytes(), int(r_stamp[i])
