"""Element-wise helpers shared by the observer and the control laws."""

from __future__ import annotations

from collections.abc import Sequence
from math import isfinite

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fara_common.errors import DomainError

FloatArray = NDArray[np.float64]


def sig(x: ArrayLike, a: float) -> FloatArray:
    """Signed power ``sig(x)^a = |x|^a sign(x)``, the paper's ``[x]^a``, element-wise.

    ``sig(x)^0`` is ``sign(x)`` (with ``sign(0) = 0``), as in Psi2 of eq 9.
    """
    if a == 0.0:
        return np.sign(x)
    return np.copysign(np.abs(x) ** a, x)


def as_vector(value: ArrayLike, n: int, name: str) -> FloatArray:
    """Return ``value`` as a finite float vector of length ``n`` (a scalar is broadcast)."""
    arr = np.array(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise DomainError(f'{name} must have {n} values, got shape {arr.shape}')
    if not np.all(np.isfinite(arr)):
        raise DomainError(f'{name} must be finite, got {arr.tolist()}')
    return arr


def require_positive(name: str, value: float) -> float:
    """Return ``value`` as float, or raise :class:`DomainError` unless it is finite and > 0."""
    v = float(value)
    if not isfinite(v) or v <= 0.0:
        raise DomainError(f'{name} must be > 0, got {value}')
    return v


def clip_floats(values: Sequence[float], limits: Sequence[float]) -> list[float]:
    """Clip each ``values[i]`` to ``[-limits[i], limits[i]]`` (the actuator saturation), on
    Python floats: the same values as ``np.minimum(np.maximum(v, -lim), lim)``, NaN kept NaN
    (a test checks them), without NumPy's per-call cost on a 3-vector. Lengths must match."""
    return [m if x > m else -m if x < -m else x for x, m in zip(values, limits, strict=True)]


def all_finite(values: FloatArray | Sequence[float]) -> bool:
    """Every value finite (no NaN, no infinity), of an array of any shape or a sequence of
    numbers. On a 3-vector ``np.isfinite(a).all()`` costs ~1.5 us here, this (the values as
    Python floats through :func:`math.isfinite`) a third."""
    return all(map(isfinite, as_floats(values)))


def as_floats(values: FloatArray | Sequence[float]) -> Sequence[float]:
    """An array's values as Python floats (``ravel().tolist()``: the same doubles; packed by
    ``struct`` ~3x faster than the array's NumPy scalars), a sequence as it is."""
    return values.ravel().tolist() if isinstance(values, (np.ndarray, np.generic)) else values
