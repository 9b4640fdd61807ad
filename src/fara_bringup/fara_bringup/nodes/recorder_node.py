"""``fara_recorder``: records the suite's topics into a rosbag2 bag (MCAP storage).

    ros2 run fara_bringup fara_recorder --ros-args --params-file config/recorder.yaml \\
        -p bag_path:=runs/proposed

Every topic of docs/interfaces.md is subscribed with ``raw=True``: the callback receives the
serialized CDR bytes and hands them, with a log time, to a queue; a writer thread writes them
with :class:`rosbags.rosbag2.Writer` (rosbag2 version 9, storage ``mcap``). Nothing is
deserialized on the hot path.

Log time
    ``log_time: receive`` (default): the system clock (ns since the epoch) when the recorder's
    callback takes the message, i.e. its reception by the recorder up to the executor's
    latency (small on the suite's EventsExecutor, which runs the callback as the sample
    arrives). The middleware's own reception stamp (message info) is not used: a callback
    taking the message info fails on rclpy 7.1.6's EventsExecutor. It is wall-clock time even
    in a lockstep run; the simulated time of a sample is its header stamp, which the bag
    keeps. ``log_time: clock``: the node's clock in the callback (``/clock`` time with
    ``use_sim_time``; it moves only with ``/clock``, which the lockstep plant sends every
    ``clock_period_s``, so ``fara run`` sets that to ``dt_s`` for such a recorder; even so
    ``/joint_states`` k may be logged with t_(k-1) if it overtakes ``/clock`` k). The choice
    is stored in ``metadata.yaml`` as custom data
    ``fara.log_time``.

No loss at 1 kHz
    Subscriptions are reliable with a deep history (``queue_depth``, default 10 000 samples =
    10 s at 1 kHz; 0 = keep all), so a slow executor only delays the recording. The callback
    does a queue ``put``; the writer thread does the writing. The suite's ~6000 messages/s
    cost about a third of a core here (EventsExecutor; twice that on SingleThreadedExecutor).
    ``/robot_description`` is subscribed transient local so the URDF published before the
    recorder started is recorded.
    If a publisher offers only best effort (or volatile for ``/robot_description``) the
    subscription is made again with the compatible policy and a warning is logged.

What rosbag2 would write
    ``ros_distro``, the RIHS01 ``topic_type_hash`` per channel and a publish time per message
    (the header stamp where the message starts with one): see
    :mod:`fara_bringup.nodes.rosbag2_writer` and docs/interfaces.md, "Bags".

Publishers seen
    Every 0.5 s (and when it closes) the recorder asks the ROS graph for the publishers of its
    topics and writes every distinct one (node, gid) into ``metadata.yaml`` custom data
    ``fara.publishers``; ``fara analyze`` flags, and ``fara run`` fails on, a bag with a second
    system (:mod:`fara_bringup.analysis.integrity`). (The gid of each message's publisher would
    come from the message info, which this rclpy's EventsExecutor cannot deliver, see above.)

Derived topics
    About once a second and when it closes, the writer thread adds ``/tf``, ``/tf_static`` and
    ``/tracking_error``, derived from what it recorded (:mod:`fara_bringup.nodes.derived_topics`).

Shutdown
    SIGINT and SIGTERM end the spin (``fara_common.ros.executor.run_node``: the signal only
    requests the stop, the spin loop sees it); :meth:`RecorderNode.close` then writes what is
    queued, the MCAP summary and ``metadata.yaml``. An in-process bringup calls
    :meth:`RecorderNode.close` itself. The open MCAP chunk is written out every
    ``flush_period_s``, so a recorder killed with SIGKILL loses at most that much;
    ``fara analyze`` reads such a bag with a warning.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
import importlib
import json
from pathlib import Path
import queue
import shutil
import struct
import sys
import threading
import time
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSPolicyKind,
    QoSProfile,
    ReliabilityPolicy,
)

from fara_bringup.analysis.topics import (
    BACKWARDS_KEY,
    HEADER_STAMPED_TYPES,
    LOG_TIME_KEY,
    PUBLISHERS_KEY,
    TOPIC_TYPES,
)
from fara_bringup.nodes.derived_topics import DERIVED_TYPES, DerivedTopics
from fara_bringup.nodes.derived_topics import SOURCES as DERIVED_SOURCES
from fara_common.errors import DomainError
from fara_common.parameters import build, check_fields, param, reject_unknown, specs
from fara_common.ros.executor import run_node
from fara_common.ros.ros_params import ParameterBinding

NODE_NAME = 'fara_recorder'
LATCHED_TOPICS = frozenset({'/robot_description'})
"""Topics published transient local (docs/interfaces.md)."""
_STOP = object()
_POLICY_NAMES = {QoSPolicyKind.RELIABILITY: 'reliability', QoSPolicyKind.DURABILITY: 'durability'}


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


MAX_TOPICS = 64
"""Most topics one recorder records (the suite has 8)."""
WRITE_BATCH_S = 0.02
"""The writer thread writes what was queued every this many seconds."""
PUBLISHER_SAMPLE_PERIOD_S = 0.5
"""The recorder samples the publishers of its topics on the ROS graph this often (and once more
when it closes); every distinct one is written into metadata.yaml (``fara.publishers``)."""
UNKNOWN_NODE = '_NODE_NAME_UNKNOWN_'
"""What the ROS graph names the node of an endpoint whose node it has not discovered yet."""
ORDERED_TYPES = frozenset({'sensor_msgs/msg/JointState', 'rosgraph_msgs/msg/Clock'})
"""Types whose stamps the recorder checks for order (fara.stamps_backwards)."""
DERIVED_PERIOD_S = 1.0
"""The writer thread adds the derived topics (/tf, /tracking_error) of what it wrote this
often, so the recorder's memory stays bounded."""
_STAMP = struct.Struct('<iI').unpack_from
GATE_TOPIC = '/joint_states'
"""The topic ``joint_states_last`` subscribes last: the lockstep plant's step-0 gate."""
HOLD_CHECK_S = 0.01
"""``joint_states_last``: how often the other subscriptions are checked for a publisher (s)."""
HOLD_SETTLE_S = 0.5
"""``joint_states_last``: how long every other subscription must have had its publisher before
/joint_states is subscribed (s). The recorder sees a publisher when it discovers the writer;
the writer sends to the recorder only once it has discovered the recorder's reader, on its own
schedule, which the recorder cannot see (a controller that had not yet seen the recorder's
/reference reader lost the bag its first 45 references, found as a flaky test with four
processes). The margin makes that unlikely, not impossible: ``fara run`` still refuses a
lockstep bag with a step missing (``integrity.lockstep_gaps``)."""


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


