"""Many messages of one layout at once: a (K, size) uint8 array, one serialized message per row,
and the stamps and float64 sequences at the offsets of their
:class:`~fara_common.cdr.wire.Layout` read or written for every row in one NumPy operation.
"""

from __future__ import annotations

import numpy as np

from fara_common.cdr.wire import BIG, LITTLE
from fara_common.mathutil import FloatArray
from fara_common.units import NS_PER_S

IntArray = np.ndarray

_ORDER = {LITTLE: '<', BIG: '>'}


def template(data: bytes, k: int) -> np.ndarray:
    """``k`` copies of the message ``data``, one per row (then overwritten per row)."""
    return np.tile(np.frombuffer(data, np.uint8), (k, 1))


def put_times(rows: np.ndarray, offset: int, stamp_ns: IntArray) -> None:
    """Write the stamps ``stamp_ns`` (K,) ns as ``builtin_interfaces/Time`` (sec, nanosec =
    divmod(ns, 1e9), little endian) at ``offset`` of every row."""
    sec, nsec = np.divmod(np.asarray(stamp_ns, dtype=np.int64), NS_PER_S)
    rows[:, offset:offset + 4] = sec.astype('<i4').view(np.uint8).reshape(-1, 4)
    rows[:, offset + 4:offset + 8] = nsec.astype('<u4').view(np.uint8).reshape(-1, 4)


def as_rows(values: FloatArray, k: int) -> FloatArray:
    """``values`` as a (k, n) float64 array: one row of n values per message (a (k,) array or
    a flat one of k * n values is taken as k rows)."""
    v = np.asarray(values, dtype=np.float64)
    if v.ndim == 2 and v.shape[0] == k:
        return v
    return v.reshape(k, v.size // k if k else 0)


def put_floats(rows: np.ndarray, offset: int, values: FloatArray) -> None:
    """Write ``values`` (K, n) as n little-endian float64 at ``offset`` of every row."""
    v = np.ascontiguousarray(as_rows(values, rows.shape[0]), dtype='<f8')
    rows[:, offset:offset + v.shape[1] * 8] = v.view(np.uint8).reshape(rows.shape[0], -1)


def read_times(rows: np.ndarray, offset: int, order: int = LITTLE) -> IntArray:
    """Stamps (ns, int64) of the ``builtin_interfaces/Time`` at ``offset`` of every row, in
    byte order ``order`` (``data[1]``)."""
    e = _ORDER[order]
    sec = np.ascontiguousarray(rows[:, offset:offset + 4]).view(f'{e}i4')[:, 0]
    nsec = np.ascontiguousarray(rows[:, offset + 4:offset + 8]).view(f'{e}u4')[:, 0]
    return sec.astype(np.int64) * NS_PER_S + nsec.astype(np.int64)


def read_floats(rows: np.ndarray, offset: int, n: int, order: int = LITTLE) -> FloatArray:
    """(K, n) float64 (native byte order) of the ``n`` values at ``offset`` of every row."""
    values = np.ascontiguousarray(rows[:, offset:offset + 8 * n]).view(f'{_ORDER[order]}f8')
    return values if order == LITTLE else values.astype(np.float64)
