"""The ``rosbags`` typestore of ROS 2 Jazzy, and its decoding of one message: the reference
deserializer the bag reader checks the first message of each layout against
(:func:`fara_common.cdr.decode_topic`)."""

from __future__ import annotations

from typing import Any

from fara_bringup.errors import BringupError

_TYPESTORE: Any = None


class DecodeError(BringupError, ValueError):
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
    an empty sequence, which ``deserialize_cdr`` refuses as a size mismatch).
    :class:`DecodeError` with the reason if rosbags cannot decode it."""
    ts = typestore()
    if len(data) < 4 or data[0] != 0 or data[1] > 1:
        raise DecodeError('not CDR (little or big endian)')
    msgdef = ts.get_msgdef(msgtype)
    read = msgdef.deserialize_cdr_le if data[1] == 1 else msgdef.deserialize_cdr_be
    try:
        msg, pos = read(memoryview(data)[4:], 0, msgdef.cls, ts)
    except Exception as exc:  # noqa: BLE001 - struct.error, UnicodeDecodeError, IndexError...
        raise DecodeError(f'rosbags cannot deserialize it: {type(exc).__name__}: {exc}') from exc
    if pos + 4 > len(data):
        raise DecodeError(f'message of {len(data)} bytes ends inside a field')
    return msg