def recorder_config(values: Mapping[str, Any]) -> RecorderConfig:
    """Validated :class:`RecorderConfig` from flat parameter values (DomainError if invalid)."""
    reject_unknown(values, specs(RecorderConfig), 'recorder')
    return build(RecorderConfig, values)


def _message_class(msgtype: str) -> type:
    pkg, _, name = msgtype.split('/')
    try:
        return getattr(importlib.import_module(f'{pkg}.msg'), name)
    except (ImportError, AttributeError) as exc:
        raise DomainError(f'message type {msgtype} is not installed ({exc})') from exc


class RecorderNode(Node):
    """The recorder; ``**kwargs`` go to :class:`rclpy.node.Node` (``context=``,
    ``parameter_overrides=``, ...). Raises DomainError if the parameters are invalid or the
    bag cannot be created."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        try:
            self._start()
        except BaseException:
            Node.destroy_node(self)
            raise

    def _start(self) -> None:
        self._binding = ParameterBinding(self, specs(RecorderConfig), recorder_config)
        self.config: RecorderConfig = self._binding.config
        self.bag_path = Path(self.config.bag_path).expanduser()
        self._queue: queue.SimpleQueue[Any] = queue.SimpleQueue()
        self._lock = threading.Lock()
        self._closed = False
        self._write_error: Exception | None = None
        self._received: dict[str, list[int]] = {}
        self._subs: dict[str, Any] = {}
        types = self.config.topic_types()
        classes = {t: _message_class(m) for t, m in types.items()}
        self._writer = self._open_bag(types)
        self._held: tuple[str, type] | None = None
        """(topic, class) of the subscription made only once the others matched."""
        self._matched_since: float | None = None
        """Steady time (s) since which every other subscription has had a publisher."""
        try:
            for topic in types:
                self._received[topic] = [0]
                if topic == GATE_TOPIC and self.config.joint_states_last and len(types) > 1:
                    self._held = (topic, classes[topic])
                    continue
                self._subscribe(topic, classes[topic], reliable=True,
                                transient=topic in LATCHED_TOPICS)
        except BaseException:
            self._abort_bag()
            raise
        if self._held is not None:  # steady clock: /clock does not run before step 0
            self._hold_timer = self.create_timer(
                HOLD_CHECK_S, self._release_held, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._seen_publishers: dict[str, dict[str, str]] = {t: {} for t in types}
        self._graph_lock = threading.Lock()
        self._graph_timer = self.create_timer(PUBLISHER_SAMPLE_PERIOD_S, self._sample_publishers)
        self._thread = threading.Thread(target=self._write_loop, name='fara_recorder_writer',
                                        daemon=True)
        self._thread.start()
        self.get_logger().info(
            f'recording {len(types)} topics to {self.bag_path} (MCAP, log time: '
            f'{self.config.log_time}, history depth {self.config.queue_depth or "all"})')

    # --- bag --------------------------------------------------------------------------
    def _open_bag(self, types: Mapping[str, str]) -> Any:
        from rosbags.interfaces import (
            Qos,
            QosDurability,
            QosHistory,
            QosLiveliness,
            QosReliability,
            QosTime,
        )
        from rosbags.rosbag2 import CompressionFormat, CompressionMode

        from fara_bringup.analysis.tf import register_tf2
        from fara_bringup.nodes.rosbag2_writer import Rosbag2Writer

        path = self.bag_path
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
        writer.set_custom_data('fara.recorder', NODE_NAME)
        try:
            writer.open()
        except Exception as exc:  # noqa: BLE001 - WriterError, OSError
            raise DomainError(f'cannot create the bag {path}: {exc}') from exc
        self._writer = writer
        typestore = register_tf2()  # the Jazzy store, with tf2_msgs/msg/TFMessage
        self._typestore = typestore
        zero = QosTime(sec=0, nsec=0)
        self._conns = {}
        self._stamped: set[int] = set()
        self._order: dict[int, list[Any]] = {}
        """conn id -> [topic, last stamp ns, stamps below the previous one]."""
        self._kept: dict[int, str] = {}
        self._derived = DerivedTopics()
        self._derived_conns: dict[str, Any] = {}
        try:
            for topic, msgtype in types.items():
                # the profile the contract's publishers offer (used by a later replay)
                durability = (QosDurability.TRANSIENT_LOCAL if topic in LATCHED_TOPICS
                              else QosDurability.VOLATILE)
                offered = [Qos(QosHistory.KEEP_LAST, 1 if topic in LATCHED_TOPICS else 10,
                               QosReliability.RELIABLE, durability, zero, zero,
                               QosLiveliness.AUTOMATIC, zero, False)]
                self._conns[topic] = writer.add_connection(
                    topic, msgtype, typestore=typestore, offered_qos_profiles=offered)
                if msgtype in HEADER_STAMPED_TYPES:
                    self._stamped.add(self._conns[topic].id)
                if msgtype in ORDERED_TYPES:  # one publisher: stamps only grow
                    self._order[self._conns[topic].id] = [topic, -1, 0]
                if topic in DERIVED_SOURCES:
                    self._kept[self._conns[topic].id] = topic
        except Exception as exc:  # noqa: BLE001 - unknown type in the typestore
            self._abort_bag()
            raise DomainError(f'cannot record {topic} ({msgtype}): {exc}') from exc
        return writer

    def _abort_bag(self) -> None:
        """Undo a bag that was created during a failed start-up."""
        try:
            self._writer.abort()
        finally:
            shutil.rmtree(self.bag_path, ignore_errors=True)

    def _flush_chunk(self) -> None:
        storage = self._writer.storage
        chunk = getattr(storage, 'chunk', None)
        if chunk is not None and chunk.msgs and hasattr(storage, 'close_chunk'):
            storage.close_chunk()
            storage.bio.flush()

    def _write_loop(self) -> None:
        # Wake up every WRITE_BATCH_S and write everything queued: one thread switch per
        # batch instead of one per message keeps the writer from contending for the GIL with
        # the executor thousands of times a second (in-process lockstep `fara run`: real-time
        # factor 1.2 with a wake-up per message, 2.0 with batches).
        q = self._queue
        write_many = self._writer.write_many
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
            if items and self._write_error is None:
                try:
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
                    write_many(batch)
                    if time.monotonic() - last_derived >= DERIVED_PERIOD_S:
                        self._write_derived(final=False)
                        last_derived = time.monotonic()
                    dirty = True
                except Exception as exc:  # noqa: BLE001 - disk full etc.: report, keep draining
                    self._write_error = exc
                    self.get_logger().error(f'writing {self.bag_path} failed: {exc}')
            if stop:
                return
            if dirty and period > 0 and time.monotonic() - last_flush >= period:
                try:
                    self._flush_chunk()
                except Exception as exc:  # noqa: BLE001
                    self._write_error = exc
                    self.get_logger().error(f'writing {self.bag_path} failed: {exc}')
                last_flush = time.monotonic()
                dirty = False

    def _publish_time(self, conn: Any, log_ns: int, data: bytes) -> int:
        """The message's header stamp (ns) as its publish time where it starts with one
        (JointState, DiagnosticArray: header.stamp; Clock: clock), else the log time."""
        if conn.id in self._stamped and len(data) >= 12 and data[1] == 1:
            sec, nsec = _STAMP(data, 4)
            if sec >= 0 and nsec < 10**9:
                return sec * 10**9 + nsec
        return log_ns

    def _write_derived(self, final: bool) -> None:
        """/tf, /tf_static and /tracking_error of what was recorded since the last call
        (``derived_topics``); a failure there is logged, the recorded topics stay complete."""
        if not self._kept:
            return
        try:
            conns = self._derived_conns
            for topic, log_ns, data, publish_ns in self._derived.take(final):
                if topic not in conns:
                    conns[topic] = self._writer.add_connection(
                        topic, DERIVED_TYPES[topic], typestore=self._typestore,
                        offered_qos_profiles=self._derived_qos(topic))
                self._writer.write(conns[topic], log_ns, data, publish_ns)
        except Exception as exc:  # noqa: BLE001
            self._kept = {}
            self._log_after_close(f'could not derive /tf and /tracking_error: {exc}', 'warning')

    def _derived_qos(self, topic: str) -> list[Any]:
        from rosbags.interfaces import (
            Qos,
            QosDurability,
            QosHistory,
            QosLiveliness,
            QosReliability,
            QosTime,
        )

        zero = QosTime(sec=0, nsec=0)
        latched = topic == '/tf_static'  # as tf2_ros' static broadcaster offers it
        return [Qos(QosHistory.KEEP_LAST, 1 if latched else 100, QosReliability.RELIABLE,
                    QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
                    zero, zero, QosLiveliness.AUTOMATIC, zero, False)]

    def _log_after_close(self, text: str, level: str = 'info') -> None:
        if self.context.ok():
            getattr(self.get_logger(), level)(text)
        else:  # after SIGINT/SIGTERM: /rosout is gone, the console is not
            print(f'[{level.upper()}] [{NODE_NAME}]: {text}', file=sys.stderr)

    # --- publishers seen on the graph ---------------------------------------------------
    def _sample_publishers(self, final: bool = False) -> None:
        """Add every publisher the ROS graph shows on each recorded topic (node, gid)."""
        if (self._closed and not final) or not self.context.ok():
            return
        with self._graph_lock:
            self._sample_locked()

    def _sample_locked(self) -> None:
        for topic, seen in self._seen_publishers.items():
            try:
                infos = self.get_publishers_info_by_topic(topic)
            except Exception:  # noqa: BLE001 - context going down
                return
            for info in infos:
                ns = info.node_namespace.rstrip('/')
                gid = bytes(info.endpoint_gid).hex()
                name = f'{ns}/{info.node_name}'
                # the graph may know an endpoint before its node (_NODE_NAME_UNKNOWN_): keep
                # the first known name
                if gid not in seen or (UNKNOWN_NODE in seen[gid] and UNKNOWN_NODE not in name):
                    seen[gid] = name

    def publishers_seen(self) -> dict[str, list[dict[str, str]]]:
        """Every distinct publisher seen per recorded topic so far: ``[{node, gid}]``."""
        with self._graph_lock:
            return {t: [{'node': n, 'gid': g} for g, n in seen.items()]
                    for t, seen in self._seen_publishers.items()}

    # --- subscriptions ----------------------------------------------------------------
    def _subscribe(self, topic: str, msg_class: type, reliable: bool, transient: bool) -> None:
        depth = self.config.queue_depth
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_ALL if depth == 0 else HistoryPolicy.KEEP_LAST,
            depth=max(depth, 1),
            reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
            durability=(DurabilityPolicy.TRANSIENT_LOCAL if transient
                        else DurabilityPolicy.VOLATILE),
        )
        events = SubscriptionEventCallbacks(
            incompatible_qos=lambda event: self._on_incompatible_qos(topic, msg_class, event))
        self._subs[topic] = (self.create_subscription(
            msg_class, topic, self._callback(topic), qos, raw=True, event_callbacks=events),
            reliable, transient)

    def _waiting_for(self) -> list[str]:
        """Recorded topics of the suite whose subscription has matched no publisher yet."""
        return [t for t, entry in self._subs.items()
                if t in TOPIC_TYPES and entry[0].get_publisher_count() < 1]

    def _release_held(self) -> None:
        """``joint_states_last``: subscribe /joint_states once every other subscription has
        matched a publisher for :data:`HOLD_SETTLE_S` (the lockstep plant publishes step 0 only
        once it counts this subscriber, so nothing its step 0 sets off is published before the
        recorder listens)."""
        if self._held is None or self._closed:
            return
        if self._waiting_for():
            self._matched_since = None
            return
        now = time.monotonic()
        if self._matched_since is None:
            self._matched_since = now
        if now - self._matched_since < HOLD_SETTLE_S:
            return
        topic, msg_class = self._held
        self._subscribe(topic, msg_class, reliable=True, transient=False)
        self._held = None
        self.destroy_timer(self._hold_timer)
        self.get_logger().info(f'every other topic matched a publisher: subscribed {topic}')

    def _on_incompatible_qos(self, topic: str, msg_class: type, event: Any) -> None:
        """A publisher offers a weaker policy than the subscription requests: subscribe again
        with the weaker one (best effort / volatile) so its messages are recorded."""
        entry = self._subs.get(topic)
        if entry is None or self._closed:
            return
        sub, reliable, transient = entry
        kind = event.last_policy_kind
        if kind == QoSPolicyKind.RELIABILITY and reliable:
            reliable = False
        elif kind == QoSPolicyKind.DURABILITY and transient:
            transient = False
        else:
            return
        self.get_logger().warning(
            f'{topic}: a publisher offers a weaker QoS {_POLICY_NAMES[kind]} than the recorder '
            f'requested; subscribing {"reliable" if reliable else "best effort"}, '
            f'{"transient local" if transient else "volatile"} instead'
            + ('' if reliable else ' (best effort: messages may be lost)'))
        self.destroy_subscription(sub)
        self._subscribe(topic, msg_class, reliable, transient)

    def _callback(self, topic: str) -> Any:
        conn = self._conns[topic]
        put = self._queue.put
        counter = self._received[topic]
        if self.config.log_time == 'receive':
            # System clock when the message is taken. (A callback taking the message info,
            # with the middleware's reception stamp, fails with rclpy 7.1.6's EventsExecutor:
            # "SystemError: null argument to internal routine".)
            now_ns = time.time_ns

            def on_message(data: bytes) -> None:
                if self._closed:
                    return
                counter[0] += 1
                put((conn, now_ns(), data))
        else:
            clock = self.get_clock()

            def on_message(data: bytes) -> None:  # type: ignore[misc]
                if self._closed:
                    return
                counter[0] += 1
                put((conn, clock.now().nanoseconds, data))
        return on_message

    # --- state and shutdown -----------------------------------------------------------
    def received_counts(self) -> dict[str, int]:
        """Messages received so far per topic (queued or written)."""
        return {t: c[0] for t, c in self._received.items()}

    def matched_publishers(self) -> dict[str, int]:
        """Publishers each subscription has matched. A bringup that must not lose step 0
        waits until its publishers appear here: a publisher may see the recorder before the
        recorder sees it, and messages sent in between are lost (reliable QoS resends only what
        the publisher's history still holds)."""
        out = {t: entry[0].get_publisher_count() for t, entry in self._subs.items()}
        if self._held is not None:
            out[self._held[0]] = 0
        return out

    def close(self) -> None:
        """Stop recording and finish the bag: write every queued message, the MCAP summary
        and ``metadata.yaml``. Idempotent; safe after the context was shut down.

        Raises:
            DomainError: if writing the bag failed (the bag holds what was written before).
        """
        with self._lock:
            if self._closed:
                return
            self._closed = True
        self._sample_publishers(final=True)
        self._writer.set_custom_data(PUBLISHERS_KEY, json.dumps(self.publishers_seen(),
                                                                sort_keys=True))
        self._queue.put(_STOP)
        self._thread.join()
        self._writer.set_custom_data(BACKWARDS_KEY, json.dumps(
            {topic: n for topic, _, n in self._order.values()}, sort_keys=True))
        if self._write_error is None:
            self._write_derived(final=True)
        counts = {c.topic: self._writer.counts.get(c.id, 0) for c in self._conns.values()}
        try:
            self._writer.close()
        except Exception as exc:  # noqa: BLE001
            self._write_error = self._write_error or exc
        if self._write_error is not None:
            raise DomainError(f'the bag {self.bag_path} is incomplete: {self._write_error}')
        total = sum(counts.values())
        listing = ', '.join(f'{t} {n}' for t, n in counts.items())
        self._log_after_close(f'closed {self.bag_path}: {total} messages ({listing})')

    def destroy_node(self) -> None:
        """Finish the bag (if :meth:`close` was not called) and destroy the node."""
        try:
            self.close()
        finally:
            super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Entry point (``ros2 run fara_bringup fara_recorder``): exit status 0 (also after SIGINT
    or SIGTERM, with the bag closed), or 2 with one line on bad parameters or a failed bag."""
    run_node(RecorderNode, NODE_NAME, args, __doc__, specs(RecorderConfig), drain=_taken)


def _taken(node: RecorderNode) -> int:
    """Messages taken so far, /diagnostics aside (it keeps coming while its publishers live):
    on a stop the recorder first takes what its subscriptions hold."""
    return sum(n for t, n in node.received_counts().items() if t != '/diagnostics')


if __name__ == '__main__':
    sys.exit(main())
