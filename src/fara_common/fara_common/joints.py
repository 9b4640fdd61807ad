"""Joints by name: pick the configured joints out of a message's name list (no ROS import).

A ``sensor_msgs/JointState`` from a ros2_control ``joint_state_broadcaster`` lists joints in an
order of its own, may carry extra joints (a gripper) and may leave ``effort`` empty or NaN.
:class:`JointSelector` maps the configured names ``joints`` (model joint i is ``joints[i]``) to
indices in a message, caching the map per distinct name list (one dict lookup per message on
the hot path), and checks lengths and finiteness. A message with an empty name list is read
positionally (its arrays must then have exactly ``len(joints)`` values).

Drop reasons (counted per reason by the node cores, shown in /diagnostics):
``missing_joint``, ``length`` (an array's length differs from the name list's),
``non_finite`` (NaN/Inf in position, velocity or, for estimates, effort), and, set by the
nodes, ``malformed`` (bytes that are no message of the topic's type at all) and ``too_large``
(more than :data:`MAX_MESSAGE_BYTES`, dropped before they are read).
:func:`command_vector` checks a torque command the same way, and :func:`check_joint_names`
is the one rule for a configured joint list.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from fara_common.errors import DomainError
from fara_common.mathutil import FloatArray, all_finite

MISSING_JOINT = 'missing_joint'
LENGTH = 'length'
NON_FINITE = 'non_finite'
MALFORMED = 'malformed'
TOO_LARGE = 'too_large'
MAX_MESSAGE_BYTES = 65536
"""Largest serialized JointState or torque command a node reads (bytes); a larger one is
dropped before it is decoded (:data:`TOO_LARGE`). The arm's messages take under 200 bytes; 64
KiB holds a JointState of some 1500 joints with 20-character names. Three JointStates of 10^6
names (about 16 MB each) kept the observer and the controller from answering for ~5 s."""


def check_joint_names(joints: Sequence[str], what: str = 'joints') -> None:
    """Raise :class:`~fara_common.errors.DomainError` unless ``joints`` are distinct, non-empty
    names (the one rule of every configured joint list)."""
    if len(set(joints)) != len(joints) or not all(joints):
        raise DomainError(f'{what} must be distinct non-empty names, got {list(joints)}')


def command_vector(data: Sequence[float], n: int) -> FloatArray | str:
    """A torque command's ``n`` finite values (N m) as a vector, or the drop reason
    :data:`LENGTH` / :data:`NON_FINITE`."""
    if len(data) != n:
        return LENGTH
    return np.array(data, dtype=np.float64) if all_finite(data) else NON_FINITE


class Selected(NamedTuple):
    """The configured joints of one message, in the configured order."""

    position: FloatArray
    velocity: FloatArray
    effort: FloatArray | None
    """None if the message carries no effort; may hold NaN (no effort sensing)."""


class JointSelector:
    """Selects ``joints`` from messages by name (see module docstring).

    Args:
        joints: the configured joint names, in model order.
        cache_size: distinct name lists remembered; the cache is cleared when it is full, so a
            hostile publisher cycling through name lists cannot grow it without bound.
    """

    def __init__(self, joints: Sequence[str], cache_size: int = 16) -> None:
        self.joints = tuple(joints)
        check_joint_names(self.joints)
        self.n = len(self.joints)
        self._identity = tuple(range(self.n))
        self._cache: dict[tuple[str, ...], tuple[int, ...] | None] = {}
        self._cache_size = cache_size

    def indices(self, names: Sequence[str]) -> tuple[int, ...] | None:
        """Index in ``names`` of each configured joint, or None if one is missing.

        An empty ``names`` means positional (``0..n-1``).
        """
        key = tuple(names)
        try:
            return self._cache[key]
        except KeyError:
            pass
        if not key:
            idx: tuple[int, ...] | None = self._identity
        else:
            where: dict[str, int] = {}
            for i, name in enumerate(key):
                where.setdefault(name, i)
            idx = tuple(where[j] for j in self.joints) if all(
                j in where for j in self.joints) else None
        if len(self._cache) >= self._cache_size:
            self._cache.clear()
        self._cache[key] = idx
        return idx

    def missing(self, names: Sequence[str]) -> list[str]:
        """The configured joints absent from ``names`` (for the warning)."""
        present = set(names)
        return [j for j in self.joints if j not in present]

    def _pick(self, values: Sequence[float], idx: tuple[int, ...]) -> FloatArray:
        arr = np.array(values, dtype=np.float64)
        return arr if idx == self._identity and arr.size == self.n else arr[list(idx)]

    def state(
        self, names: Sequence[str], position: Sequence[float], velocity: Sequence[float],
        effort: Sequence[float],
    ) -> Selected | str:
        """Position (rad), velocity (rad/s) and effort (N m, or None if empty) of the
        configured joints, or a drop reason. Position and velocity must be finite."""
        idx = self.indices(names)
        if idx is None:
            return MISSING_JOINT
        size = len(names) or self.n
        if len(position) != size or len(velocity) != size or len(effort) not in (0, size):
            return LENGTH
        q, qd = self._pick(position, idx), self._pick(velocity, idx)
        if not (all_finite(q) and all_finite(qd)):
            return NON_FINITE
        return Selected(q, qd, self._pick(effort, idx) if len(effort) else None)

    def values(self, names: Sequence[str], values: Sequence[float]) -> FloatArray | str:
        """One finite array (e.g. an estimate's effort, N m) of the configured joints, or a
        drop reason."""
        idx = self.indices(names)
        if idx is None:
            return MISSING_JOINT
        if len(values) != (len(names) or self.n):
            return LENGTH
        arr = self._pick(values, idx)
        return arr if all_finite(arr) else NON_FINITE
