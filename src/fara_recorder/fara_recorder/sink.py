"""Where the recorder's messages go: one rosbag2 bag (MCAP storage), written by one thread.

:class:`BagSink` creates the bag (never over an existing path), one connection per recorded
topic with the QoS its publishers offer, and a writer thread. :meth:`BagSink.put` is all a
subscription callback does (a queue put of the serialized bytes and a log time); every
``WRITE_BATCH_S`` the thread writes what was queued with the message's header stamp as its
publish time (:mod:`fara_recorder.rosbag2_writer`), checks that the stamps of each
JointState topic and /clock only grow (``fara.stamps_backwards``), adds the derived topics
(/tf, /tf_static, /tracking_error; :mod:`fara_recorder.derived_topics`) about once a
second, and writes the open chunk out every ``flush_period_s`` so that a killed recorder loses
at most that much. :meth:`BagSink.close` writes what is queued, the derived topics' tail, the
custom data it is given and the MCAP summary and ``metadata.yaml``.
"""

from __future__ import annotations

from collections.abc import Mapping
import json
from pathlib import Path
import queue
import shutil
import threading
import time
from typing import Any

from fara_common.cdr import read_time
from fara_common.contract import (
    BACKWARDS_KEY,
    BY_NAME,
    CLOCK,
    DERIVED_BY_NAME,
    HEADER_STAMPED_TYPES,
    JOINT_STATE_TYPE,
    LOG_TIME_KEY,
    RECORDER_KEY,
    STATE,
)
from fara_common.errors import DomainError
from fara_common.units import to_ns
from fara_recorder.config import RecorderConfig
from fara_recorder.derived_topics import DERIVED_TYPES, DerivedTopics
from fara_recorder.derived_topics import SOURCES as DERIVED_SOURCES

WRITE_BATCH_S = 0.02
"""The writer thread writes what was queued every this many seconds: one thread switch per
batch instead of one per message keeps it from contending for the interpreter lock with an
in-process executor thousands of times a second."""
DERIVED_PERIOD_S = 1.0
"""The writer thread adds the derived topics of what it wrote this often, so the recorder's
memory stays bounded."""
ORDERED_TYPES = frozenset({JOINT_STATE_TYPE, CLOCK.type})
"""Types whose stamps the recorder checks for order (``fara.stamps_backwards``)."""
_STOP = object()


