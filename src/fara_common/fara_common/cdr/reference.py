"""The ``rosbags`` typestore of ROS 2 Jazzy, and its decoding of one message: the reference
deserializer the bag reader checks the first message of each layout against
(:func:`fara_common.cdr.decode_topic`)."""

from __future__ import annotations

from typing import Any

from fara_common.cdr.wire import LITTLE, ORIGIN, byte_order
from fara_common.errors import FaraError

_TYPESTORE: Any = None


class DecodeError(FaraError, ValueError):
    """rosbags cannot decode a message (its text: the reason the message is skipped)."""


def typestore() -> Any:
    """The ``rosbags`` typestore of ROS 2 Jazzy (built once)."""
    from rosbags.typesys import Stores, get_typestore

    global _TYPESTORE
    if _TYPESTORE is None:
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


def rosbags_message(data: bytes, msgtype: str) -> Any:
    """``rosbags``' decoding of the CDR bytes ``data`` (little or big endian) as ``msgtype``;
    bytes after the last field are ignored (Fast DDS leaves some after a message that ends in
    an empty sequence, which ``deserialize_cdr`` refuses as a size mismatch). So it calls the
    message definition's ``deserialize_cdr_le``/``_be``, rosbags' per-message functions under
    ``deserialize_cdr`` (rosbags 0.11.9, pinned in requirements.lock; test_typestore.py).
    :class:`DecodeError` with the reason if rosbags cannot decode it."""
    ts = typestore()
    order = byte_order(data)
    if order is None:
        raise DecodeError('not CDR (little or big endian)')
    msgdef = ts.get_msgdef(msgtype)
    read = msgdef.deserialize_cdr_le if order == LITTLE else msgdef.deserialize_cdr_be
    try:
        msg, pos = read(memoryview(data)[ORIGIN:], 0, msgdef.cls, ts)
    except Exception as exc:  # noqa: BLE001 - struct.error, UnicodeDecodeError, IndexError...
        raise DecodeError(f'rosbags cannot deserialize it: {type(exc).__name__}: {exc}') from exc
    if pos + ORIGIN > len(data):
        raise DecodeError(f'message of {len(data)} bytes ends inside a field')
    return msg
