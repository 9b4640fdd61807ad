"""Serialized ROS 2 messages (CDR bytes) read and written without message objects: the one place
that knows the byte layouts, used by the nodes (per message) and by the bag analysis and the
recorder (vectorised). No ROS import: the bag analysis runs without rclpy.

Why bytes: rclpy turns each received JointState into Python objects (~25 us a message here, the
largest single cost of a lockstep step after the control law) and each published message from
them (~15 us a command). The nodes subscribe and publish raw instead; a double is its eight
bytes either way, a name the same UTF-8 text, so the values are the same to the bit.

What it takes: plain CDR (XCDR1) as rmw_fastrtps writes it, little endian (what every node
writes) or big endian (a valid encapsulation another middleware may send; read by the walkers
themselves rather than by a fallback, so both byte orders give the same values through the
same code). Offsets are indices into the whole message and alignment counts from the byte after
the 4-byte encapsulation header, through the one helper :func:`~fara_common.cdr.wire.align`.
Anything else (truncated bytes, a string without its NUL or with one inside, text that is not
UTF-8, parameter-list or XCDR2 encapsulations) is not guessed at: the readers return None, and
the nodes fall back to rclpy's deserialization (:mod:`fara_common.ros.decode`, which stays with
rclpy), the analysis skips the message with a warning.

One strategy for layouts: a walker per type (:func:`joint_state_layout`,
:func:`multi_array_layout`, :func:`clock_layout`) finds where the stamp, names and float64
sequences of a message lie (:class:`Layout`), and a cache remembers it per shape
(:mod:`fara_common.cdr.cache`), so a message of a shape seen before is read at known offsets
(~2 us a JointState). The nodes walk (or hit the cache) per message; the analysis walks the
first message of each shape of a topic and reads all messages of that shape at once with NumPy
(:func:`decode_topic`). The analysis used to find offsets from a sentinel copy serialized by
rosbags instead; what that gave and a walker alone lacks, an independent deserializer's word,
is kept: the first message of each layout is decoded by a reference (rosbags' typestore) and
must agree bit for bit, at run time and in the tests.

Writers: JointState of fixed names (:class:`JointStateSerializer`), the controller's
Float64MultiArray command (:class:`CommandSerializer`), Clock (:func:`clock_bytes`), TFMessage
(:class:`TFMessageSerializer`, the recorder's /tf); little endian, padding zero, the same bytes
rosbags writes and that rclpy reads as the same message. Each writes one message as ``bytes``
for ``publisher.publish`` or many as the rows of a (K, size) uint8 array.

Modules: :mod:`~fara_common.cdr.wire` (encapsulation, alignment, stamps, :class:`Layout`),
:mod:`~fara_common.cdr.cache`, :mod:`~fara_common.cdr.rows` (vectorised reads and writes),
one per message type (:mod:`~fara_common.cdr.joint_state`, :mod:`~fara_common.cdr.multi_array`,
:mod:`~fara_common.cdr.clock`, :mod:`~fara_common.cdr.tf_message`), and
:mod:`~fara_common.cdr.topic` (a topic decoded at once).
"""

from fara_common.cdr.clock import clock_bytes, clock_layout, clock_rows, clock_time
from fara_common.cdr.joint_state import (
    JointStateFields,
    JointStateSerializer,
    joint_state_layout,
    parse_joint_state,
)
from fara_common.cdr.multi_array import CommandSerializer, multi_array_data, multi_array_layout
from fara_common.cdr.tf_message import TFMessageSerializer
from fara_common.cdr.topic import Decoded, decode_topic
from fara_common.cdr.wire import Layout, align, read_time, stamp_ns

__all__ = [
    'CommandSerializer',
    'Decoded',
    'JointStateFields',
    'JointStateSerializer',
    'Layout',
    'TFMessageSerializer',
    'align',
    'clock_bytes',
    'clock_layout',
    'clock_rows',
    'clock_time',
    'decode_topic',
    'joint_state_layout',
    'multi_array_data',
    'multi_array_layout',
    'parse_joint_state',
    'read_time',
    'stamp_ns',
]
