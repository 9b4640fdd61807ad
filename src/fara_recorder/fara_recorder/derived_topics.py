"""Topics the recorder derives from what it recorded and writes when it closes the bag, for
viewers (Foxglove, RViz, PlotJuggler):

``/tf`` (``tf2_msgs/msg/TFMessage``)
    the links' transforms at every 10 ms of ``/joint_states`` (the first state of each 10 ms),
    from the measured positions by the model's forward kinematics
    (:mod:`fara_recorder.tf`), stamped like that state, log time = its log time;
``/tf_static``
    the fixed joints (link3 -> tool), once, at the first state;
``/tracking_error`` (``sensor_msgs/msg/JointState``)
    per state acted on: position e = q - q_d (rad), velocity qd - qd_d (rad/s), effort the
    torque command tau (N m), stamped t_k, log time = that of ``/reference`` k; q is the true
    position of ``/disturbance_truth`` where recorded (as ``fara analyze`` uses it), else the
    measured one of ``/joint_states``.

Computed from the serialized messages with the vectorised decoding of
:func:`fara_common.cdr.decode_topic` (checked against ``rosbags`` as in ``fara analyze``) and
written with :mod:`fara_common.cdr`'s writers, by the recorder's writer thread about once a second
(:class:`DerivedTopics`: bounded memory, whatever the length of the recording) and when it
closes; nothing is deserialized in the subscription callbacks.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from fara_common import JOINT_NAMES, cdr
from fara_common.cdr.reference import rosbags_message
from fara_common.contract import (
    DERIVED,
    JOINT_STATE_TYPE,
    JOINT_STATES,
    REFERENCE,
    TF,
    TF_STATIC,
    TRACKING_ERROR,
    TRUTH,
)
from fara_recorder.tf import TF_PERIOD_NS, LinkTransforms, decimate, tf_rows

DERIVED_TYPES = {t.name: t.type for t in DERIVED}
SOURCES = (JOINT_STATES.name, REFERENCE.name, TRUTH.name)
"""Recorded topics the derived ones are computed from (kept by the recorder until it closes)."""

Kept = Mapping[str, tuple[Sequence[int], Sequence[bytes]]]
"""topic -> (log times ns, serialized messages)."""


def _series(kept: Kept, topic: str) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]] | None:
    """(stamps, log times, [position, velocity, effort]) of a JointState topic, one row per
    distinct stamp (the first received), sorted by stamp."""
    if topic not in kept or not kept[topic][1]:
        return None
    logs, datas = kept[topic]
    dec = cdr.decode_topic(topic, JOINT_STATE_TYPE, datas, [], rosbags_message)
    stamp, log = dec.stamp_ns[dec.ok], np.asarray(logs, dtype=np.int64)[dec.ok]
    fields = [f[dec.ok] for f in dec.fields]
    order = np.lexsort((log, stamp))
    stamp = stamp[order]
    first = np.ones(stamp.size, dtype=bool)
    first[1:] = stamp[1:] != stamp[:-1]
    idx = order[first]
    return stamp[first], log[idx], [f[idx] for f in fields]


_JOINT_STATES = cdr.JointStateSerializer(JOINT_NAMES)


def joint_state_rows(stamp_ns: np.ndarray, position: np.ndarray, velocity: np.ndarray,
                     effort: np.ndarray) -> np.ndarray:
    """CDR bytes of K JointState messages (joint1..3), one per row (the bytes rosbags writes)."""
    return _JOINT_STATES.rows(stamp_ns, position, velocity, effort)



MAX_WAIT_NS = 1_000_000_000
"""How far (ns of stamps) a /reference may lag the newest recorded state and still wait for its
own state; one that lags more is not derived (its state was not recorded)."""

class DerivedTopics:
    """Derives the topics of the module docstring from the recorded messages, a batch at a
    time, in bounded memory: :meth:`add` takes each recorded message of :data:`SOURCES`,
    :meth:`take` returns the derived messages of everything added so far that can be derived
    (a ``/reference`` whose state has not arrived yet waits for the next call) and forgets what
    it used."""

    def __init__(self) -> None:
        self._kept: dict[str, tuple[list[int], list[bytes]]] = {t: ([], []) for t in SOURCES}
        self._last_tf_bin: int | None = None
        self._newest_ref_ns: int | None = None
        """Newest /reference stamp taken so far (ns)."""
        self._static_done = False
        self._kin: LinkTransforms | None = None

    def add(self, topic: str, log_ns: int, data: bytes) -> None:
        logs, datas = self._kept[topic]
        logs.append(log_ns)
        datas.append(data)

    def take(self, final: bool = False) -> list[tuple[str, int, bytes, int]]:
        """``(topic, log time ns, CDR bytes, publish time ns)`` of the derived messages.

        Unless ``final``, what may still pair up is kept for the next call: a ``/reference``
        whose state has not arrived, and a state newer than every reference so far (the
        controller publishes reference k after it received state k, so a call between the two
        must not forget the state), each only while within :data:`MAX_WAIT_NS` of the newest
        state."""
        out: list[tuple[str, int, bytes, int]] = []
        kept, self._kept = self._kept, {t: ([], []) for t in SOURCES}
        js = _series(kept, JOINT_STATES.name)
        if js is not None:
            out += self._tf(js)
        ref = _series(kept, REFERENCE.name)
        truth = _series(kept, TRUTH.name)
        base = truth if truth is not None else js
        waiting = np.empty(0, dtype=int)
        if ref is not None:
            messages, waiting = _tracking_error(base, ref)
            out += messages
        if final or base is None:
            if not final and ref is not None and waiting.size:
                self._keep(kept, set(ref[0][waiting].tolist()), set())
            return out
        # States arrive in stamp order: a reference more than MAX_WAIT_NS behind the newest
        # state will never meet its own (the state was not recorded), and a state that far
        # behind will not get its reference any more; let them go, or they would be held in
        # memory for the rest of the run.
        recent = base[0].max() - MAX_WAIT_NS
        refs: set[int] = set()
        if ref is not None:
            late = ref[0][waiting]
            refs = set(late[late > recent].tolist())
            newest = int(ref[0].max())
            if self._newest_ref_ns is None or newest > self._newest_ref_ns:
                self._newest_ref_ns = newest
        # references come in stamp order too: a state newer than every reference so far has
        # not met its own yet; an older one has, or its reference was not recorded
        after = -1 if self._newest_ref_ns is None else self._newest_ref_ns
        stamps = base[0]
        states = set(stamps[(stamps > after) & (stamps > recent)].tolist())
        self._keep(kept, refs, states)
        return out

    def _keep(self, kept: dict[str, tuple[list[int], list[bytes]]], refs: set[int],
              states: set[int]) -> None:
        """Add back the references stamped ``refs`` and every state from the oldest stamp of
        ``refs | states`` on (the states a kept reference or a kept state may pair with)."""
        if not refs and not states:
            return
        first = min(refs | states)
        for topic in SOURCES:
            logs, datas = kept[topic]
            for i, st in enumerate(_stamps(datas)):
                if (st in refs) if topic == REFERENCE.name else (st >= first):
                    self.add(topic, logs[i], datas[i])

    def _tf(self, js: tuple[np.ndarray, np.ndarray, list[np.ndarray]]
            ) -> list[tuple[str, int, bytes, int]]:
        stamp, log, (q, _, _) = js
        ok = np.all(np.isfinite(q), axis=1)
        idx = np.flatnonzero(ok)[decimate(stamp[ok])] if ok.any() else np.empty(0, int)
        if self._last_tf_bin is not None:
            idx = idx[stamp[idx] // TF_PERIOD_NS > self._last_tf_bin]
        if idx.size == 0:
            return []
        self._last_tf_bin = int(stamp[idx[-1]] // TF_PERIOD_NS)
        kin = self._kin = self._kin or LinkTransforms()
        out = []
        if not self._static_done and kin.fixed():
            i0 = idx[:1]
            static = tf_rows(stamp[i0], kin.fixed(), *kin.compute(q[i0], kin.fixed()))
            out.append((TF_STATIC.name, int(log[i0[0]]), static[0].tobytes(),
                        int(stamp[i0[0]])))
            self._static_done = True
        rows = tf_rows(stamp[idx], kin.moving(), *kin.compute(q[idx], kin.moving()))
        out += [(TF.name, int(log[i]), r.tobytes(), int(stamp[i]))
                for r, i in zip(rows, idx, strict=True)]
        return out


def _stamps(datas: Sequence[bytes]) -> list[int]:
    """Header stamps (ns) of JointState messages (-1 where the bytes have none)."""
    return [-1 if (ns := cdr.stamp_ns(d)) is None else ns for d in datas]


def _tracking_error(base: tuple[np.ndarray, np.ndarray, list[np.ndarray]] | None,
                    ref: tuple[np.ndarray, np.ndarray, list[np.ndarray]]
                    ) -> tuple[list[tuple[str, int, bytes, int]], np.ndarray]:
    """/tracking_error of the references whose state is in ``base``, and the indices (into
    ``ref``) of those still waiting for their state."""
    r_stamp, r_log, (q_d, qd_d, tau) = ref
    if base is None:
        return [], np.arange(r_stamp.size)
    b_stamp, _, (bq, bqd, _) = base
    _, ib, ir = np.intersect1d(b_stamp, r_stamp, assume_unique=True, return_indices=True)
    waiting = np.setdiff1d(np.arange(r_stamp.size), ir)
    if ir.size == 0:
        return [], waiting
    rows = joint_state_rows(r_stamp[ir], bq[ib] - q_d[ir], bqd[ib] - qd_d[ir], tau[ir])
    return ([(TRACKING_ERROR.name, int(r_log[i]), r.tobytes(), int(r_stamp[i]))
             for r, i in zip(rows, ir, strict=True)], waiting)


def derived_messages(kept: Kept) -> list[tuple[str, int, bytes, int]]:
    """Every derived message of the recorded messages ``kept`` at once (one final batch)."""
    d = DerivedTopics()
    for topic in SOURCES:
        if topic in kept:
            for log_ns, data in zip(*kept[topic], strict=True):
                d.add(topic, log_ns, data)
    return d.take(final=True)