class BagSink:
    """The bag and its writer thread (see module docstring). Raises DomainError if the bag
    cannot be created (nothing is left behind then)."""

    def __init__(self, config: RecorderConfig, types: Mapping[str, str], recorder: str,
                 log: Any) -> None:
        self.path = Path(config.bag_path).expanduser()
        self.config = config
        self._log = log
        """``log(text, level)``: where the thread's errors go."""
        self._queue: queue.SimpleQueue[Any] = queue.SimpleQueue()
        self.error: Exception | None = None
        """The first write error; the bag holds what was written before it."""
        self._writer = self._open(types, recorder)
        self._thread = threading.Thread(target=self._write_loop, name='fara_recorder_writer',
                                        daemon=True)
        self._thread.start()

    # --- the bag ----------------------------------------------------------------------
    def _open(self, types: Mapping[str, str], recorder: str) -> Any:
        from rosbags.rosbag2 import CompressionFormat, CompressionMode

        from fara_recorder.rosbag2_writer import Rosbag2Writer, offered_qos
        from fara_recorder.tf import register_tf2

        path = self.path
        if path.exists():
            raise DomainError(f'bag_path {path} exists already; the recorder never overwrites')
        if not path.parent.is_dir():
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise DomainError(f'cannot create {path.parent}: {exc.strerror}') from exc
        writer = Rosbag2Writer(path)
        if self.config.compression == 'zstd':
            writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        writer.set_custom_data(LOG_TIME_KEY, self.config.log_time)
        writer.set_custom_data(RECORDER_KEY, recorder)
        try:
            writer.open()
        except Exception as exc:  # noqa: BLE001 - WriterError, OSError
            raise DomainError(f'cannot create the bag {path}: {exc}') from exc
        self._typestore = register_tf2()  # the Jazzy store, with tf2_msgs/msg/TFMessage
        self.conns: dict[str, Any] = {}
        self._stamped: set[int] = set()
        self._order: dict[int, list[Any]] = {}
        """conn id -> [topic, last stamp ns, stamps below the previous one]."""
        self._kept: dict[int, str] = {}
        self._derived = DerivedTopics()
        self._derived_conns: dict[str, Any] = {}
        try:
            for topic, msgtype in types.items():
                role = BY_NAME[topic].qos if topic in BY_NAME else STATE  # what it offers
                conn = self.conns[topic] = writer.add_connection(
                    topic, msgtype, typestore=self._typestore,
                    offered_qos_profiles=offered_qos(role))
                if msgtype in HEADER_STAMPED_TYPES:
                    self._stamped.add(conn.id)
                if msgtype in ORDERED_TYPES:  # one publisher: stamps only grow
                    self._order[conn.id] = [topic, -1, 0]
                if topic in DERIVED_SOURCES:
                    self._kept[conn.id] = topic
        except Exception as exc:  # noqa: BLE001 - unknown type in the typestore
            self.abort()
            raise DomainError(f'cannot record {topic} ({msgtype}): {exc}') from exc
        return writer

    def abort(self) -> None:
        """Undo the bag this sink created (a failed start-up)."""
        try:
            self._writer.abort()
        finally:
            shutil.rmtree(self.path, ignore_errors=True)

    # --- the writer thread --------------------------------------------------------------
    def put(self, conn: Any, log_ns: int, data: bytes) -> None:
        """Queue one message (the subscriptions' only work)."""
        self._queue.put((conn, log_ns, data))

    def _write_loop(self) -> None:
        q, write_many = self._queue, self._writer.write_many
        period = self.config.flush_period_s
        last_flush = last_derived = time.monotonic()
        dirty = False
        while True:
            time.sleep(WRITE_BATCH_S)
            items = []
            try:
                while True:
                    items.append(q.get_nowait())
            except queue.Empty:
                pass
            stop = bool(items) and items[-1] is _STOP
            if stop:
                items.pop()
            if items and self.error is None:
                try:
                    write_many(self._batch(items))
                    if time.monotonic() - last_derived >= DERIVED_PERIOD_S:
                        self._write_derived(final=False)
                        last_derived = time.monotonic()
                    dirty = True
                except Exception as exc:  # noqa: BLE001 - disk full etc.: report, keep draining
                    self._fail(exc)
            if stop:
                return
            if dirty and period > 0 and time.monotonic() - last_flush >= period:
                try:
                    self._writer.flush()
                except Exception as exc:  # noqa: BLE001
                    self._fail(exc)
                last_flush = time.monotonic()
                dirty = False

    def _batch(self, items: list[tuple[Any, int, bytes]]) -> list[tuple[Any, int, bytes, int]]:
        """``(conn, log time, data, publish time)`` of each queued message; the stamp order
        and the derived topics' sources are noted on the way."""
        kept, add, order = self._kept, self._derived.add, self._order
        publish_time, batch = self._publish_time, []
        for conn, log_ns, data in items:
            publish_ns = publish_time(conn, log_ns, data)
            batch.append((conn, log_ns, data, publish_ns))
            seq = order.get(conn.id)
            if seq is not None and publish_ns != log_ns:
                seq[2] += publish_ns < seq[1]
                seq[1] = publish_ns
            if conn.id in kept:
                add(kept[conn.id], log_ns, data)
        return batch

    def _fail(self, exc: Exception) -> None:
        if self.error is None:
            self.error = exc
            self._log(f'writing {self.path} failed: {exc}', 'error')

    def _publish_time(self, conn: Any, log_ns: int, data: bytes) -> int:
        """The message's header stamp (ns) as its publish time where it starts with one
        (JointState, DiagnosticArray: header.stamp; Clock: clock), else the log time."""
        if conn.id in self._stamped and (stamp := read_time(data)) is not None:
            sec, nsec = stamp
            if sec >= 0 and nsec < 10**9:
                return to_ns(sec, nsec)
        return log_ns

    def _write_derived(self, final: bool) -> None:
        """/tf, /tf_static and /tracking_error of what was written since the last call; a
        failure there is logged, the recorded topics stay complete."""
        from fara_recorder.rosbag2_writer import offered_qos

        if not self._kept:
            return
        try:
            conns = self._derived_conns
            for topic, log_ns, data, publish_ns in self._derived.take(final):
                if topic not in conns:  # /tf_static latched, as tf2_ros' broadcaster offers
                    conns[topic] = self._writer.add_connection(
                        topic, DERIVED_TYPES[topic], typestore=self._typestore,
                        offered_qos_profiles=offered_qos(DERIVED_BY_NAME[topic].qos))
                self._writer.write(conns[topic], log_ns, data, publish_ns)
        except Exception as exc:  # noqa: BLE001
            self._kept = {}
            self._log(f'could not derive /tf and /tracking_error: {exc}', 'warning')

    # --- closing ------------------------------------------------------------------------
    def close(self, custom: Mapping[str, str]) -> dict[str, int]:
        """Write what is queued, the derived topics, ``custom`` (metadata custom data) and the
        bag's summary; returns the messages written per recorded topic.

        Raises:
            DomainError: if writing the bag failed (the bag holds what was written before).
        """
        for key, value in custom.items():
            self._writer.set_custom_data(key, value)
        self._queue.put(_STOP)
        self._thread.join()
        self._writer.set_custom_data(BACKWARDS_KEY, json.dumps(
            {topic: n for topic, _, n in self._order.values()}, sort_keys=True))
        if self.error is None:
            self._write_derived(final=True)
        counts = {c.topic: self._writer.counts.get(c.id, 0) for c in self.conns.values()}
        try:
            self._writer.close()
        except Exception as exc:  # noqa: BLE001
            self.error = self.error or exc
        if self.error is not None:
            raise DomainError(f'the bag {self.path} is incomplete: {self.error}')
        return counts
